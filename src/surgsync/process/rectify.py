"""Stage rectify: stereo rectification (and optional resize) of the left/right images.

Uses OpenCV ``stereoRectify`` + ``initUndistortRectifyMap`` with the clip's camera YAMLs (R_stereo,
T_stereo in right.yaml: the right camera's pose relative to the left, X_right = R X_left + T) or,
when right.yaml lacks them, stereo_calib_params.json. Writes ``left/<i>.png``, ``right/<i>.png`` and
``calibration.yaml`` (R1, R2, P1, P2, Q, baseline) that the depth and reproject stages read.
"""
from __future__ import annotations

import dataclasses
import pathlib
from typing import Any, Dict, Optional, Sequence, Tuple

import cv2
import numpy as np
import yaml

from ..clip import RawClip, read_stereo_json
from ..clip.calibration import CameraCalibration
from ..clip.errors import ClipError
from ..clip.io import atomic_write_text
from .common import has_images, cached, frame_file, read_image, stage_dir, write_png
from .errors import ConfigError, StageInputError
from .stage import StagePlan

NAME = "rectify"
PREREQUISITES: Tuple[str, ...] = ()
CALIBRATION_FILE = "calibration.yaml"
CAMERAS = ("left", "right")
INTERPOLATION = {"nearest": cv2.INTER_NEAREST, "linear": cv2.INTER_LINEAR, "cubic": cv2.INTER_CUBIC,
                 "area": cv2.INTER_AREA, "lanczos4": cv2.INTER_LANCZOS4}


@dataclasses.dataclass(frozen=True)
class RectifiedStereo:
    """The rectified stereo model: images of ``width`` x ``height``; P2 holds -f*baseline in [0, 3]."""

    width: int
    height: int
    R1: np.ndarray
    R2: np.ndarray
    P1: np.ndarray
    P2: np.ndarray
    Q: np.ndarray

    @property
    def focal_px(self) -> float:
        return float(self.P1[0, 0])

    @property
    def baseline_m(self) -> float:
        return float(-self.P2[0, 3] / self.P2[0, 0])

    def to_dict(self) -> Dict[str, Any]:
        doc: Dict[str, Any] = {"image_width": self.width, "image_height": self.height}
        for name in ("R1", "R2", "P1", "P2", "Q"):
            doc[name] = [[float(v) for v in row] for row in getattr(self, name)]
        doc["baseline_m"] = self.baseline_m
        doc["focal_px"] = self.focal_px
        return doc

    @classmethod
    def from_dict(cls, doc: Dict[str, Any]) -> "RectifiedStereo":
        return cls(width=int(doc["image_width"]), height=int(doc["image_height"]),
                   **{name: np.asarray(doc[name], dtype=float) for name in ("R1", "R2", "P1", "P2", "Q")})


def stereo_extrinsics(clip: RawClip, right: CameraCalibration) -> Tuple[np.ndarray, np.ndarray]:
    """R, T of the right camera relative to the left: right.yaml, else stereo_calib_params.json."""
    T = np.asarray(right.T_stereo, dtype=float).reshape(3)
    if np.linalg.norm(T) > 0:
        return np.asarray(right.R_stereo, dtype=float), T
    json_path = clip.path / "camera_calibration" / "stereo_calib_params.json"
    if json_path.is_file():
        stereo = read_stereo_json(json_path)
        return stereo["R"].reshape(3, 3), stereo["T"].reshape(3)
    raise StageInputError("camera_calibration/right.yaml has no T_stereo and there is no "
                          "stereo_calib_params.json: the stereo extrinsics are unknown")


def stereo_rectification(left: CameraCalibration, right: CameraCalibration, R: np.ndarray, T: np.ndarray,
                         alpha: float = 0.0, target_size: Optional[Sequence[int]] = None) -> RectifiedStereo:
    """Rectify with zero disparity at infinity; ``target_size`` (w, h) rescales the rectified model."""
    size = (int(left.width), int(left.height))
    new_size = tuple(int(v) for v in target_size) if target_size else size
    R1, R2, P1, P2, Q, _, _ = cv2.stereoRectify(
        left.K, np.asarray(left.D, float), right.K, np.asarray(right.D, float), size, R, T,
        flags=cv2.CALIB_ZERO_DISPARITY, alpha=float(alpha), newImageSize=new_size)
    return RectifiedStereo(width=new_size[0], height=new_size[1], R1=R1, R2=R2, P1=P1, P2=P2, Q=Q)


def rectification_maps(calibration: CameraCalibration, R: np.ndarray, P: np.ndarray, size) -> Tuple[np.ndarray, np.ndarray]:
    return cv2.initUndistortRectifyMap(calibration.K, np.asarray(calibration.D, float), R, P,
                                       tuple(size), cv2.CV_16SC2)


def read_rectified(clip_path) -> RectifiedStereo:
    path = stage_dir(clip_path, NAME) / CALIBRATION_FILE
    return RectifiedStereo.from_dict(yaml.safe_load(path.read_text()))


@dataclasses.dataclass(frozen=True)
class _Context:
    clip_path: pathlib.Path
    out_dir: pathlib.Path
    cameras: Dict[str, CameraCalibration]
    rectified: RectifiedStereo
    interpolation: int
    png_compression: int


def _maps(context: _Context):
    def build():
        r = context.rectified
        size = (r.width, r.height)
        return {"left": rectification_maps(context.cameras["left"], r.R1, r.P1, size),
                "right": rectification_maps(context.cameras["right"], r.R2, r.P2, size)}
    return cached(("rectify", str(context.out_dir)), build)


def rectify_frame(context: _Context, index: int) -> None:
    clip = RawClip(context.clip_path)
    for camera, (map1, map2) in _maps(context).items():
        image = read_image(clip.image_path(camera, index))
        rectified = cv2.remap(image, map1, map2, context.interpolation)
        write_png(frame_file(context.out_dir / camera, index, ".png"), rectified, context.png_compression)


def load_cameras(clip: RawClip, needed_by: str) -> Dict[str, CameraCalibration]:
    try:
        return {camera: clip.camera_calibration(camera) for camera in CAMERAS}
    except ClipError as err:
        raise StageInputError(f"the {needed_by} stage needs camera_calibration/left.yaml and right.yaml: {err}") from err


def plan(clip: RawClip, config: Dict[str, Any], out_dir: pathlib.Path) -> StagePlan:
    if not has_images(clip, "right"):
        raise StageInputError("the rectify stage needs the right camera images (image/right/)")
    if config["interpolation"] not in INTERPOLATION:
        raise ConfigError(f"rectify.interpolation must be one of {list(INTERPOLATION)}")
    target = config["target_size"]
    if target is not None and (len(target) != 2 or min(target) <= 0):
        raise ConfigError(f"rectify.target_size must be [width, height] or null, got {target!r}")
    cameras = load_cameras(clip, NAME)
    R, T = stereo_extrinsics(clip, cameras["right"])
    rectified = stereo_rectification(cameras["left"], cameras["right"], R, T, config["alpha"], target)
    context = _Context(clip.path, out_dir, cameras, rectified, INTERPOLATION[config["interpolation"]],
                       int(config["png_compression"]))

    def finish(results):
        atomic_write_text(out_dir / CALIBRATION_FILE,
                          yaml.safe_dump(rectified.to_dict(), default_flow_style=None, sort_keys=False))
        return {"frames": len(results), "size": [rectified.width, rectified.height],
                "baseline_m": rectified.baseline_m, "focal_px": rectified.focal_px}

    return StagePlan(function=rectify_frame, context=context, tasks=clip.indices, finish=finish)
