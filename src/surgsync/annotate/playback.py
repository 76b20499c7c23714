"""Playback state: cursor, speed and the timer interval, without Qt."""
from __future__ import annotations

import statistics
from typing import Optional

from surgsync.clip import RawClip
from surgsync.clip.errors import ClipError
from surgsync.units import ns_to_ms

SPEEDS = (0.5, 1.0, 2.0)
#: Frame period assumed when a clip's time_syn stamps cannot be read (30 fps).
FALLBACK_FRAME_PERIOD_NS = 33_333_333


def frame_period_ns(clip: RawClip, sample_frames: int = 31) -> int:
    """Median spacing of the left-image stamps over the first frames (the master clock)."""
    stamps = []
    for index in clip.indices[:sample_frames]:
        try:
            stamps.append(clip.time_syn(index)["images"]["left"])
        except (ClipError, KeyError):
            continue
    steps = [b - a for a, b in zip(stamps, stamps[1:]) if b > a]
    return int(statistics.median(steps)) if steps else FALLBACK_FRAME_PERIOD_NS


class Playback:
    """Where the cursor is and how fast it moves; every move is clamped to the clip."""

    def __init__(self, frame_count: int, frame_period_ns_: int):
        if frame_count < 1 or frame_period_ns_ <= 0:
            raise ValueError("playback needs at least one frame and a positive frame period")
        self.frame_count = frame_count
        self.frame_period_ns = frame_period_ns_
        self.cursor = 0
        self.speed = 1.0
        self.playing = False

    def clamp(self, frame: int) -> int:
        return max(0, min(self.frame_count - 1, int(frame)))

    def seek(self, frame: int) -> int:
        self.cursor = self.clamp(frame)
        return self.cursor

    def step(self, frames: int) -> int:
        return self.seek(self.cursor + frames)

    def set_speed(self, speed: float) -> None:
        if speed not in SPEEDS:
            raise ValueError(f"speed {speed} is not one of {SPEEDS}")
        self.speed = speed

    def interval_ms(self) -> int:
        """Timer period for the current speed (at least 1 ms)."""
        return max(1, round(ns_to_ms(self.frame_period_ns) / self.speed))

    def at_end(self) -> bool:
        return self.cursor >= self.frame_count - 1

    def time_s(self, frame: Optional[int] = None) -> float:
        """Seconds from the first frame, by the nominal frame period (display only)."""
        frame = self.cursor if frame is None else frame
        return frame * self.frame_period_ns / 1e9
