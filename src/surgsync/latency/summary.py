"""The one summary of a set of latencies, used by every report that states one.

sync_report.py (per topic, online and offline columns), detached_match's match_report.json and the
C++ recorders' reports (src/online/latency_stats.cpp writes the same keys) all give a latency as
``{"count", "mean_ms", "std_ms", "median_ms", "p99_ms", "max_ms"}``; an empty set is
``{"count": 0}`` with the other keys null, so a reader checks ``count`` before it reads a figure.
"""
from __future__ import annotations

import dataclasses
from typing import Dict, Iterable, Optional, Union

import numpy as np

from ..units import ns_to_ms

#: The keys of a latency summary, in the order the reports write them.
SUMMARY_KEYS = ("count", "mean_ms", "std_ms", "median_ms", "p99_ms", "max_ms")


@dataclasses.dataclass(frozen=True)
class LatencySummary:
    count: int
    mean_ms: Optional[float] = None
    std_ms: Optional[float] = None
    median_ms: Optional[float] = None
    p99_ms: Optional[float] = None
    max_ms: Optional[float] = None

    @classmethod
    def of_ns(cls, deltas_ns: Union[Iterable[int], np.ndarray]) -> "LatencySummary":
        """Summary of |delta| for deltas in ns (signed offsets are taken as their magnitude)."""
        values_ms = np.abs(ns_to_ms(np.asarray(list(deltas_ns) if not isinstance(deltas_ns, np.ndarray)
                                               else deltas_ns, dtype=np.int64)))
        return cls.of_ms(values_ms)

    @classmethod
    def of_ms(cls, values_ms) -> "LatencySummary":
        values_ms = np.abs(np.asarray(values_ms, dtype=float))
        if values_ms.size == 0:
            return cls(count=0)
        return cls(count=int(values_ms.size), mean_ms=float(values_ms.mean()), std_ms=float(values_ms.std()),
                   median_ms=float(np.median(values_ms)), p99_ms=float(np.percentile(values_ms, 99)),
                   max_ms=float(values_ms.max()))

    def to_dict(self) -> Dict[str, Optional[float]]:
        return {key: getattr(self, key) for key in SUMMARY_KEYS}


def latency_summary(deltas_ns) -> Dict[str, Optional[float]]:
    """The report dict of |delta| for deltas in ns: LatencySummary.of_ns(deltas_ns).to_dict()."""
    return LatencySummary.of_ns(deltas_ns).to_dict()
