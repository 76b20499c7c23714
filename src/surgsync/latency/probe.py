"""One latency measurement: camera frames in, per-camera latency (or one-line errors) out.

The node feeds ``on_frame`` from its subscribers (any thread) with each frame's header stamp,
arrival time and grey pixels; frames that arrive before ``open_window`` (the display starting up)
are only counted as seen. The latency of a frame is header.stamp - the time its code shows; the
display latency is subtracted once, in ``results``.
"""
from __future__ import annotations

import threading
from dataclasses import dataclass, field, replace
from typing import Dict, List, Mapping, Optional, Sequence

import numpy as np

from .estimate import LatencyStats, ns_to_ms, summarize
from .probe_code import CodeFailure, CodeSource, ProbeCodeError, decode_display_time

KNOWN_CAMERAS = ("left", "right", "side")
SILENCE_TIMEOUT_NS = 5_000_000_000
MIN_DECODED = 10
POINT_THE_CAMERA = ("point the camera at the screen: the code must fill at least 1/4 of the image, "
                    "sharp and without glare")


class ProbeError(RuntimeError):
    """The measurement failed; one line per problem (``lines``), each with its fix."""

    def __init__(self, lines: List[str]):
        super().__init__("\n".join(lines))
        self.lines = list(lines)


def camera_topics(entries: Sequence[str], camera_ns: str = "/endoscope", side_ns: str = "/side",
                  transport: str = "raw") -> Dict[str, str]:
    """camera -> topic, from NAME or NAME=TOPIC entries (space or comma separated too), with
    config/recorder.yaml's conventions: left/right under camera_ns, side under side_ns; compressed
    transport appends /compressed (sensor_msgs/CompressedImage). ValueError for a bad entry."""
    suffix = "/compressed" if transport == "compressed" else ""
    topics = {}
    for entry in " ".join(entries).replace(",", " ").split():
        name, _, topic = entry.partition("=")
        if not name or (entry.endswith("=") and not topic):
            raise ValueError(f"bad camera entry {entry!r}: give NAME or NAME=TOPIC")
        if not topic:
            if name == "side":
                topic = f"{side_ns.rstrip('/')}/image_raw{suffix}"
            elif name in ("left", "right"):
                topic = f"{camera_ns.rstrip('/')}/{name}/image_raw{suffix}"
            else:
                raise ValueError(f"unknown camera {name!r}: give its topic, e.g. {name}=/{name}/image_raw "
                                 f"(known names: {', '.join(KNOWN_CAMERAS)})")
        if name in topics:
            raise ValueError(f"camera {name!r} given twice")
        topics[name] = topic
    if not topics:
        raise ValueError("no camera given (--cameras)")
    return topics


@dataclass
class CameraTally:
    """What one camera's topic delivered. Counts are of frames inside the measuring window except
    ``seen`` (every frame, for the silence check)."""
    topic: str
    seen: int = 0
    received: int = 0
    decoded: int = 0
    not_found: int = 0       # no code in the image
    check_failed: int = 0    # a code whose sync or CRC did not match (rejected)
    unreadable: int = 0      # pixels that could not be read (encoding, size)
    zero_stamp: int = 0      # header.stamp 0: no latency to measure
    from_stripe: int = 0     # decoded from the simulator's stripe rather than a screen code
    delays_ns: List[int] = field(default_factory=list)

    @property
    def rejected(self) -> int:
        return self.received - self.decoded

    def counts_text(self) -> str:
        parts = [f"{self.not_found} without a code", f"{self.check_failed} failing the check"]
        if self.unreadable:
            parts.append(f"{self.unreadable} unreadable")
        if self.zero_stamp:
            parts.append(f"{self.zero_stamp} stamped 0")
        return f"{self.decoded}/{self.received} decoded ({', '.join(parts)})"


class LatencyProbe:
    def __init__(self, topics: Mapping[str, str], start_ns: int, *,
                 silence_timeout_ns: int = SILENCE_TIMEOUT_NS, min_decoded: int = MIN_DECODED):
        if not topics:
            raise ValueError("no camera to measure")
        self._lock = threading.Lock()
        self._tallies = {camera: CameraTally(str(topic)) for camera, topic in topics.items()}
        self.start_ns = int(start_ns)
        self.silence_timeout_ns = int(silence_timeout_ns)
        self.min_decoded = int(min_decoded)
        self._window = (None, None)  # [from, until) arrival times; None: not open / no end

    @property
    def cameras(self) -> List[str]:
        return list(self._tallies)

    def open_window(self, from_ns: int, until_ns: Optional[int] = None) -> None:
        with self._lock:
            self._window = (int(from_ns), None if until_ns is None else int(until_ns))

    def close_window(self, at_ns: int) -> None:
        with self._lock:
            self._window = (self._window[0], int(at_ns))

    def _in_window(self, arrival_ns: int) -> bool:
        start, end = self._window
        return start is not None and arrival_ns >= start and (end is None or arrival_ns < end)

    def _count(self, camera: str, arrival_ns: int) -> Optional[CameraTally]:
        tally = self._tallies[camera]
        tally.seen += 1
        if not self._in_window(arrival_ns):
            return None
        tally.received += 1
        return tally

    def on_frame(self, camera: str, arrival_ns: int, stamp_ns: int, image: np.ndarray) -> None:
        with self._lock:
            wanted = self._in_window(arrival_ns)
        decoded = failure = None
        if wanted and stamp_ns != 0:
            try:
                decoded = decode_display_time(image)
            except ProbeCodeError as err:
                failure = err.reason
        with self._lock:
            tally = self._count(camera, arrival_ns)
            if tally is None:
                return
            if stamp_ns == 0:
                tally.zero_stamp += 1
            elif decoded is not None:
                tally.decoded += 1
                tally.from_stripe += decoded.source is CodeSource.STRIPE
                tally.delays_ns.append(int(stamp_ns) - decoded.t_ns)
            elif failure is CodeFailure.CHECK_FAILED:
                tally.check_failed += 1
            else:
                tally.not_found += 1

    def on_unreadable(self, camera: str, arrival_ns: int) -> None:
        with self._lock:
            tally = self._count(camera, arrival_ns)
            if tally is not None:
                tally.unreadable += 1

    def tallies(self) -> Dict[str, CameraTally]:
        """A snapshot (copies) of every camera's counts."""
        with self._lock:
            return {c: replace(t, delays_ns=list(t.delays_ns)) for c, t in self._tallies.items()}

    def silence_errors(self, now_ns: int) -> List[str]:
        """One line per camera that sent nothing for silence_timeout_ns after the start."""
        if now_ns - self.start_ns < self.silence_timeout_ns:
            return []
        seconds = self.silence_timeout_ns / 1e9
        return [f"{camera}: no message on {t.topic} in {seconds:g} s: is the camera publishing? "
                f"(rostopic hz {t.topic}; other names: --cameras {camera}=TOPIC)"
                for camera, t in self.tallies().items() if t.seen == 0]

    def results(self, display_latency_ns: int = 0) -> Dict[str, LatencyStats]:
        """Every camera's latency; ProbeError listing each camera that has none."""
        errors, results = [], {}
        for camera, tally in self.tallies().items():
            if tally.seen == 0:
                errors.append(f"{camera}: no message on {tally.topic}: is the camera publishing? "
                              f"(rostopic hz {tally.topic})")
            elif tally.received == 0:
                errors.append(f"{camera}: no frame from {tally.topic} while measuring "
                              f"({tally.seen} before): is the camera still publishing?")
            elif tally.decoded == 0:
                errors.append(f"{camera}: no decodable frame from {tally.topic}, "
                              f"{tally.counts_text()}: {POINT_THE_CAMERA}")
            elif tally.decoded < self.min_decoded:
                errors.append(f"{camera}: only {tally.counts_text()} from {tally.topic}, at least "
                              f"{self.min_decoded} needed: {POINT_THE_CAMERA}, or measure longer "
                              "(--duration-s)")
            else:
                stats = summarize(tally.delays_ns, display_latency_ns)
                if stats.latency_ms < 0:
                    errors.append(
                        f"{camera}: mean latency {stats.latency_ms:.3f} ms is negative: the images "
                        "are stamped by another clock than the display's (run the probe on the host "
                        "that stamps them, or synchronise the clocks), or --display-latency-ms "
                        f"({ns_to_ms(display_latency_ns):.3f} ms) is too large")
                results[camera] = stats
        if errors:
            raise ProbeError(errors)
        return results


LOCKED_STD_FRACTION = 0.2  # of the refresh period; a free-running camera shows >= 1/sqrt(12) = 0.29


def locked_rate_warnings(results: Mapping[str, LatencyStats], refresh_period_ns: Optional[int]) -> List[str]:
    """Cameras whose latencies spread less than a camera sampling the display at random phases
    would (a uniform spread over one refresh period T has std T/sqrt(12)): its frame rate is
    probably locked to the refresh (60 fps on 60 Hz, 30 on 60), so every frame sees the display at
    the same phase and the mean is off from the assumed T/2 by up to +-T/2."""
    if not refresh_period_ns:
        return []
    period_ms = refresh_period_ns / 1e6
    return [f"{camera}: std {stats.std_ms:.3f} ms is below the {period_ms / 12 ** 0.5:.1f} ms of a camera "
            f"sampling the {1e3 / period_ms:.0f} Hz display at random phases: its frame rate is probably "
            f"locked to the refresh, so the mean may be off by up to +-{period_ms / 2:.1f} ms; set the "
            "monitor to a rate that is not a multiple of the camera's (75 or 144 Hz for 30/60 fps) "
            "and measure again"
            for camera, stats in results.items() if stats.std_ms < LOCKED_STD_FRACTION * period_ms]


def format_report(results: Mapping[str, LatencyStats], tallies: Mapping[str, CameraTally],
                  display_latency_ms: float, display_note: str, warnings: Sequence[str] = ()) -> str:
    """The probe's report: a line per camera, the display latency and how it was chosen, warnings."""
    lines = [f"{'camera':<8} {'latency_ms':>10} {'std_ms':>7} {'p99_ms':>8} {'min_ms':>8} "
             f"{'max_ms':>8}  frames"]
    for camera, stats in results.items():
        tally = tallies[camera]
        source = " [simulator stripe]" if tally.decoded and tally.from_stripe == tally.decoded else ""
        lines.append(f"{camera:<8} {stats.latency_ms:>10.3f} {stats.std_ms:>7.3f} {stats.p99_ms:>8.3f} "
                     f"{stats.min_ms:>8.3f} {stats.max_ms:>8.3f}  {tally.counts_text()}{source}")
    lines.append(f"display latency subtracted from every frame: {display_latency_ms:.3f} ms ({display_note})")
    lines.append("latency = header.stamp - time shown by the code - display latency; frames whose code "
                 "failed its check are rejected, not counted")
    lines.extend(f"warning: {line}" for line in warnings)
    return "\n".join(lines)

