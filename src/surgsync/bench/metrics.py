"""Pure benchmark computations: recording windows, delivered fractions, achieved and output rates,
nearest-sample latencies of a bag, ratios to the paper. Numbers in, numbers out (int64 ns stamps).

Latency statistics themselves are surgsync.sync_report's (``latency_summary``, ``report_for``):
this module only builds their inputs for recordings that are not clips (a rosbag) and pools topics.
"""
from __future__ import annotations

import dataclasses
from typing import Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from .. import matching
from ..latency.summary import latency_summary
from ..sync_report import ClipStamps, ns_to_s
from .scenarios import camera_of

#: Published records as surgsync.sim.publish_log writes them (fields stamp_ns, sample_ns, publish_wall_ns).
Records = np.ndarray


@dataclasses.dataclass(frozen=True)
class Window:
    """A half-open span [start, end) of the system clock (publish_wall_ns of the simulator's publish log)."""

    start_ns: int
    end_ns: int

    @property
    def duration_s(self) -> float:
        return float(ns_to_s(max(0, self.end_ns - self.start_ns)))

    def contains(self, wall_ns: np.ndarray) -> np.ndarray:
        return (wall_ns >= self.start_ns) & (wall_ns < self.end_ns)


def true_capture_of(records: Records, stamps_ns: np.ndarray) -> np.ndarray:
    """The true capture time (sample_ns) of each recorded header stamp, from the publish log records
    of its topic; -1 where the stamp was never published."""
    return _by_stamp(records, stamps_ns, "sample_ns")


def pixel_time_of(records: Records, stamps_ns: np.ndarray) -> np.ndarray:
    """The time code camera_sim put in the frame of each header stamp (pixel_ns); -1 if never published."""
    return _by_stamp(records, stamps_ns, "pixel_ns")


def publish_wall_of(records: Records, stamps_ns: np.ndarray) -> np.ndarray:
    """The publication wall time of each recorded stamp (-1 where the stamp was never published)."""
    return _by_stamp(records, stamps_ns, "publish_wall_ns")


def _by_stamp(records: Records, stamps_ns: np.ndarray, field: str) -> np.ndarray:
    stamps_ns = np.asarray(stamps_ns, dtype=np.int64)
    order = np.argsort(records["stamp_ns"], kind="stable")
    published = records["stamp_ns"][order]
    if published.size == 0:
        return np.full(stamps_ns.shape, -1, dtype=np.int64)
    position = np.clip(np.searchsorted(published, stamps_ns), 0, published.size - 1)
    found = published[position] == stamps_ns
    return np.where(found, records[field][order][position], -1).astype(np.int64)


def recorded_window(published: Mapping[str, Records], recorded: Mapping[str, np.ndarray], duration_s: float,
                    end_margin_s: float = 0.5) -> Optional[Window]:
    """The span in which the recorder was asked to record every topic, in publication wall time.

    It starts when the last topic delivered its first recorded message (every subscription is up)
    and ends duration_s after the first topic did (the recorder's own start, which its duration
    counts from) less end_margin_s for messages in transit at the stop. A message published inside
    it that is not on disk was lost, including everything after a recorder stalled. Topics that
    recorded nothing are left out of the span (they lost everything in it). None when no topic
    recorded anything that was published, or the span is empty."""
    firsts = []
    for topic, stamps in recorded.items():
        wall = publish_wall_of(published[topic], stamps)
        wall = wall[wall >= 0]
        if wall.size:
            firsts.append(int(wall.min()))
    if not firsts:
        return None
    end_ns = min(firsts) + int(round((duration_s - end_margin_s) * 1e9))
    return Window(max(firsts), end_ns) if end_ns > max(firsts) else None


def published_in(records: Records, window: Window) -> np.ndarray:
    """Header stamps of the messages published inside the window (zero stamps left out)."""
    inside = window.contains(records["publish_wall_ns"]) & (records["stamp_ns"] != 0)
    return records["stamp_ns"][inside]


@dataclasses.dataclass(frozen=True)
class Delivery:
    published: int
    recorded: int

    @property
    def fraction(self) -> Optional[float]:
        return self.recorded / self.published if self.published else None


def delivery(records: Records, recorded_stamps_ns: np.ndarray, window: Window) -> Delivery:
    """How many of the messages published inside the window are among the recorded stamps."""
    expected = published_in(records, window)
    return Delivery(int(expected.size), int(np.isin(expected, np.asarray(recorded_stamps_ns, np.int64)).sum()))


def pooled_delivery(deliveries: Iterable[Delivery]) -> Delivery:
    items = list(deliveries)
    return Delivery(sum(d.published for d in items), sum(d.recorded for d in items))


def achieved_rate_hz(records: Records, window: Window) -> Optional[float]:
    """Messages the simulator published per second inside the window."""
    if window.duration_s <= 0:
        return None
    return float(np.count_nonzero(window.contains(records["publish_wall_ns"])) / window.duration_s)


def source_shortfalls(achieved_hz: Mapping[str, Optional[float]], nominal_hz: Mapping[str, Optional[float]],
                      tolerance: float) -> List[Tuple[str, float, float]]:
    """(topic, achieved, nominal) of every topic the source published slower than tolerance x nominal."""
    short = []
    for topic, nominal in nominal_hz.items():
        if nominal is None:
            continue
        achieved = achieved_hz.get(topic)
        if achieved is None or achieved < tolerance * nominal:
            short.append((topic, achieved if achieved is not None else 0.0, nominal))
    return short


def stream_rate_hz(stamps_ns: np.ndarray) -> Optional[float]:
    """Rate of a written stream from its own stamps: (frames - 1) over their span."""
    stamps = np.sort(np.asarray(stamps_ns, dtype=np.int64))
    if stamps.size < 2 or stamps[-1] == stamps[0]:
        return None
    return float((stamps.size - 1) / ns_to_s(stamps[-1] - stamps[0]))


def written_rate_hz(records: Records, recorded_stamps_ns: np.ndarray, window: Window) -> Optional[float]:
    """Sustained output rate: messages published inside the window that reached disk, per second."""
    if window.duration_s <= 0:
        return None
    return delivery(records, recorded_stamps_ns, window).recorded / window.duration_s


def topic_label(ros_topic: str) -> Optional[str]:
    """sync_report's topic label of a ROS topic: image_right / image_side / <ARM>/<clip topic>;
    None for the master clock (left image) and for streams without latency (contact, camera_info, IO)."""
    if ros_topic.endswith("/camera_info") or ros_topic.endswith("/contact") or ros_topic.startswith("/IO/"):
        return None
    camera = camera_of(ros_topic)
    if camera is not None:
        if camera == "left":
            return None
        return "image_right" if camera == "right" else "image_side"
    arm, _, rest = ros_topic.strip("/").partition("/")
    return f"{arm}/{rest.replace('/', '_')}" if rest else None


def is_kinematic_label(label: str) -> bool:
    return not label.startswith("image_")


def nearest_offsets_ns(reference_ns: np.ndarray, stamps_ns: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """(index of the nearest stamp, nearest stamp - reference) for every reference stamp."""
    stamps = np.sort(np.asarray(stamps_ns, dtype=np.int64))
    reference = np.asarray(reference_ns, dtype=np.int64)
    index = matching.closest_indices(stamps, reference)
    return index, stamps[index] - reference


@dataclasses.dataclass(frozen=True)
class RecordedStream:
    """A stream as a bag holds it: header stamps and, for simulator images, true capture times."""

    stamps_ns: np.ndarray
    true_ns: Optional[np.ndarray] = None  # aligned with stamps_ns; -1 where no time code was read


def bag_clip_stamps(left: RecordedStream, streams: Mapping[str, RecordedStream],
                    max_offset_ns: int = 2_100_000_000) -> ClipStamps:
    """A bag seen the way sync_report sees a clip: every left frame is the master clock and every
    other stream contributes its nearest message, what a user matching the bag afterwards gets.
    Ground truth follows sync_report: images their own capture time, kinematics their stamp (the
    simulator stamps a sample with the time it describes), each minus the left image's capture time.
    Offsets beyond max_offset_ns (the raw clip's ±2.1 s) are left out, as a clip would."""
    order = np.argsort(left.stamps_ns, kind="stable")
    left_ns = np.asarray(left.stamps_ns, dtype=np.int64)[order]
    left_true = None if left.true_ns is None else np.asarray(left.true_ns, dtype=np.int64)[order]
    offsets: Dict[str, List[Tuple[int, int]]] = {}
    truth: Dict[str, List[Tuple[int, int]]] = {}
    for label, stream in streams.items():
        if len(stream.stamps_ns) == 0:
            continue
        sort = np.argsort(stream.stamps_ns, kind="stable")
        stamps = np.asarray(stream.stamps_ns, dtype=np.int64)[sort]
        index, offset = nearest_offsets_ns(left_ns, stamps)
        keep = np.abs(offset) <= max_offset_ns
        offsets[label] = [(int(p), int(o)) for p, o in zip(np.flatnonzero(keep), offset[keep])]
        if left_true is None:
            continue
        if is_kinematic_label(label):
            true = stamps[index]
        elif stream.true_ns is not None:
            true = np.asarray(stream.true_ns, dtype=np.int64)[sort][index]
        else:
            continue
        valid = keep & (left_true >= 0) & (true >= 0)
        truth[label] = [(int(p), int(e)) for p, e in zip(np.flatnonzero(valid), (true - left_true)[valid])]
    return ClipStamps("rosbag", left_ns, offsets, truth, None)


def pooled_latency(offsets_ns: Mapping[str, Sequence[Tuple[int, int]]], kinematic: bool = True) -> Dict[str, float]:
    """sync_report.latency_summary over every kinematic (or every image) topic's (position, offset) pairs."""
    return latency_summary([offset for label, pairs in offsets_ns.items()
                            if is_kinematic_label(label) == kinematic for _, offset in pairs])


def ratio(ours: Optional[float], paper: Optional[float]) -> Optional[float]:
    """ours / paper (None when either is missing or the paper's value is zero)."""
    if ours is None or paper is None or paper == 0:
        return None
    return float(ours) / float(paper)
