"""Frame order checks: contiguous indices from 0 and increasing left stamps.

The validator reports them as E_INDEX_GAP / E_STAMP_ORDER; the toolbox (process.py, sync_report.py,
surgsync.dataset) runs the same checks when it opens a clip, so that a damaged clip is never
processed, reported or loaded as if it were whole without a word.
"""
from __future__ import annotations

from typing import List, Sequence

import numpy as np

from .reader import RawClip


def index_gap_problem(indices: Sequence[int]) -> List[str]:
    """'frame indices are not contiguous ...' when ``indices`` is not 0, 1, ..., n-1; else []."""
    if list(indices) == list(range(len(indices))):
        return []
    missing = sorted(set(range(max(indices) + 1)) - set(indices)) if indices else []
    return [f"frame indices are not contiguous from 0 ({len(indices)} frames, missing {missing[:5]}"
            f"{' ...' if len(missing) > 5 else ''})"]


def stamp_order_problem(indices: Sequence[int], left_stamps_ns: Sequence[int]) -> List[str]:
    """'left image stamps go backwards or repeat ...' at the first frame whose left stamp is not after the
    previous frame's; else []."""
    stamps = np.asarray(left_stamps_ns, dtype=np.int64)
    bad = np.nonzero(np.diff(stamps) <= 0)[0]
    if not bad.size:
        return []
    at = int(bad[0]) + 1
    return [f"left image stamps go backwards or repeat at frame {indices[at]} ({(stamps[at] - stamps[at - 1]) / 1e6:+.3f} ms "
            f"after frame {indices[at - 1]}; {bad.size} such frame(s))"]


def frame_order_problems(clip: RawClip) -> List[str]:
    """Both checks on a clip (reads every time_syn file's left stamp)."""
    indices = clip.indices
    left = [clip.time_syn(index)["images"]["left"] for index in indices]
    return index_gap_problem(indices) + stamp_order_problem(indices, left)
