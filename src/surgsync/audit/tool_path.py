"""Where the kinematics put each tool tip in each camera image, as a function of time.

The chain is the reproject stage's own (``surgsync.process.reproject``: hand-eye file, pose topic,
tip offset, ECM motion, camera model with distortion), built by its ``plan`` from the user's process
configuration, so that the audit and the stage can never disagree on where a tool projects. Per frame
the tip point (left camera frame) is taken at the stamp of the arm's pose topic; between samples the
point moves linearly, and it is projected at every sample and half-way between samples (the image
path is piecewise linear between those nodes). Interpolation never bridges a gap in the kinematics
longer than ``MAX_GAP_FACTOR`` sample intervals.
"""
from __future__ import annotations

import dataclasses
import pathlib
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..clip import RawClip, schema
from ..clip.errors import ClipError
from ..process import reproject
from ..process.common import has_images
from ..process.config import load_config
from ..process.errors import ProcessError
from .errors import SyncAuditError

CAMERAS = ("left", "right", "side")
#: Interpolation never bridges two kinematic samples further apart than this many median intervals.
MAX_GAP_FACTOR = 3.0


@dataclasses.dataclass(frozen=True)
class ToolPath:
    """One PSM's projected tip in one camera: nodes (time in s from the clip's first left stamp,
    working-resolution pixel, depth in m) and the kinematic sample times that bound valid queries."""

    arm: str
    camera: str
    node_s: np.ndarray        # (n,) increasing
    uv_px: np.ndarray         # (n, 2); NaN where the tip is behind the camera
    depth_m: np.ndarray       # (n,)
    sample_s: np.ndarray      # (m,) the kinematic samples' times
    max_gap_s: float
    jacobian_px_per_mm: np.ndarray  # (n, 2, 3): d(pixel) / d(tip point in the left camera frame, mm)

    def at(self, times_s: np.ndarray) -> np.ndarray:
        """Pixel (u, v) at each time (any shape, seconds); NaN outside the samples or across a gap."""
        times = np.asarray(times_s, dtype=np.float64)
        flat = times.reshape(-1)
        u = np.interp(flat, self.node_s, self.uv_px[:, 0], left=np.nan, right=np.nan)
        v = np.interp(flat, self.node_s, self.uv_px[:, 1], left=np.nan, right=np.nan)
        after = np.clip(np.searchsorted(self.sample_s, flat, side="left"), 1, len(self.sample_s) - 1)
        gap = self.sample_s[after] - self.sample_s[after - 1]
        bad = gap > self.max_gap_s
        u[bad] = np.nan
        v[bad] = np.nan
        return np.stack([u, v], axis=-1).reshape(times.shape + (2,))

    def jacobian_at(self, times_s: np.ndarray) -> np.ndarray:
        """(..., 2, 3) pixel change per mm of tip displacement (pinhole part of the camera model)."""
        flat = np.asarray(times_s, dtype=np.float64).reshape(-1)
        columns = [np.interp(flat, self.node_s, self.jacobian_px_per_mm[:, r, c]) for r in range(2) for c in range(3)]
        return np.stack(columns, axis=-1).reshape(np.shape(times_s) + (2, 3))

    def depth_at(self, times_s: np.ndarray) -> np.ndarray:
        return np.interp(np.asarray(times_s, dtype=np.float64), self.node_s, self.depth_m,
                         left=np.nan, right=np.nan)


def select_cameras(clip: RawClip) -> Tuple[List[str], Dict[str, str]]:
    """Cameras to audit (left first) and, for a camera with images that cannot be audited, why not."""
    folder = clip.path / schema.CALIBRATION_FOLDER
    if not has_images(clip, "left"):
        raise SyncAuditError(f"{clip.path}: the clip has no left images (image/left/)")
    if not (folder / "left.yaml").is_file():
        raise SyncAuditError(f"{clip.path}: {schema.CALIBRATION_FOLDER}/left.yaml is missing: the audit "
                             "projects the tool through the left camera model")
    cameras, skipped = ["left"], {}
    for camera in CAMERAS[1:]:
        if not has_images(clip, camera):
            continue
        if (folder / f"{camera}.yaml").is_file():
            cameras.append(camera)
        else:
            skipped[camera] = f"no {schema.CALIBRATION_FOLDER}/{camera}.yaml (camera model of the {camera} camera)"
    return cameras, skipped


def select_arms(clip: RawClip) -> Tuple[List[str], Dict[str, str]]:
    """PSMs with kinematics and a hand-eye file; the others with the reason they are left out."""
    psms = [arm for arm in clip.arms() if arm in schema.PSM_ARMS]
    if not psms:
        raise SyncAuditError(f"{clip.path}: the clip has no PSM kinematics (kinematic/PSM1/, ...)")
    arms, skipped = [], {}
    for arm in psms:
        try:
            reproject.find_hand_eye(clip, arm)
            arms.append(arm)
        except ProcessError:
            skipped[arm] = (f"no {schema.HAND_EYE_FOLDER}/{arm}-registration-open-cv.json or "
                            f"{arm}-registration-dVRK.json")
    if not arms:
        names = " or ".join(f"{arm}-registration-open-cv.json / {arm}-registration-dVRK.json" for arm in psms)
        raise SyncAuditError(f"{clip.path}: no hand-eye file in {schema.HAND_EYE_FOLDER}/ ({names}): the "
                             "audit needs camera <- PSM base to project the tool")
    return arms, skipped


def reproject_context(clip: RawClip, arms: Sequence[str], cameras: Sequence[str],
                      config_path: Optional[pathlib.Path] = None):
    """The reproject stage's context (camera models, hand-eye, pose topic, ECM motion) for raw images."""
    try:
        config = dict(load_config(config_path)["reproject"])
        config.update(arms=list(arms), cameras=list(cameras), image_space="raw")
        return reproject.plan(clip, config, clip.path / "preprocess" / reproject.NAME).context
    except ProcessError as err:
        raise SyncAuditError(f"{clip.path}: {err}") from err


def _tip_samples(clip: RawClip, context, arms: Sequence[str], t_ref_ns: int) -> Dict[str, Tuple[np.ndarray, np.ndarray]]:
    """Per arm: (sample time in s, tip point in the left camera frame (n, 3)), sorted, unique times."""
    found: Dict[str, Tuple[List[float], List[np.ndarray]]] = {arm: ([], []) for arm in arms}
    for index in clip.indices:
        stamps = clip.time_syn(index)
        try:
            motion = reproject.camera_motion(context, clip, index)
        except ClipError:
            motion = None  # no ECM pose in this frame: its tips are unknown
        for arm in arms:
            point = reproject.tip_in_camera(context, clip, arm, index, motion)
            if point is None:
                continue
            stamp_ns = stamps["kinematics"].get(arm, {}).get(context.pose_topic, stamps["images"]["left"])
            found[arm][0].append((stamp_ns - t_ref_ns) / 1e9)
            found[arm][1].append(np.asarray(point, dtype=float))
    samples = {}
    for arm, (times, points) in found.items():
        if len(times) < 2:
            continue
        times_s = np.asarray(times)
        order = np.argsort(times_s, kind="stable")
        times_s, points_m = times_s[order], np.asarray(points)[order]
        keep = np.concatenate([[True], np.diff(times_s) > 0])  # a sample repeated in two frames
        samples[arm] = (times_s[keep], points_m[keep])
    return samples


def _pinhole_jacobian(model, points_left_m: np.ndarray) -> np.ndarray:
    """(n, 2, 3) d(pixel)/d(point in the left camera frame, m) of the camera's pinhole part (focal
    lengths of K or P; distortion left out: the audit only uses it to model a small registration error)."""
    matrix = np.asarray(model.matrix, dtype=float)
    fx, fy = matrix[0, 0], matrix[1, 1]
    camera = points_left_m @ np.asarray(model.rotation, float).T + np.asarray(model.translation, float)
    x, y, z = camera[:, 0], camera[:, 1], np.where(camera[:, 2] > 0, camera[:, 2], np.nan)
    zeros = np.zeros_like(z)
    in_camera = np.stack([np.stack([fx / z, zeros, -fx * x / z ** 2], axis=1),
                          np.stack([zeros, fy / z, -fy * y / z ** 2], axis=1)], axis=1)
    return np.nan_to_num(in_camera @ np.asarray(model.rotation, float))


def tool_paths(clip: RawClip, context, arms: Sequence[str], scales: Dict[str, float],
               t_ref_ns: int) -> Dict[str, Dict[str, ToolPath]]:
    """{camera: {arm: ToolPath}} in working-resolution pixels (``scales[camera]`` times the calibrated
    size) for every camera of ``scales``."""
    cameras = list(scales)
    paths: Dict[str, Dict[str, ToolPath]] = {camera: {} for camera in cameras}
    for arm, (times_s, points) in _tip_samples(clip, context, arms, t_ref_ns).items():
        node_s = np.empty(2 * len(times_s) - 1)
        node_s[0::2] = times_s
        node_s[1::2] = 0.5 * (times_s[:-1] + times_s[1:])
        nodes = np.empty((len(node_s), 3))
        nodes[0::2] = points
        nodes[1::2] = 0.5 * (points[:-1] + points[1:])
        max_gap_s = MAX_GAP_FACTOR * float(np.median(np.diff(times_s)))
        for camera in cameras:
            model = context.cameras[camera]
            projected = np.array([model.project(point) for point in nodes])
            uv = (projected[:, :2] + 0.5) * scales[camera] - 0.5  # pixel centres at integers at both resolutions
            uv[projected[:, 2] < context.min_depth_m] = np.nan
            jacobian = _pinhole_jacobian(model, nodes) * scales[camera] * 1e-3
            paths[camera][arm] = ToolPath(arm, camera, node_s, uv, projected[:, 2], times_s, max_gap_s, jacobian)
    return paths
