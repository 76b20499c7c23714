"""The clips an export reads, and one pass over each clip's frames (everything but the images)."""
from __future__ import annotations

import dataclasses
import pathlib
from typing import Dict, List, Optional, Sequence

import numpy as np

from ..clip import RawClip, schema
from ..clip.errors import ClipError
from ..clip.order import frame_order_problems
from ..dataset_summary import _task as clip_task  # one rule for a clip's task: Table I's and the export's
from ..process.pipeline import find_clips
from .features import VectorLayout, frame_values

#: A camera period this far from 1/fps (relative) makes the fps ambiguous: the user must pick it.
FPS_TOLERANCE = 0.05


def is_clip(path: pathlib.Path) -> bool:
    return (path / "time_syn").is_dir() or (path / "image" / "left").is_dir()


def collect_clips(inputs: Sequence, warn) -> List[RawClip]:
    """Clips of every input, in order: a clip folder, or a data root (all its finished clips)."""
    clips: List[RawClip] = []
    for given in inputs:
        path = pathlib.Path(given)
        if not path.exists():
            raise ClipError(f"{path} does not exist")
        if not path.is_dir():
            raise ClipError(f"{path} is not a folder (give a clip folder or a data root)")
        if is_clip(path):
            clip = RawClip(path)
            if clip.in_progress:
                raise ClipError(f"{path} is still being recorded ({schema.IN_PROGRESS_MARKER} exists)")
            clips.append(clip)
            continue
        found = find_clips(path)
        finished = [p for p in found if not (p / schema.IN_PROGRESS_MARKER).exists()]
        for p in sorted(set(found) - set(finished)):
            warn(f"{p} is still being recorded: left out")
        if not finished:
            raise ClipError(f"no clips under {path} (expected a clip folder, or <data_root>/<online*|offline*>/<index>/)")
        clips += [RawClip(p) for p in finished]
    for clip in clips:
        if not len(clip):
            raise ClipError(f"{clip.path} has no frames (no time_syn/<i>.json)")
    return clips


@dataclasses.dataclass
class ClipFrames:
    """One clip read once: per-frame stamps, kinematic vectors and contact, in frame order."""

    clip: RawClip
    task: str
    indices: List[int]
    left_stamp_ns: np.ndarray                 # (frames,) int64
    values: List[Dict[str, np.ndarray]]       # per frame: arm -> structured kinematic value
    contact: np.ndarray                       # (frames, 2) int64, PSM1 and PSM2

    def vectors(self, layout: VectorLayout) -> np.ndarray:
        return np.stack([layout.vector(v) for v in self.values]) if self.values else np.zeros((0, layout.size))

    def median_period_ns(self) -> Optional[float]:
        return float(np.median(np.diff(self.left_stamp_ns))) if len(self.left_stamp_ns) > 1 else None


def read_clip(clip: RawClip, arms: Sequence[str], layouts: Sequence[VectorLayout],
              task: Optional[str], warn) -> ClipFrames:
    for problem in frame_order_problems(clip):
        warn(f"{clip.path}: {problem} (exported as it is, in file order)")
    stamps, values, contact = [], [], []
    for index in clip.indices:
        stamps.append(clip.time_syn(index)["images"]["left"])
        values.append(frame_values({arm: clip.kinematics(arm, index) for arm in arms}, layouts))
        labels = clip.contact(index) or {}
        # A PSM without a contact sensor is written 0 (the raw clip format), so absent means 0 too.
        contact.append([int(labels.get(arm) or 0) for arm in schema.CONTACT_ARMS])
    return ClipFrames(clip=clip, task=task or clip_task(clip, clip.meta()), indices=list(clip.indices),
                      left_stamp_ns=np.asarray(stamps, dtype=np.int64), values=values,
                      contact=np.asarray(contact, dtype=np.int64).reshape(-1, 2))


def dataset_fps(frames: Sequence[ClipFrames], fps: Optional[int]) -> int:
    """The one frame rate of the dataset: ``fps`` if given, else the clips' common camera rate."""
    if fps is not None:
        if fps <= 0:
            raise ClipError(f"--fps must be positive, got {fps}")
        return int(fps)
    rates = {}
    for clip in frames:
        period_ns = clip.median_period_ns()
        if period_ns is None or period_ns <= 0:
            continue
        rate_hz = 1e9 / period_ns
        rounded = max(1, int(round(rate_hz)))
        if abs(rate_hz - rounded) / rounded > FPS_TOLERANCE:
            raise ClipError(f"{clip.clip.path} runs at {rate_hz:.2f} Hz, not near a whole rate: pass --fps")
        rates.setdefault(rounded, []).append(clip.clip.path)
    if not rates:
        raise ClipError("no clip has two frames to take a frame rate from: pass --fps")
    if len(rates) > 1:
        listing = ", ".join(f"{hz} Hz ({len(paths)} clips)" for hz, paths in sorted(rates.items()))
        raise ClipError(f"the clips run at different rates: {listing}; LeRobot has one fps per dataset: pass --fps")
    return next(iter(rates))
