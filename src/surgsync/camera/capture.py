"""A running GStreamer pipeline that ends in surgsync's appsink (python3-gst-1.0; no ROS)."""
from __future__ import annotations

import dataclasses
from typing import List, Optional

import gi

gi.require_version("Gst", "1.0")
from gi.repository import GLib, Gst  # noqa: E402  (after require_version)

from .params import SINK_NAME  # noqa: E402
from ..units import NS_PER_S  # noqa: E402



class CaptureError(RuntimeError):
    """The pipeline does not parse, does not start, or failed while running."""


class EndOfStream(Exception):
    """The source ended (a file, or videotestsrc num-buffers)."""


@dataclasses.dataclass(frozen=True)
class Frame:
    data: bytes
    width: int
    height: int
    pts_ns: int  # -1 when the buffer has no timestamp


def _seconds_to_ns(seconds: float) -> int:
    return int(seconds * NS_PER_S)


def _bus_error_text(message) -> str:
    err, _debug = message.parse_error()
    return f"{message.src.get_name()}: {err.message}"


class GstCapture:
    """``with GstCapture(description) as capture: frame = capture.pull(0.1)``."""

    def __init__(self, description: str, start_timeout_s: float = 10.0, preroll: bool = False):
        Gst.init(None)
        self.description = description
        self.start_timeout_s = start_timeout_s
        self.preroll = preroll
        self.pipeline = None
        self.sink = None
        self.bus = None
        self.warnings: List[str] = []

    def __enter__(self) -> "GstCapture":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def start(self) -> None:
        try:
            self.pipeline = Gst.parse_launch(self.description)
        except GLib.Error as err:
            raise CaptureError(f"pipeline does not parse ({err.message}): {self.description}") from err
        self.sink = self.pipeline.get_by_name(SINK_NAME)
        self.bus = self.pipeline.get_bus()
        try:
            if self.preroll:
                # gscam's preroll: reach PAUSED (a first buffer for non-live sources) before PLAYING.
                self._set_state(Gst.State.PAUSED)
            self._set_state(Gst.State.PLAYING)
        except CaptureError:
            self.stop()  # __exit__ does not run when __enter__ raises
            raise

    def _set_state(self, state) -> None:
        result = self.pipeline.set_state(state)
        if result != Gst.StateChangeReturn.FAILURE:
            result, _, _ = self.pipeline.get_state(_seconds_to_ns(self.start_timeout_s))
        if result == Gst.StateChangeReturn.FAILURE:
            error = self._pop(Gst.MessageType.ERROR)
            reason = _bus_error_text(error) if error else "state change failed"
            raise CaptureError(f"pipeline failed to start: {reason}")
        if result == Gst.StateChangeReturn.ASYNC:
            raise CaptureError(f"pipeline did not reach {state.value_nick} within "
                               f"{self.start_timeout_s} s (no data from the source?)")

    def _pop(self, types):
        return self.bus.pop_filtered(types) if self.bus is not None else None

    def _check_bus(self) -> None:
        while True:
            message = self._pop(Gst.MessageType.ERROR | Gst.MessageType.EOS | Gst.MessageType.WARNING)
            if message is None:
                return
            if message.type == Gst.MessageType.ERROR:
                raise CaptureError(f"pipeline error: {_bus_error_text(message)}")
            if message.type == Gst.MessageType.WARNING:
                warning, _ = message.parse_warning()
                self.warnings.append(f"{message.src.get_name()}: {warning.message}")
            elif message.type == Gst.MessageType.EOS:
                raise EndOfStream()

    def pull(self, timeout_s: float) -> Optional[Frame]:
        """The next frame, or None when none came within the timeout."""
        self._check_bus()
        sample = self.sink.emit("try-pull-sample", _seconds_to_ns(timeout_s))
        if sample is None:
            if self.sink.get_property("eos"):
                raise EndOfStream()
            self._check_bus()
            return None
        buffer = sample.get_buffer()
        structure = sample.get_caps().get_structure(0)
        pts = buffer.pts
        return Frame(data=buffer.extract_dup(0, buffer.get_size()),
                     width=structure.get_value("width"), height=structure.get_value("height"),
                     pts_ns=-1 if pts == Gst.CLOCK_TIME_NONE else int(pts))

    def base_time_ns(self) -> int:
        return int(self.pipeline.get_base_time())

    def clock_time_ns(self) -> int:
        clock = self.pipeline.get_clock()
        if clock is None:
            raise CaptureError("pipeline has no clock yet")
        return int(clock.get_time())

    def stop(self) -> None:
        if self.pipeline is not None:
            self.pipeline.set_state(Gst.State.NULL)
            self.pipeline = None
            self.sink = None
            self.bus = None
