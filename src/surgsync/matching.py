"""Pure matching and interpolation over sorted int64-ns stamp arrays (no I/O, no ROS).

Conventions: ``stamps_ns`` is a 1-D int64 array sorted ascending (equal neighbours allowed);
values are float arrays with one row per stamp. Ties in distance go to the earlier sample.
"""
from __future__ import annotations

import dataclasses
from typing import Optional, Sequence

import numpy as np

from .units import ms_to_ns  # noqa: F401 (part of this module's API)

#: Above this dot product the quaternions are nearly equal and slerp is replaced by normalized lerp.
_SLERP_LINEAR_DOT = 0.9995


def closest_index(stamps_ns: np.ndarray, t_ns: int) -> int:
    """Index of the sample closest in time to t_ns (the earlier one on a tie)."""
    if len(stamps_ns) == 0:
        raise ValueError("no samples to match against")
    right = int(np.searchsorted(stamps_ns, t_ns, side="left"))
    if right == 0:
        return 0
    if right == len(stamps_ns):
        return right - 1
    left = right - 1
    return left if t_ns - stamps_ns[left] <= stamps_ns[right] - t_ns else right


def closest_indices(stamps_ns: np.ndarray, times_ns: np.ndarray) -> np.ndarray:
    """closest_index for every element of times_ns (vectorized)."""
    if len(stamps_ns) == 0:
        raise ValueError("no samples to match against")
    times_ns = np.asarray(times_ns, dtype=np.int64)
    right = np.searchsorted(stamps_ns, times_ns, side="left")
    right = np.clip(right, 1, len(stamps_ns) - 1) if len(stamps_ns) > 1 else np.zeros_like(right)
    left = np.maximum(right - 1, 0)
    take_left = (times_ns - stamps_ns[left]) <= (stamps_ns[right] - times_ns)
    return np.where(take_left, left, right)


def k_closest_indices(stamps_ns: np.ndarray, t_ns: int, k: int) -> np.ndarray:
    """The k samples closest to t_ns, closest first (fewer when the stream has fewer)."""
    if k < 1:
        raise ValueError(f"k must be at least 1, got {k}")
    n = len(stamps_ns)
    if n == 0:
        raise ValueError("no samples to match against")
    centre = int(np.searchsorted(stamps_ns, t_ns, side="left"))
    lo, hi = max(0, centre - k), min(n, centre + k)
    window = np.arange(lo, hi)
    distance = np.abs(stamps_ns[window].astype(np.int64) - int(t_ns))
    order = np.lexsort((window, distance))  # by distance, then earlier first
    return window[order[:k]]


def held_index(stamps_ns: np.ndarray, t_ns: int) -> Optional[int]:
    """The latest sample stamped at or before t_ns (a held/latched state), or None."""
    index = int(np.searchsorted(stamps_ns, t_ns, side="right")) - 1
    return index if index >= 0 else None


def bracket(stamps_ns: np.ndarray, t_ns: int) -> Optional[tuple]:
    """(i0, i1) with stamps[i0] <= t_ns <= stamps[i1], i1 = i0 + 1 where possible; None outside."""
    n = len(stamps_ns)
    if n == 0 or t_ns < stamps_ns[0] or t_ns > stamps_ns[-1]:
        return None
    i1 = int(np.searchsorted(stamps_ns, t_ns, side="left"))
    if stamps_ns[i1] == t_ns:
        return i1, i1
    return i1 - 1, i1


def interpolation_weight(t0_ns: int, t1_ns: int, t_ns: int) -> float:
    """Fraction of the way from t0 to t1 at t (0 when the two stamps are equal)."""
    span_ns = int(t1_ns) - int(t0_ns)
    return 0.0 if span_ns == 0 else (int(t_ns) - int(t0_ns)) / span_ns


def lerp(v0: np.ndarray, v1: np.ndarray, weight: float) -> np.ndarray:
    return np.asarray(v0, dtype=float) + (np.asarray(v1, dtype=float) - np.asarray(v0, dtype=float)) * weight


def slerp(q0: Sequence[float], q1: Sequence[float], weight: float) -> np.ndarray:
    """Spherical interpolation of unit quaternions (x, y, z, w) along the shorter arc."""
    a = np.asarray(q0, dtype=float)
    b = np.asarray(q1, dtype=float)
    a = a / np.linalg.norm(a)
    b = b / np.linalg.norm(b)
    dot = float(np.dot(a, b))
    if dot < 0.0:  # q and -q are the same rotation: take the short way round
        b, dot = -b, -dot
    if dot > _SLERP_LINEAR_DOT:
        out = a + (b - a) * weight
        return out / np.linalg.norm(out)
    theta = np.arccos(min(dot, 1.0))
    sin_theta = np.sin(theta)
    return (np.sin((1.0 - weight) * theta) * a + np.sin(weight * theta) * b) / sin_theta


@dataclasses.dataclass(frozen=True)
class Interpolated:
    """A value at exactly t_ns from the samples i0 <= t <= i1 (i0 == i1 on an exact hit)."""

    value: np.ndarray
    i0: int
    i1: int
    weight: float


def interpolate_columns(stamps_ns: np.ndarray, values: np.ndarray, t_ns: int,
                        quaternion_columns: Optional[slice] = None) -> Optional[Interpolated]:
    """Linear interpolation of every column at t_ns; the quaternion columns (x y z w) by slerp.

    None when t_ns lies outside the stream (no extrapolation).
    """
    pair = bracket(stamps_ns, t_ns)
    if pair is None:
        return None
    i0, i1 = pair
    weight = interpolation_weight(stamps_ns[i0], stamps_ns[i1], t_ns)
    value = lerp(values[i0], values[i1], weight)
    if quaternion_columns is not None:
        value[quaternion_columns] = slerp(values[i0][quaternion_columns], values[i1][quaternion_columns],
                                          weight)
    return Interpolated(value=value, i0=i0, i1=i1, weight=weight)


def uniform_timeline(start_ns: int, end_ns: int, fps: float) -> np.ndarray:
    """Reference times start, start + 1/fps, ... <= end, in integer ns (no accumulated rounding)."""
    if fps <= 0:
        raise ValueError(f"fps must be positive, got {fps}")
    if end_ns < start_ns:
        return np.zeros(0, dtype=np.int64)
    count = int(np.floor((end_ns - start_ns) * fps / 1e9)) + 1
    return start_ns + np.round(np.arange(count) * (1e9 / fps)).astype(np.int64)


def overlap(spans_ns: Sequence[tuple]) -> Optional[tuple]:
    """(latest start, earliest end) of (first, last) stamp spans, or None when they never overlap."""
    start_ns = max(span[0] for span in spans_ns)
    end_ns = min(span[1] for span in spans_ns)
    return (start_ns, end_ns) if start_ns <= end_ns else None


#: nominal_period_ns: the shortest common interval is the median of the intervals at most this
#: much longer than the NOMINAL_PERIOD_QUANTILE one (a cluster, not one jittered value).
NOMINAL_PERIOD_QUANTILE = 0.05
NOMINAL_PERIOD_CLUSTER = 1.5


def nominal_period_ns(stamps_ns: np.ndarray) -> Optional[int]:
    """A stream's frame period as published, from its shortest common stamp interval; None with
    under 2 distinct stamps. Unlike the median, it does not grow when frames were lost: with 90 %
    of frames lost at random, one interval in ten is still a single period."""
    intervals = np.diff(np.asarray(stamps_ns, dtype=np.int64))
    intervals = np.sort(intervals[intervals > 0])
    if not len(intervals):
        return None
    shortest = intervals[int(NOMINAL_PERIOD_QUANTILE * (len(intervals) - 1))]
    cluster = intervals[intervals <= NOMINAL_PERIOD_CLUSTER * shortest]
    return int(np.median(cluster))


def median_period_ns(stamps_ns: np.ndarray) -> Optional[int]:
    """Median spacing of a stream's stamps (its rate is 1e9 / this), None with under 2 samples."""
    if len(stamps_ns) < 2:
        return None
    return int(np.median(np.diff(stamps_ns)))
