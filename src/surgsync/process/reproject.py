"""Stage reproject: tool-tip positions from the kinematics projected into the cameras, Gaussian
heatmaps and attention images.

Chain, per PSM and frame: p_base = T(pose_topic) * p_tool (the PSM kinematics, PSM-base frame), with
p_tool the projected point in the reported tool frame: by default (``point: yaw_link``, as the paper)
the tool-yaw link point of the arm's tool type (``tools.py``: the wrist-yaw joint origin, from the
dVRK's instrument definitions), or with ``point: tip`` the pose origin plus ``tip_offset_m``;
p_cam = camera_T_base * p_base with camera_T_base from ``hand_eye_calibration/<PSM>-registration-*``
(camera <- PSM base, camera = left camera); the right camera sees R_stereo p_cam + T_stereo (raw and
resized) or the rectified model P2 R1 p_cam (rectified, the default: the heatmap multiplies the
rectified grey image, as in the paper). ``image_space: resized`` uses the resize stage's scaled
calibration and images; ``raw`` the clip's own.

ECM convention (``ecm_motion: relative``): the registration was taken with the ECM at pose E_ref
(``ecm_reference``: the first frame's ECM pose, or a given 4x4), the PSM bases stay fixed relative to
the ECM base, and the left camera sits at C = ``ecm_tip_T_camera`` in the ECM tip frame. With E_t the
ECM pose at frame t, camera_t_T_base = (E_t C)^-1 E_ref C camera_ref_T_base. With ``none`` the
registration holds for the whole clip (a static endoscope or a PSM base already set to the camera).

Pixel convention: OpenCV's, pixel (x, y) has its centre at integer x, y.
"""
from __future__ import annotations

import csv
import dataclasses
import enum
import logging
import pathlib
from typing import Any, Dict, List, NamedTuple, Optional, Sequence, Tuple

import numpy as np

from ..clip import RawClip, read_hand_eye, schema
from ..clip.calibration import CameraCalibration
from ..clip.errors import ClipError
from . import rectify, resize
from .common import has_images, frame_file, read_image, require_finished, to_gray, write_png
from .errors import ConfigError, StageInputError
from .stage import StagePlan
from .tools import projected_point, resolve_tool_types

NAME = "reproject"
#: Every stage it may read (a redone one makes this stage stale); ``prerequisites`` picks by config.
PREREQUISITES: Tuple[str, ...] = (rectify.NAME, resize.NAME)
IMAGE_SPACES = {"raw": (), "rectified": (rectify.NAME,), "resized": (resize.NAME,)}
TIPS_FILE = "tips.csv"
TIPS_COLUMNS = ("frame", "camera", "arm", "u_px", "v_px", "depth_m", "status")

log = logging.getLogger("surgsync.process")


class TipStatus(str, enum.Enum):
    VISIBLE = "visible"
    BEHIND = "behind_camera"      # at or behind the image plane: no heatmap
    OUTSIDE = "outside_image"     # projects outside the image: no heatmap
    NO_KINEMATICS = "no_kinematics"


class Projection(NamedTuple):
    u_px: float
    v_px: float
    depth_m: float  # along the optical axis of the camera frame the point was given in


def project_point(point_cam: Sequence[float], camera_matrix: np.ndarray,
                  dist_coeffs: Optional[Sequence[float]] = None) -> Projection:
    """Pixel of a 3-D point given in the camera frame (metres).

    ``camera_matrix`` is a 3x3 K (then ``dist_coeffs``, plumb_bob k1 k2 p1 p2 [k3], apply) or a 3x4
    projection matrix P (rectified model, applied to the homogeneous point; no distortion).
    The result is meaningless for depth <= 0; callers check ``depth_m`` first.
    """
    point = np.asarray(point_cam, dtype=float).reshape(3)
    matrix = np.asarray(camera_matrix, dtype=float)
    if matrix.shape == (3, 4):
        if dist_coeffs is not None and np.any(dist_coeffs):
            raise ValueError("a 3x4 projection matrix describes a rectified camera: no distortion")
        h = matrix @ np.append(point, 1.0)
        return Projection(h[0] / h[2], h[1] / h[2], float(point[2]))
    if matrix.shape != (3, 3):
        raise ValueError(f"camera matrix must be 3x3 or 3x4, got {matrix.shape}")
    x, y = point[0] / point[2], point[1] / point[2]
    d = np.zeros(5)
    if dist_coeffs is not None:
        given = np.asarray(dist_coeffs, dtype=float).reshape(-1)[:5]
        d[:len(given)] = given
    k1, k2, p1, p2, k3 = d
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2 ** 2 + k3 * r2 ** 3
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    return Projection(matrix[0, 0] * xd + matrix[0, 1] * yd + matrix[0, 2], matrix[1, 1] * yd + matrix[1, 2],
                      float(point[2]))


def gaussian_heatmap(shape: Tuple[int, int], u_px: float, v_px: float, sigma_x_px: float,
                     sigma_y_px: float) -> np.ndarray:
    """G(x, y) = exp(-((x - u)^2 / sx^2 + (y - v)^2 / sy^2)), float32 of ``shape`` (height, width)."""
    height, width = shape
    gx = np.exp(-((np.arange(width, dtype=np.float64) - u_px) ** 2) / sigma_x_px ** 2)
    gy = np.exp(-((np.arange(height, dtype=np.float64) - v_px) ** 2) / sigma_y_px ** 2)
    return np.outer(gy, gx).astype(np.float32)  # separable: exp(a + b) = exp(a) exp(b)


def attention_image(heatmap: np.ndarray, gray: np.ndarray) -> np.ndarray:
    """I_a = G ⊙ I_gray (8-bit)."""
    return np.clip(np.rint(heatmap * gray.astype(np.float32)), 0, 255).astype(np.uint8)


def pose_matrix(pose: Dict[str, Sequence[float]]) -> np.ndarray:
    """4x4 from a kinematic pose block: position (m) and orientation quaternion x, y, z, w."""
    x, y, z, w = np.asarray(pose["orientation"], dtype=float) / np.linalg.norm(pose["orientation"])
    rotation = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    matrix = np.eye(4)
    matrix[:3, :3] = rotation
    matrix[:3, 3] = pose["position"]
    return matrix


def pose_from_record(record: Dict[str, Any], topic: str) -> Optional[np.ndarray]:
    """4x4 pose of ``topic`` (measured_cp, local_measured_cp, setpoint_cp) from a parsed kinematic record."""
    row = schema.KINEMATIC_TOPICS.get(topic)   # the topic table says where a topic sits and its kind
    pose = row.values_in(record) if row is not None and row.kind is schema.MessageKind.POSE else None
    if not pose or len(pose.get("position", [])) != 3 or len(pose.get("orientation", [])) != 4:
        return None
    return pose_matrix(pose)


def find_hand_eye(clip: RawClip, arm: str) -> pathlib.Path:
    """The open-cv registration file of ``arm``, else its dVRK one."""
    files = {path.name: path for path in clip.hand_eye_files()}
    for name in (f"{arm}-registration-open-cv.json", f"{arm}-registration-dVRK.json"):
        if name in files:
            return files[name]
    raise StageInputError(f"no hand-eye file for {arm}: the reproject stage needs hand_eye_calibration/"
                          f"{arm}-registration-open-cv.json or {arm}-registration-dVRK.json "
                          "(or leave the arm out of reproject.arms)")


@dataclasses.dataclass(frozen=True)
class CameraModel:
    """How a point in the left camera frame reaches one camera's image."""

    width: int
    height: int
    rotation: np.ndarray        # 3x3 applied first (R_stereo or R1)
    translation: np.ndarray     # (3,) added after the rotation (T_stereo or zeros)
    matrix: np.ndarray          # K (3x3) or P (3x4)
    dist_coeffs: Optional[np.ndarray]
    image_folder: Optional[pathlib.Path]  # rectified images, or None for the raw clip images

    def project(self, point_left_cam: np.ndarray) -> Projection:
        return project_point(self.rotation @ point_left_cam + self.translation, self.matrix, self.dist_coeffs)


def prerequisites(config: Dict[str, Any]) -> Tuple[str, ...]:
    """The stage whose images and calibration this configuration projects into."""
    if config["image_space"] not in IMAGE_SPACES:
        raise ConfigError(f"reproject.image_space must be one of {', '.join(IMAGE_SPACES)}, "
                          f"got {config['image_space']!r}")
    return IMAGE_SPACES[config["image_space"]]


def _calibrated_model(calib: CameraCalibration, folder: Optional[pathlib.Path]) -> CameraModel:
    return CameraModel(calib.width, calib.height, np.asarray(calib.R_stereo, float),
                       np.asarray(calib.T_stereo, float).reshape(3), calib.K, np.asarray(calib.D, float), folder)


def camera_models(clip: RawClip, cameras: Sequence[str], image_space: str) -> Dict[str, CameraModel]:
    if image_space == "resized":
        folder = require_finished(clip.path, resize.NAME, NAME)
        models = {}
        for camera in cameras:
            try:
                models[camera] = _calibrated_model(resize.read_resized_calibration(clip.path, camera), folder / camera)
            except ClipError as err:
                raise StageInputError(f"reproject.cameras names {camera} but the resize stage did not resize it "
                                      f"(resize.cameras): {err}") from err
        return models
    if image_space == "rectified":
        if not has_images(clip, "right"):
            raise StageInputError("reproject.image_space rectified needs a stereo clip (image/right/); for a mono "
                                  "clip use image_space: raw or resized")
        folder = require_finished(clip.path, rectify.NAME, NAME)
        model = rectify.read_rectified(clip.path)
        unknown = [c for c in cameras if c not in rectify.CAMERAS]
        if unknown:
            raise ConfigError(f"reproject.cameras {unknown} have no rectified images (only left, right)")
        return {camera: CameraModel(model.width, model.height, model.R1, np.zeros(3),
                                    model.P1 if camera == "left" else model.P2, None, folder / camera)
                for camera in cameras}
    if image_space != "raw":
        raise ConfigError(f"reproject.image_space must be raw, rectified or resized, got {image_space!r}")
    models = {}
    for camera in cameras:
        if not has_images(clip, camera):
            raise StageInputError(f"reproject.cameras names {camera} but the clip has no {camera} images")
        try:
            calib: CameraCalibration = clip.camera_calibration(camera)
        except ClipError as err:
            raise StageInputError(f"the reproject stage needs camera_calibration/{camera}.yaml: {err}") from err
        models[camera] = _calibrated_model(calib, None)
    return models


@dataclasses.dataclass(frozen=True)
class _Context:
    clip_path: pathlib.Path
    out_dir: pathlib.Path
    arms: Tuple[str, ...]
    cameras: Dict[str, CameraModel]
    camera_T_base: Dict[str, np.ndarray]   # per arm, at the reference ECM pose
    pose_topic: str
    tool_point: Dict[str, np.ndarray]      # per arm: homogeneous (4,) point in the reported tool frame
    sigma_px: Tuple[float, float]
    min_depth_m: float
    ecm_pose_topic: Optional[str]          # None: no ECM motion compensation
    ecm_reference_T_camera: Optional[np.ndarray]  # E_ref C
    ecm_tip_T_camera: np.ndarray           # C
    save_heatmap: bool
    save_attention: bool


def camera_motion(context: _Context, clip: RawClip, index: int) -> Optional[np.ndarray]:
    """camera_t <- camera_ref, from the ECM pose of frame ``index`` (identity without ECM motion)."""
    if context.ecm_pose_topic is None:
        return np.eye(4)
    ecm = pose_from_record(clip.kinematics("ECM", index), context.ecm_pose_topic)
    if ecm is None:
        return None
    return np.linalg.inv(ecm @ context.ecm_tip_T_camera) @ context.ecm_reference_T_camera


def tip_in_camera(context: _Context, clip: RawClip, arm: str, index: int,
                  motion: Optional[np.ndarray]) -> Optional[np.ndarray]:
    """Tip point in the left camera frame of frame ``index``, or None when kinematics are missing."""
    if motion is None:
        return None
    try:
        pose = pose_from_record(clip.kinematics(arm, index), context.pose_topic)
    except ClipError:
        return None
    if pose is None:
        return None
    return (motion @ context.camera_T_base[arm] @ pose @ context.tool_point[arm])[:3]


def reproject_frame(context: _Context, index: int) -> List[Tuple[Any, ...]]:
    clip = RawClip(context.clip_path)
    motion = camera_motion(context, clip, index)
    tips = {arm: tip_in_camera(context, clip, arm, index, motion) for arm in context.arms}
    rows = []
    for camera, model in context.cameras.items():
        gray = None
        for arm, point in tips.items():
            if point is None:
                rows.append((index, camera, arm, "", "", "", TipStatus.NO_KINEMATICS.value))
                continue
            projection = model.project(point)
            u, v, depth = projection
            if depth < context.min_depth_m:
                status = TipStatus.BEHIND
            elif not (-0.5 <= u < model.width - 0.5 and -0.5 <= v < model.height - 0.5):
                status = TipStatus.OUTSIDE
            else:
                status = TipStatus.VISIBLE
            rows.append((index, camera, arm, f"{u:.3f}", f"{v:.3f}", f"{depth:.6f}", status.value))
            if status is not TipStatus.VISIBLE or not (context.save_heatmap or context.save_attention):
                continue
            heatmap = gaussian_heatmap((model.height, model.width), u, v, *context.sigma_px)
            folder = context.out_dir / camera / arm
            if context.save_heatmap:
                write_png(frame_file(folder / "heatmap", index, ".png"),
                          np.rint(heatmap * 255).astype(np.uint8))
            if context.save_attention:
                if gray is None:
                    path = (model.image_folder / f"{index}.png" if model.image_folder is not None
                            else clip.image_path(camera, index))
                    gray = to_gray(read_image(path))
                write_png(frame_file(folder / "attention", index, ".png"), attention_image(heatmap, gray))
    return rows


def _matrix4(value: Any, key: str) -> np.ndarray:
    matrix = np.asarray(value, dtype=float)
    if matrix.shape != (4, 4):
        raise ConfigError(f"reproject.{key} must be a 4x4 matrix, got shape {matrix.shape}")
    return matrix


def clip_meta_or_none(clip: RawClip) -> Optional[Dict[str, Any]]:
    """The clip's meta_data.json, or None where it is missing or unreadable (tool types then come
    from the config alone; validate_clip reports the file)."""
    try:
        meta = clip.meta()
    except ClipError:
        return None
    return meta if isinstance(meta, dict) else None


def tool_points(config: Dict[str, Any], arms: Sequence[str],
                meta: Optional[Dict[str, Any]] = None) -> Dict[str, np.ndarray]:
    """Per arm, the projected point (homogeneous) in the frame of the reported pose; the tool types
    from the config, else the clip's meta_data.json (tools.resolve_tool_types)."""
    tool_types = resolve_tool_types(config["tool_types"], str(config["default_tool_type"]), meta, arms)
    log.info("reproject: tool types %s", ", ".join(f"{arm} {kind}" for arm, kind in tool_types.items()))
    return {arm: projected_point(config["point"], tool_types[arm], config["tip_offset_m"]) for arm in arms}


def plan(clip: RawClip, config: Dict[str, Any], out_dir: pathlib.Path) -> StagePlan:
    arms = tuple(config["arms"])
    bad_arms = [a for a in arms if not a.startswith("PSM")]
    if bad_arms or not arms:
        raise ConfigError(f"reproject.arms must list PSMs, got {list(arms)}")
    missing = [a for a in arms if a not in clip.arms()]
    if missing:
        raise StageInputError(f"the clip has no kinematics for {missing} (kinematic/<ARM>/)")
    sigma = tuple(float(s) for s in config["sigma_px"])
    if len(sigma) != 2 or min(sigma) <= 0:
        raise ConfigError(f"reproject.sigma_px must be two positive numbers, got {config['sigma_px']!r}")
    tool_point = tool_points(config, arms, clip_meta_or_none(clip))
    hand_eye = {}
    for arm in arms:
        hand_eye[arm] = read_hand_eye(find_hand_eye(clip, arm))
    cameras = camera_models(clip, list(config["cameras"]), config["image_space"])
    ecm_topic, reference = None, None
    ecm_tip_T_camera = np.eye(4) if config["ecm_tip_T_camera"] is None else _matrix4(config["ecm_tip_T_camera"],
                                                                                   "ecm_tip_T_camera")
    if config["ecm_motion"] == "relative":
        if "ECM" not in clip.arms():
            raise StageInputError("reproject.ecm_motion is relative but the clip has no ECM kinematics")
        ecm_topic = config["ecm_pose_topic"]
        if config["ecm_reference"] == "first_frame":
            first = pose_from_record(clip.kinematics("ECM", clip.indices[0]), ecm_topic)
            if first is None:
                raise StageInputError(f"frame {clip.indices[0]} has no ECM {ecm_topic} for the reference pose")
        else:
            first = _matrix4(config["ecm_reference"], "ecm_reference")
        reference = first @ ecm_tip_T_camera
    elif config["ecm_motion"] != "none":
        raise ConfigError(f"reproject.ecm_motion must be none or relative, got {config['ecm_motion']!r}")
    context = _Context(clip.path, out_dir, arms, cameras, hand_eye, config["pose_topic"], tool_point,
                       sigma, float(config["min_depth_m"]), ecm_topic, reference, ecm_tip_T_camera,
                       bool(config["save_heatmap"]), bool(config["save_attention"]))

    def finish(results):
        rows = [row for index in sorted(results) for row in results[index]]
        tmp = out_dir / f".{TIPS_FILE}.tmp"
        with open(tmp, "w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(TIPS_COLUMNS)
            writer.writerows(rows)
        tmp.replace(out_dir / TIPS_FILE)
        counts: Dict[str, int] = {}
        for row in rows:
            counts[row[-1]] = counts.get(row[-1], 0) + 1
        missing = counts.get(TipStatus.NO_KINEMATICS.value, 0)
        if missing:  # one line for the clip, not one per frame
            log.warning("%s: %d tip projections had no %s kinematics (see %s)", clip.path, missing,
                        config["pose_topic"], out_dir / TIPS_FILE)
        return {"tips": counts}

    return StagePlan(function=reproject_frame, context=context, tasks=clip.indices, finish=finish)


def read_tips(clip_path) -> List[Dict[str, Any]]:
    """Rows of tips.csv with numbers parsed (None where the tip had no kinematics)."""
    with open(pathlib.Path(clip_path) / "preprocess" / NAME / TIPS_FILE, newline="") as handle:
        rows = list(csv.DictReader(handle))
    for row in rows:
        row["frame"] = int(row["frame"])
        for key in ("u_px", "v_px", "depth_m"):
            row[key] = float(row[key]) if row[key] != "" else None
    return rows
