"""What synced_echo.py prints about a stream of SyncedFrame messages: rate, per-stream offsets to
the reference, and packets missed. Pure Python (no ROS): a frame is given as its fields, so the
statistics are tested without a master.

Missed packets are gaps in ``frame_index`` (the recorder numbers admitted packets 0, 1, 2, ...):
a packet the publisher queue dropped for a slow subscriber, or one lost in transport. Packets the
recorder itself never admitted (a stream out of tolerance) have no index and are in its report.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Dict, List, Optional, Sequence


@dataclasses.dataclass
class StreamOffsets:
    """|stamp - reference| of one stream's samples over a reporting period, in ms."""

    count: int = 0
    sum_abs_ms: float = 0.0
    max_abs_ms: float = 0.0

    def add(self, offset_ms: float) -> None:
        self.count += 1
        self.sum_abs_ms += abs(offset_ms)
        self.max_abs_ms = max(self.max_abs_ms, abs(offset_ms))

    @property
    def mean_abs_ms(self) -> float:
        return self.sum_abs_ms / self.count if self.count else math.nan


@dataclasses.dataclass
class EchoStats:
    """Counts since the start and over the current period (reset by ``period_summary``)."""

    received: int = 0
    missed: int = 0
    last_index: Optional[int] = None
    period_received: int = 0
    period_missed: int = 0
    period_start_s: Optional[float] = None
    offsets: Dict[str, StreamOffsets] = dataclasses.field(default_factory=dict)

    def add(self, frame_index: int, stream_ids: Sequence[str], offsets_ms: Sequence[float],
            receive_s: float) -> None:
        if self.period_start_s is None:
            self.period_start_s = receive_s
        if self.last_index is not None and frame_index > self.last_index + 1:
            gap = frame_index - self.last_index - 1
            self.missed += gap
            self.period_missed += gap
        if self.last_index is None or frame_index > self.last_index:
            self.last_index = frame_index
        self.received += 1
        self.period_received += 1
        for stream_id, offset_ms in zip(stream_ids, offsets_ms):
            self.offsets.setdefault(stream_id, StreamOffsets()).add(offset_ms)

    def period_summary(self, now_s: float, worst: int = 3) -> str:
        """One line for the period that ends now: rate, missed, the streams farthest from the
        reference; then the period restarts."""
        span_s = now_s - self.period_start_s if self.period_start_s is not None else 0.0
        rate_hz = self.period_received / span_s if span_s > 0 else 0.0
        farthest: List[str] = [
            f"{stream_id} {o.mean_abs_ms:.2f}/{o.max_abs_ms:.2f} ms"
            for stream_id, o in sorted(self.offsets.items(), key=lambda item: -item[1].max_abs_ms)[:worst]]
        line = (f"{rate_hz:.1f} packets/s, {self.period_missed} missed (total {self.received} received, "
                f"{self.missed} missed)")
        if farthest:
            line += "; |offset| mean/max: " + ", ".join(farthest)
        self.period_received = 0
        self.period_missed = 0
        self.period_start_s = now_s
        self.offsets = {}
        return line
