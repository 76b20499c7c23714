"""Time units: every stamp and duration in surgsync is integer nanoseconds (`_ns`); these are the
only conversions to and from milliseconds and seconds, for scalars and numpy arrays alike."""
from __future__ import annotations

import numpy as np

NS_PER_S = 1_000_000_000
NS_PER_MS = 1_000_000


def ns_to_ms(value_ns):
    """Nanoseconds to milliseconds: a float for a scalar, a float64 array for an array."""
    if np.ndim(value_ns) == 0:
        return float(value_ns) / NS_PER_MS
    return np.asarray(value_ns, dtype=np.float64) / NS_PER_MS


def ns_to_s(value_ns):
    """Nanoseconds to seconds: a float for a scalar, a float64 array for an array."""
    if np.ndim(value_ns) == 0:
        return float(value_ns) / NS_PER_S
    return np.asarray(value_ns, dtype=np.float64) / NS_PER_S


def ms_to_ns(value_ms: float) -> int:
    """Milliseconds to whole nanoseconds (rounded)."""
    return int(round(float(value_ms) * NS_PER_MS))


def s_to_ns(value_s: float) -> int:
    """Seconds to whole nanoseconds (rounded)."""
    return int(round(float(value_s) * NS_PER_S))
