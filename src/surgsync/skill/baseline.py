"""Kinematics-only baseline: gradient-boosted trees on per-segment motion features.

Per segment and PSM (from the 14-D kinematic stream, at the clip's frame rate): path length per
second, mean and spread of the tip speed, the share of frames nearly still (idle), the RMS of the
frame-to-frame velocity change (tremor, jerk) and the jaw's travel per second and spread. Trees
(sklearn GradientBoostingRegressor) learn each segment's clip GRS total; a clip's prediction is
the length-weighted mean over its segments.
"""
from __future__ import annotations

from typing import List, Sequence, Tuple

import numpy as np

IDLE_SPEED_MPS = 0.005
FEATURE_NAMES = tuple(f"{arm}.{name}" for arm in ("PSM1", "PSM2")
                      for name in ("path_mps", "speed_mean", "speed_std", "idle_share",
                                   "dv_rms", "jaw_travel_radps", "jaw_std"))


def segment_features(kinematics: np.ndarray, fps: float) -> np.ndarray:
    """FEATURE_NAMES for one segment of a (frames, 14) kinematic stream."""
    duration_s = max(len(kinematics) - 1, 1) / fps
    values = []
    for arm in range(2):
        position = kinematics[:, 3 * arm:3 * arm + 3]
        velocity = kinematics[:, 6 + 3 * arm:9 + 3 * arm]
        jaw = kinematics[:, 12 + arm]
        path = np.linalg.norm(np.diff(position, axis=0), axis=1).sum()
        speed = np.linalg.norm(velocity, axis=1)
        dv = np.linalg.norm(np.diff(velocity, axis=0), axis=1) if len(velocity) > 1 else np.zeros(1)
        values += [path / duration_s, speed.mean(), speed.std(), (speed < IDLE_SPEED_MPS).mean(),
                   float(np.sqrt((dv ** 2).mean())), np.abs(np.diff(jaw)).sum() / duration_s,
                   jaw.std()]
    return np.asarray(values, np.float64)


def clip_segments(kinematics: np.ndarray, segments, fps: float,
                  min_frames: int) -> Tuple[np.ndarray, np.ndarray]:
    usable = [(a, b) for a, b in segments if b - a >= min_frames] or [(0, len(kinematics))]
    features = np.stack([segment_features(kinematics[a:b], fps) for a, b in usable])
    return features, np.array([b - a for a, b in usable], np.float64)


def fit_predict(train: Sequence[Tuple[np.ndarray, np.ndarray]], train_totals: Sequence[float],
                test: Sequence[Tuple[np.ndarray, np.ndarray]], seed: int) -> List[float]:
    """``train``/``test``: per clip (segment features, segment lengths); clip GRS predictions."""
    from sklearn.ensemble import GradientBoostingRegressor
    x = np.concatenate([f for f, _ in train])
    y = np.concatenate([np.full(len(f), t) for (f, _), t in zip(train, train_totals)])
    trees = GradientBoostingRegressor(n_estimators=200, max_depth=2, learning_rate=0.05,
                                      subsample=0.8, random_state=seed).fit(x, y)
    return [float(np.average(trees.predict(f), weights=w)) for f, w in test]
