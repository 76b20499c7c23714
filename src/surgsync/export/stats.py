"""Feature statistics as LeRobot keeps them (meta/stats.json, stats/<feature>/<stat> per episode).

Per feature: min, max, mean, std (population), count (frames) and the quantiles q01, q10, q50, q90,
q99, element-wise. Unlike LeRobot's recorder, which estimates image statistics from a sample of
downscaled frames, these are exact: vectors over every frame, images over every pixel of every
frame (through per-channel histograms, which also add up exactly across episodes). Image
statistics are per RGB channel, scaled to [0, 1], shaped (3, 1, 1) as LeRobot expects.
NaN (a field a clip lacks in some frames) is left out of every statistic but count.
"""
from __future__ import annotations

from typing import Dict, Sequence

import numpy as np

QUANTILES = {"q01": 0.01, "q10": 0.10, "q50": 0.50, "q90": 0.90, "q99": 0.99}
PIXEL_LEVELS = 256


def vector_stats(values: np.ndarray) -> Dict[str, np.ndarray]:
    """Statistics of a (frames, elements) array (a (frames,) array counts as one element)."""
    values = np.asarray(values)
    if values.ndim == 1:
        values = values[:, None]
    integer = np.issubdtype(values.dtype, np.integer)
    data = values.astype(np.float64)
    present = ~np.isnan(data).all(axis=0)
    stats: Dict[str, np.ndarray] = {}
    with np.errstate(invalid="ignore"), _quiet_all_nan():
        for key, reduce in (("min", np.nanmin), ("max", np.nanmax), ("mean", np.nanmean), ("std", np.nanstd)):
            stats[key] = np.where(present, reduce(data, axis=0), np.nan)
        for key, q in QUANTILES.items():
            stats[key] = np.where(present, np.nanquantile(data, q, axis=0), np.nan)
    if integer:  # integer features keep integer extremes, as LeRobot writes them
        stats["min"], stats["max"] = values.min(axis=0), values.max(axis=0)
    stats["count"] = np.array([len(values)], dtype=np.int64)
    return stats


class _quiet_all_nan:
    """numpy warns on an all-NaN column; those columns are set to NaN explicitly instead."""

    def __enter__(self):
        import warnings
        self._catch = warnings.catch_warnings()
        self._catch.__enter__()
        warnings.simplefilter("ignore", RuntimeWarning)

    def __exit__(self, *exc):
        return self._catch.__exit__(*exc)


def channel_histogram(rgb: np.ndarray) -> np.ndarray:
    """(3, 256) pixel counts of one HxWx3 uint8 image, per channel."""
    flat = rgb.reshape(-1, 3)
    return np.stack([np.bincount(flat[:, c], minlength=PIXEL_LEVELS) for c in range(3)]).astype(np.int64)


def image_stats(histogram: np.ndarray, frames: int) -> Dict[str, np.ndarray]:
    """Statistics of every pixel counted in ``histogram`` (3, 256), scaled to [0, 1], shaped (3, 1, 1)."""
    levels = np.arange(PIXEL_LEVELS, dtype=np.float64)
    counts = histogram.astype(np.float64)
    total = counts.sum(axis=1)
    mean = counts @ levels / total
    variance = np.maximum(counts @ (levels ** 2) / total - mean ** 2, 0.0)
    cdf = np.cumsum(counts, axis=1) / total[:, None]

    def first_level(mask: np.ndarray) -> np.ndarray:
        return np.argmax(mask, axis=1).astype(np.float64)

    stats = {"min": first_level(histogram > 0), "max": PIXEL_LEVELS - 1 - first_level(histogram[:, ::-1] > 0),
             "mean": mean, "std": np.sqrt(variance)}
    for key, q in QUANTILES.items():
        stats[key] = first_level(cdf >= q - 1e-12)  # the smallest level with at least q of the pixels
    out = {key: (value / (PIXEL_LEVELS - 1)).reshape(3, 1, 1) for key, value in stats.items()}
    out["count"] = np.array([frames], dtype=np.int64)
    return out


def to_json(stats: Dict[str, np.ndarray]) -> Dict[str, list]:
    return {key: np.asarray(value).tolist() for key, value in stats.items()}


def stat_keys() -> Sequence[str]:
    return ("min", "max", "mean", "std", "count") + tuple(QUANTILES)
