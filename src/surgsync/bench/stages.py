"""Where a recorder's CPU goes, per stage, and the CPU and disk budget of a target.

Pure arithmetic on what the benchmark measured: the recorder's CPU seconds (from /proc), the
recorders' own reports (frames received and written, PNG effort per packet, the raw logger's JPEG
encode time) and the codec costs timed once per run on a simulator frame (``CodecCosts``). A stage
the recorders do not time themselves is its frame count times the codec's single-thread cost; what
is left of the measured CPU is receiving (deserialization, socket copies; nothing in a nodelet),
matching and writing. Numbers in, numbers out.
"""
from __future__ import annotations

import dataclasses
import re
from typing import Any, Dict, Mapping, Optional

#: bytes of one raw 1920x1080 BGR frame
RAW_1080P_BYTES = 1920 * 1080 * 3
_PNG_LINE = re.compile(r"^fast\b.*?\s(\d):\s+([\d.]+) ms/frame\s+([\d.]+) MB\s+ratio ([\d.]+)")
_JPEG_LINE = re.compile(r"^jpeg decode accurate\s*:\s+([\d.]+) ms/frame")


@dataclasses.dataclass(frozen=True)
class CodecCosts:
    """Single-thread CPU ms per frame, timed on one simulator frame (frame_bytes raw BGR)."""

    png_ms_by_effort: Mapping[int, float]  # the fast PNG encoder (png_encode_bench), effort 0/1/2
    png_ratio_by_effort: Mapping[int, float]  # raw bytes / PNG bytes at that effort
    jpeg_decode_ms: Optional[float]  # cv2.imdecode of a camera_sim JPEG (online writer, detached_match)
    jpeg_encode_ms: Optional[float]  # cv2.imencode at the raw logger's quality (raw cameras)
    frame_bytes: int = RAW_1080P_BYTES
    #: the online writer's own decode (libjpeg-turbo to RGB, png_encode_bench); None: as cv2's
    writer_jpeg_decode_ms: Optional[float] = None

    @property
    def online_decode_ms(self) -> Optional[float]:
        return self.writer_jpeg_decode_ms if self.writer_jpeg_decode_ms is not None else self.jpeg_decode_ms

    def png_ms(self, effort: int) -> Optional[float]:
        return self.png_ms_by_effort.get(int(effort))

    def to_json(self) -> Dict[str, Any]:
        return {"png_ms_by_effort": {str(k): v for k, v in self.png_ms_by_effort.items()},
                "png_ratio_by_effort": {str(k): v for k, v in self.png_ratio_by_effort.items()},
                "jpeg_decode_ms": self.jpeg_decode_ms, "jpeg_encode_ms": self.jpeg_encode_ms,
                "frame_bytes": self.frame_bytes, "writer_jpeg_decode_ms": self.writer_jpeg_decode_ms}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "CodecCosts":
        return cls({int(k): float(v) for k, v in (data.get("png_ms_by_effort") or {}).items()},
                   {int(k): float(v) for k, v in (data.get("png_ratio_by_effort") or {}).items()},
                   data.get("jpeg_decode_ms"), data.get("jpeg_encode_ms"), int(data.get("frame_bytes") or RAW_1080P_BYTES),
                   data.get("writer_jpeg_decode_ms"))


def parse_png_encode_bench(text: str):
    """({effort: ms per frame}, {effort: ratio}) of the fast encoder from png_encode_bench's output."""
    ms, ratio = {}, {}
    for line in text.splitlines():
        match = _PNG_LINE.match(line.strip())
        if match:
            effort = int(match.group(1))
            ms[effort], ratio[effort] = float(match.group(2)), float(match.group(4))
    return ms, ratio


def parse_writer_jpeg_decode(text: str) -> Optional[float]:
    """The online writer's JPEG decode ms per frame (jpeg_decode: accurate) from png_encode_bench."""
    for line in text.splitlines():
        match = _JPEG_LINE.match(line.strip())
        if match:
            return float(match.group(1))
    return None


def _per(total: Optional[float], count: Optional[float], scale: float = 1000.0) -> Optional[float]:
    return scale * total / count if total is not None and count else None


def online_stages(cpu_s: float, system_s: Optional[float], wall_s: float, figures: Mapping[str, Any],
                  frames_received: int, cameras: int, compressed: bool, costs: CodecCosts) -> Dict[str, Any]:
    """The online recorder's CPU split: JPEG decode (compressed cameras: every frame of a written
    packet, nothing else), PNG encode (per packet at the effort it was written with), and the rest
    (receive, match, write, ~synced). CPU-s totals and ms per written packet."""
    packets = int(figures.get("packets_written") or 0)
    at_effort = ((figures.get("png") or {}).get("packets_at_effort") or {})
    encode_s = None
    if at_effort and all(costs.png_ms(int(e)) is not None for e in at_effort):
        encode_s = sum(int(n) * cameras * costs.png_ms(int(e)) for e, n in at_effort.items()) / 1000
    decode_s = (packets * cameras * costs.online_decode_ms / 1000 if costs.online_decode_ms is not None else None) \
        if compressed else 0.0
    rest_s = cpu_s - (encode_s or 0.0) - (decode_s or 0.0)
    stages = {"decode": decode_s, "encode": encode_s, "receive_match_write": max(0.0, rest_s)}
    return {"cpu_s": cpu_s, "cores": cpu_s / wall_s if wall_s else None, "kernel_cpu_s": system_s,
            "frames_received": frames_received, "packets_written": packets,
            "cpu_ms_per_frame_received": _per(cpu_s, frames_received), "cpu_ms_per_packet": _per(cpu_s, packets),
            "stages_cpu_s": stages, "stages_ms_per_packet": {k: _per(v, packets) for k, v in stages.items()},
            "rest_cores": max(0.0, rest_s) / wall_s if wall_s else None}


def offline_stages(cpu_s: float, system_s: Optional[float], wall_s: float,
                   cameras_report: Mapping[str, Mapping[str, Any]], compressed: bool, costs: CodecCosts) -> Dict[str, Any]:
    """The raw logger's CPU split: JPEG encode of every frame it wrote (raw cameras, at the codec
    cost; a compressed camera's frame is stored as received) and the rest (receive, kinematic
    logs, write). The logger's own encode_ms_per_frame is kept beside: it is the encoder thread's
    wall time per frame, which waiting for the CPU inflates on a busy machine."""
    received = sum(int(c.get("frames_received") or 0) for c in cameras_report.values())
    written = sum(int(c.get("frames_written") or 0) for c in cameras_report.values())
    encode_s = 0.0 if compressed else (written * costs.jpeg_encode_ms / 1000 if costs.jpeg_encode_ms is not None else None)
    rest_s = max(0.0, cpu_s - (encode_s or 0.0))
    stages = {"encode": encode_s, "receive_log_write": rest_s}
    own = [float(c["encode_ms_per_frame"]) for c in cameras_report.values() if c.get("encode_ms_per_frame") is not None]
    return {"cpu_s": cpu_s, "cores": cpu_s / wall_s if wall_s else None, "kernel_cpu_s": system_s,
            "frames_received": received, "frames_written": written,
            "cpu_ms_per_frame_received": _per(cpu_s, received), "cpu_ms_per_frame_written": _per(cpu_s, written),
            "stages_cpu_s": stages, "stages_ms_per_frame": {k: _per(v, written) for k, v in stages.items()},
            "logger_encode_wall_ms_per_frame": max(own) if own else None,
            "rest_cores": rest_s / wall_s if wall_s else None}


def detached_stages(cpu_s: float, frames: int, cameras: int, costs: CodecCosts, effort: int = 2) -> Dict[str, Any]:
    """detached_match's CPU split: MJPEG decode and PNG encode of each clip frame's images (the
    clip writer's default effort), and the rest (reading, matching, JSON, worker processes)."""
    images = frames * cameras
    decode_s = images * costs.jpeg_decode_ms / 1000 if costs.jpeg_decode_ms is not None else None
    encode_s = images * costs.png_ms(effort) / 1000 if costs.png_ms(effort) is not None else None
    stages = {"decode": decode_s, "encode": encode_s,
              "read_match_write": max(0.0, cpu_s - (decode_s or 0.0) - (encode_s or 0.0))}
    return {"cpu_s": cpu_s, "frames": frames, "images": images, "cpu_ms_per_frame": _per(cpu_s, frames),
            "stages_cpu_s": stages, "stages_ms_per_frame": {k: _per(v, frames) for k, v in stages.items()}}


def online_budget(rest_cores: Optional[float], packets_hz: float, cameras: int, compressed: bool,
                  costs: CodecCosts, available_cores: Optional[float],
                  achieved_hz: Optional[float] = None) -> Dict[str, Any]:
    """Cores and disk the online recorder needs to write packets_hz packets/s: per packet and
    camera a JPEG decode (compressed) and a PNG encode, at each PNG effort (0 stored: least CPU,
    most disk), plus the rest (receive, match, write). The rest is given as measured (`cores`: its
    kinematic receive does not grow with the packets) and scaled from achieved_hz to packets_hz
    (`cores_scaled`: its file writes and live publication do): the need lies between the two."""
    decode_ms = (costs.online_decode_ms or 0.0) if compressed else 0.0
    scale = max(1.0, packets_hz / achieved_hz) if achieved_hz else 1.0  # already above: as measured
    by_effort = {}
    for effort, png_ms in sorted(costs.png_ms_by_effort.items()):
        codec_cores = packets_hz * cameras * (decode_ms + png_ms) / 1000
        ratio = costs.png_ratio_by_effort.get(effort) or 1.0
        by_effort[effort] = {"cores": (rest_cores or 0.0) + codec_cores,
                             "cores_scaled": (rest_cores or 0.0) * scale + codec_cores,
                             "disk_mb_per_s": packets_hz * cameras * costs.frame_bytes / ratio / 1e6}
    return {"packets_hz": packets_hz, "achieved_hz": achieved_hz, "decode_cores": packets_hz * cameras * decode_ms / 1000,
            "rest_cores": rest_cores, "rest_cores_scaled": None if rest_cores is None else rest_cores * scale,
            "by_effort": by_effort, "available_cores": available_cores}


def offline_budget(rest_cores: Optional[float], received_fps: float, published_fps: float, compressed: bool,
                   costs: CodecCosts, available_cores: Optional[float], disk_mb_per_s: Optional[float] = None,
                   written_fps: Optional[float] = None) -> Dict[str, Any]:
    """Cores (and disk) the raw logger needs to store every published frame: its measured
    receive/log/write rate scaled to every frame, plus a JPEG encode per frame for raw cameras; the
    disk rate it wrote scaled from the frames it wrote to every frame."""
    scale = published_fps / received_fps if received_fps else 1.0
    encode = 0.0 if compressed else published_fps * (costs.jpeg_encode_ms or 0.0) / 1000
    disk = disk_mb_per_s * published_fps / written_fps if disk_mb_per_s is not None and written_fps else None
    return {"frames_per_s": published_fps, "encode_cores": encode,
            "rest_cores": None if rest_cores is None else rest_cores * scale,
            "cores": None if rest_cores is None else rest_cores * scale + encode, "available_cores": available_cores,
            "disk_mb_per_s": disk}


def detached_budget(cpu_per_recorded_s: Optional[float], cores: int, target: float) -> Dict[str, Any]:
    """The least wall time ÷ recorded time detached_match can reach on `cores` (its work spread
    perfectly over worker processes), and the cores its measured CPU needs for the target."""
    if cpu_per_recorded_s is None:
        return {}
    return {"cpu_per_recorded_s": cpu_per_recorded_s, "best_wall_ratio": cpu_per_recorded_s / cores,
            "cores_for_target": cpu_per_recorded_s / target, "cores": cores, "target": target}
