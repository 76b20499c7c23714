"""MP4 files of one camera with PyAV (Debian's python3-av on the system FFmpeg).

Presets (``--video-codec``):
- ``h264`` (default): libx264, yuv420p, CRF 18. H.264 is what every decoder LeRobot uses reads,
  and libx264 is fast on a CPU; CRF 18 keeps the test textures within a few grey levels.
- ``av1``: libsvtav1, yuv420p, CRF 30: LeRobot's own default; smaller files, slower to encode.
- ``lossless``: libx264rgb at QP 0 (stored as planar RGB, gbrp): every pixel decodes bit-exact.
  Several times larger; for checking or archiving, not for training at scale.
All use a GOP of 2 frames without B-frames: LeRobot decodes random frames for training, and a
short GOP keeps each seek to one or two decoded frames (LeRobot encodes with g=2 too).
Where libx264 is missing from the FFmpeg libraries, ``h264`` falls back to ``mpeg4`` (said once).
"""
from __future__ import annotations

import dataclasses
import fractions
import os
import pathlib
from typing import Dict, Optional

import numpy as np

from ..clip.errors import ClipError

GOP_FRAMES = 2


@dataclasses.dataclass(frozen=True)
class VideoPreset:
    encoder: str     # FFmpeg encoder name
    pix_fmt: str     # pixel format handed to the encoder
    options: Dict[str, str]
    lossless: bool


PRESETS = {
    "h264": VideoPreset("libx264", "yuv420p", {"crf": "18", "preset": "medium", "bf": "0"}, False),
    "av1": VideoPreset("libsvtav1", "yuv420p", {"crf": "30", "preset": "10"}, False),
    "lossless": VideoPreset("libx264rgb", "rgb24", {"qp": "0", "preset": "medium", "bf": "0"}, True),
}
FALLBACK = {"libx264": VideoPreset("mpeg4", "yuv420p", {"qscale": "2", "bf": "0"}, False)}


def _import_av():
    try:
        import av
    except ImportError as err:
        raise ClipError("PyAV is not installed: run `make deps` (Debian package python3-av)") from err
    return av


def encoder_available(name: str) -> bool:
    av = _import_av()
    try:
        av.codec.Codec(name, "w")
    except Exception:  # PyAV raises UnknownCodecError (a ValueError) or FFmpeg's own error
        return False
    return True


def resolve_preset(name: str) -> VideoPreset:
    """The preset ``name``, or its fallback where this FFmpeg lacks the encoder; ClipError if neither."""
    if name not in PRESETS:
        raise ClipError(f"unknown video codec {name!r}; choose one of {', '.join(PRESETS)}")
    preset = PRESETS[name]
    if encoder_available(preset.encoder):
        return preset
    fallback = FALLBACK.get(preset.encoder)
    if fallback is not None and encoder_available(fallback.encoder):
        return fallback
    raise ClipError(f"the FFmpeg libraries have no {preset.encoder} encoder (needed by --video-codec {name})")


class VideoFileWriter:
    """One MP4 file: RGB frames appended at a fixed rate, frame k at pts k/fps, across episodes."""

    def __init__(self, path: pathlib.Path, preset: VideoPreset, fps: int, width: int, height: int):
        av = _import_av()
        if preset.pix_fmt.startswith("yuv420") and (width % 2 or height % 2):
            raise ClipError(f"{width}x{height} images cannot be stored as {preset.pix_fmt} (odd size): "
                            "use --video-codec lossless")
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path, self.fps, self.size = path, fps, (height, width)
        self.frames = 0
        self.encoded_bytes = 0  # packets muxed so far: the file's size, less the container's index
        os.environ.setdefault("SVT_LOG", "2")  # SVT-AV1 prints its banner at level 3 (info); warnings stay
        self._container = av.open(str(path), mode="w", format="mp4")
        self._stream = self._container.add_stream(preset.encoder, rate=fractions.Fraction(fps))
        self._stream.width, self._stream.height, self._stream.pix_fmt = width, height, preset.pix_fmt
        self._stream.codec_context.gop_size = GOP_FRAMES
        self._stream.options = dict(preset.options)
        self._av = av

    @property
    def duration_s(self) -> float:
        return self.frames / self.fps

    def add(self, rgb: np.ndarray) -> None:
        if rgb.shape != self.size + (3,) or rgb.dtype != np.uint8:
            raise ClipError(f"{self.path}: frame of shape {rgb.shape} {rgb.dtype}, expected {self.size + (3,)} uint8 "
                            "(every clip of a camera must have one image size)")
        frame = self._av.VideoFrame.from_ndarray(np.ascontiguousarray(rgb), format="rgb24")
        frame.pts = self.frames  # time base 1/fps: frame k is shown at k/fps exactly
        self._mux(self._stream.encode(frame))
        self.frames += 1

    def _mux(self, packets) -> None:
        for packet in packets:
            self.encoded_bytes += packet.size
            self._container.mux(packet)

    def close(self) -> None:
        self._mux(self._stream.encode(None))
        self._container.close()


def _codec_name(decoder: str) -> str:
    """The format's name, as LeRobot records it, from the decoder's (libdav1d and libaom-av1 decode av1)."""
    return "av1" if "av1" in decoder or decoder == "libdav1d" else decoder


def video_info(path: pathlib.Path) -> Dict[str, object]:
    """The ``info`` of a LeRobot video feature, read back from the file (as LeRobot itself reads it)."""
    av = _import_av()
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        pix_fmt = stream.codec_context.pix_fmt
        return {"video.height": stream.height, "video.width": stream.width,
                "video.codec": _codec_name(stream.codec_context.codec.name),
                "video.pix_fmt": pix_fmt, "video.is_depth_map": False,
                "video.fps": int(round(float(stream.average_rate or stream.base_rate))),
                "video.channels": 3, "has_audio": False}


def decode_rgb(path: pathlib.Path, start_s: float = 0.0, end_s: Optional[float] = None):
    """(pts in seconds as a Fraction, RGB frame) of every frame in [start_s, end_s): for checks."""
    av = _import_av()
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        out = []
        for frame in container.decode(stream):
            t = fractions.Fraction(frame.pts) * stream.time_base
            if t >= fractions.Fraction(start_s) - fractions.Fraction(1, 10**6) and (
                    end_s is None or t < fractions.Fraction(end_s) - fractions.Fraction(1, 10**6)):
                out.append((t, frame.to_ndarray(format="rgb24")))
        return out
