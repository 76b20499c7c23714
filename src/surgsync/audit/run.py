"""audit_clip: the lag of every camera of one clip (see the package docstring for the method)."""
from __future__ import annotations

import dataclasses
import pathlib
from typing import Dict, List, Optional

import numpy as np

from ..clip import RawClip, schema
from ..clip.order import index_gap_problem, stamp_order_problem
from .errors import SyncAuditError
from .estimate import AuditSettings, CameraLag, audit_camera, block_bootstrap_weights, relative_lag
from .tool_path import reproject_context, select_arms, select_cameras, tool_paths
from .track import read_frames


@dataclasses.dataclass
class AuditResult:
    clip: pathlib.Path
    cameras: Dict[str, CameraLag]       # left, right, side, then right-left, side-left
    arms: List[str]
    notes: List[str]
    settings: AuditSettings
    frame_period_ms: float

    def summary(self) -> Dict[str, Dict]:
        """{camera: {"lag_ms", "ci_ms", "identifiable", "reason"}} (the --json file)."""
        return {name: dict(result.summary(), reason=result.reason) for name, result in self.cameras.items()}


def open_clip(path) -> RawClip:
    """The clip at ``path``, or SyncAuditError saying why it is none (or not one to audit yet)."""
    path = pathlib.Path(path)
    if not path.is_dir():
        raise SyncAuditError(f"{path} is not a folder")
    if not (path / "time_syn").is_dir():
        raise SyncAuditError(f"{path} is not a clip (no time_syn/ folder; expected <data_root>/<dataset>/<index>/)")
    clip = RawClip(path)
    if clip.in_progress:
        raise SyncAuditError(f"{path} is still being recorded ({schema.IN_PROGRESS_MARKER}): audit it once it is "
                             "finalized, or repair it with repair_clip.py")
    if len(clip.indices) < 3:
        raise SyncAuditError(f"{path} has {len(clip.indices)} frames: too few to audit")
    return clip


def image_stamps_s(clip: RawClip, cameras: List[str]):
    """(t_ref_ns: first left stamp, {camera: stamps in s from t_ref, NaN where the frame lacks it},
    frame-order problems)."""
    stamps = {camera: [] for camera in cameras}
    for index in clip.indices:
        images = clip.time_syn(index)["images"]
        for camera in cameras:
            stamps[camera].append(images.get(camera))
    left = np.asarray(stamps["left"], dtype=np.int64)
    t_ref_ns = int(left[0])
    seconds = {camera: np.array([np.nan if v is None else (v - t_ref_ns) / 1e9 for v in values])
               for camera, values in stamps.items()}
    problems = index_gap_problem(clip.indices) + stamp_order_problem(clip.indices, left)
    return t_ref_ns, seconds, problems


def audit_clip(path, settings: Optional[AuditSettings] = None, config_path=None) -> AuditResult:
    """Audit every camera of the clip at ``path``; ``config_path``: a process.yaml whose reproject
    section (pose topic, tip offset, ECM motion) overrides the defaults."""
    settings = settings or AuditSettings()
    clip = open_clip(path)
    cameras, skipped_cameras = select_cameras(clip)
    arms, skipped_arms = select_arms(clip)
    context = reproject_context(clip, arms, cameras, config_path)
    t_ref_ns, stamps, problems = image_stamps_s(clip, cameras)
    notes = [f"warning: {problem} (audited as it is)" for problem in problems]
    notes += [f"{arm} left out: {reason}" for arm, reason in skipped_arms.items()]
    scales = {camera: min(1.0, settings.work_width_px / context.cameras[camera].width) for camera in cameras}
    paths = tool_paths(clip, context, arms, scales, t_ref_ns)
    intervals = np.diff(stamps["left"])
    period_s = float(np.median(intervals[intervals > 0])) if (intervals > 0).any() else 1 / 30
    weights = block_bootstrap_weights(len(clip.indices), int(round(settings.block_s / period_s)),
                                      settings.bootstrap, settings.seed)
    results: Dict[str, CameraLag] = {}
    for camera in ("left", "right", "side"):
        if camera in skipped_cameras:
            results[camera] = CameraLag(camera, False, reason=skipped_cameras[camera])
            continue
        if camera not in cameras:
            continue
        model, scale = context.cameras[camera], scales[camera]
        size = (int(round(model.width * scale)), int(round(model.height * scale)))
        focal_px = float(np.asarray(model.matrix)[0, 0]) * scale
        results[camera] = audit_camera(
            camera, lambda camera=camera, scale=scale: read_frames(clip, camera, clip.indices, scale),
            stamps[camera], paths[camera], size, focal_px, settings, weights)
    for camera in ("right", "side"):
        if camera in results:
            results[f"{camera}-left"] = relative_lag(results[camera], results["left"])
    return AuditResult(clip.path, results, arms, notes, settings, period_s * 1e3)
