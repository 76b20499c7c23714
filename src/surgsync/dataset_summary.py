"""The paper's Table I for any data root: clips, frames and duration by case type, skill level,
task and user (rosrun surgsync dataset_summary.py <data_root>): a text table, a CSV and a plot.

A clip's task is its meta_data.json `task`, else the task of its most common phase label (the
released toolbox's rule: phase "1" single_interrupted_stitch, ...), else "unlabelled". Its duration
is the span of its left image stamps plus one median frame period.
"""
from __future__ import annotations

import argparse
import collections
import csv
import dataclasses
import pathlib
import sys
from typing import Dict, List, Optional, Sequence

import numpy as np

from .clip import RawClip, schema
from .clip.errors import ClipError
from .process.pipeline import find_clips

#: The released toolbox takes a clip's task from its most common phase (its raw clip format).
TASK_OF_PHASE = {"1": "single_interrupted_stitch", "2": "cold_cut_dissection", "3": "peg_transfer",
                 "4": "tissue_manipulation", "5": "cold_cut_dissection_intestine",
                 "6": "cold_cut_dissection_skin_peel"}
UNKNOWN = "unknown"
GROUPINGS = ("case_type", "skill_level", "task", "user_id")


@dataclasses.dataclass(frozen=True)
class ClipSummary:
    path: pathlib.Path
    variant: str
    frames: int
    duration_s: float
    case_type: str
    skill_level: str
    task: str
    user_id: str


def _text(value) -> str:
    return str(value) if value not in (None, "") else UNKNOWN


def _task(clip: RawClip, meta: dict) -> str:
    if meta.get("task"):
        return str(meta["task"])
    phases = collections.Counter(p for p in (clip.phase(i) for i in clip.indices) if p)
    if not phases:
        return "unlabelled"
    return TASK_OF_PHASE.get(phases.most_common(1)[0][0], "other")


def summarize_clip(path: pathlib.Path) -> ClipSummary:
    clip = RawClip(path)
    left_ns = np.asarray([clip.time_syn(i)["images"]["left"] for i in clip.indices], dtype=np.int64)
    duration_s = 0.0
    if len(left_ns) > 1:
        duration_s = float(left_ns[-1] - left_ns[0] + np.median(np.diff(left_ns))) / 1e9
    meta = clip.meta()
    return ClipSummary(path=path, variant=clip.variant.value, frames=len(left_ns), duration_s=duration_s,
                       case_type=_text(meta.get("case_type")), skill_level=_text(meta.get("operator_skill_level")),
                       task=_task(clip, meta), user_id=_text(meta.get("user_id")))


def summarize_root(root) -> List[ClipSummary]:
    paths = [p for p in find_clips(root) if not (p / schema.IN_PROGRESS_MARKER).exists()]
    if not paths:
        raise ClipError(f"no finished clips under {root} (expected <root>/<online*|offline*>/<index>/)")
    return [summarize_clip(p) for p in paths]


def table_rows(clips: Sequence[ClipSummary]) -> List[Dict[str, object]]:
    """One row per (grouping, value) and a total: clips, frames, duration in minutes, users."""
    rows = []
    for grouping in GROUPINGS:
        groups: Dict[str, List[ClipSummary]] = collections.defaultdict(list)
        for clip in clips:
            groups[getattr(clip, grouping)].append(clip)
        for value in sorted(groups):
            members = groups[value]
            rows.append({"grouping": grouping, "value": value, "clips": len(members),
                         "frames": sum(c.frames for c in members),
                         "duration_min": round(sum(c.duration_s for c in members) / 60.0, 3),
                         "users": len({c.user_id for c in members})})
    rows.append({"grouping": "total", "value": "all", "clips": len(clips), "frames": sum(c.frames for c in clips),
                 "duration_min": round(sum(c.duration_s for c in clips) / 60.0, 3),
                 "users": len({c.user_id for c in clips})})
    return rows


def format_table(rows: Sequence[Dict[str, object]]) -> str:
    lines = [f"{'by':<12} {'value':<32} {'clips':>6} {'frames':>9} {'minutes':>9} {'users':>6}"]
    for row in rows:
        lines.append(f"{row['grouping']:<12} {str(row['value']):<32} {row['clips']:>6} {row['frames']:>9} "
                     f"{row['duration_min']:>9.2f} {row['users']:>6}")
    return "\n".join(lines)


def write_csv(rows: Sequence[Dict[str, object]], path: pathlib.Path) -> None:
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def plot(rows: Sequence[Dict[str, object]], path: pathlib.Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for ax, grouping in zip(axes, ("case_type", "skill_level", "task")):
        group = [r for r in rows if r["grouping"] == grouping]
        ax.barh([str(r["value"]) for r in group], [r["duration_min"] for r in group])
        ax.set_title(f"duration by {grouping.replace('_', ' ')}")
        ax.set_xlabel("minutes")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="dataset_summary.py", description=__doc__.splitlines()[0])
    parser.add_argument("data_root")
    parser.add_argument("--out", default=None, help="output folder (default <data_root>/dataset_summary)")
    parser.add_argument("--no-plot", action="store_true", help="skip the PNG")
    args = parser.parse_args(argv)
    try:
        clips = summarize_root(args.data_root)
    except ClipError as err:
        print(f"dataset_summary: error: {err}", file=sys.stderr)
        return 1
    rows = table_rows(clips)
    out = pathlib.Path(args.out) if args.out else pathlib.Path(args.data_root) / "dataset_summary"
    out.mkdir(parents=True, exist_ok=True)
    write_csv(rows, out / "summary.csv")
    if not args.no_plot:
        plot(rows, out / "summary.png")
    print(format_table(rows))
    print(f"\ndataset_summary: {len(clips)} clip(s); written to {out}")
    return 0
