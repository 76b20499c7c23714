"""detached_match options, constants and its error (checked before anything is read)."""
from __future__ import annotations

import dataclasses
import math
import os
from typing import Optional, Tuple

from .. import matching
from ..clip import schema

OFFLINE_DATASET = "offline_data"
SOURCE_FILE = "match_source.json"
REPORT_FILE = "match_report.json"
INTERPOLATIONS = ("linear", "none")
#: Pose values are position (3) then orientation x y z w (4): the quaternion columns.
POSE_QUATERNION_COLUMNS = slice(3, 7)
#: Default image tolerance: half the camera's nominal frame period plus this (stamp jitter).
IMAGE_TOLERANCE_MARGIN_MS = 5.0
DEFAULT_KINEMATIC_MAX_GAP_MS = 50.0


class MatchError(Exception):
    """The raw log cannot be matched as asked (no overlap, bad option, existing output...)."""


@dataclasses.dataclass(frozen=True)
class MatchOptions:
    fps: Optional[float] = None  # None: the left camera's nominal rate
    k: int = 1
    interpolate: str = "linear"
    workers: int = max(1, (os.cpu_count() or 1))
    png_compression: int = 1
    image_tolerance_ms: Optional[float] = None  # None: half each camera's nominal period + margin
    camera_rates_hz: Tuple[Tuple[str, float], ...] = ()  # (camera, Hz): nominal rates, else estimated
    latency_ms: Tuple[Tuple[str, float], ...] = ()  # (camera, ms): capture latency, else the raw log's
    kinematic_max_gap_ms: float = DEFAULT_KINEMATIC_MAX_GAP_MS

    def check(self) -> None:
        if self.fps is not None and not (self.fps > 0 and math.isfinite(self.fps)):
            raise MatchError(f"--fps must be a positive number, got {self.fps}")
        if self.k < 1:
            raise MatchError(f"--k must be at least 1, got {self.k}")
        if self.interpolate not in INTERPOLATIONS:
            raise MatchError(f"--interpolate must be one of {INTERPOLATIONS}, got {self.interpolate!r}")
        if self.workers < 1:
            raise MatchError(f"--workers must be at least 1, got {self.workers}")
        for name, latency_ms in self.latency_ms:
            if not (math.isfinite(latency_ms) and abs(latency_ms) <= schema.STAMP_WINDOW_NS / 1e6):
                raise MatchError(f"--latency-ms {name}= must be a number of at most "
                                 f"{schema.STAMP_WINDOW_NS // 1_000_000} ms, got {latency_ms}")
        for name, rate_hz in self.camera_rates_hz:
            if not (rate_hz > 0 and math.isfinite(rate_hz)):
                raise MatchError(f"--camera-rate-hz {name}= must be a positive number of Hz, got {rate_hz}")
        for flag, value in (("--image-tolerance-ms", self.image_tolerance_ms),
                            ("--kinematic-max-gap-ms", self.kinematic_max_gap_ms)):
            if value is not None and not (value > 0 and math.isfinite(value)
                                          and matching.ms_to_ns(value) <= schema.STAMP_WINDOW_NS):
                raise MatchError(f"{flag} must be a positive number of at most "
                                 f"{schema.STAMP_WINDOW_NS // 1_000_000} ms, got {value}")

    def identity(self) -> dict:
        """What must agree for a re-run to resume a clip (workers and compression may change)."""
        return {"fps": self.fps, "k": self.k, "interpolate": self.interpolate,
                "image_tolerance_ms": self.image_tolerance_ms, "kinematic_max_gap_ms": self.kinematic_max_gap_ms,
                "camera_rates_hz": dict(self.camera_rates_hz), "latency_ms": dict(self.latency_ms)}
