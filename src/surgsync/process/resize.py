"""Stage resize: any camera's images (left, right, side; a mono clip too) at another resolution, with
its calibration scaled to match. Independent of rectification (``rectify.target_size`` resizes the
rectified pair only).

Writes ``<camera>/<i>.png`` and ``calibration/<camera>.yaml`` (camera_info YAML of the resized
camera: K and P scaled, distortion, R, R_stereo and T_stereo unchanged, since distortion acts on
normalized coordinates and the extrinsics do not depend on the image size). The reproject stage reads
them with ``image_space: resized``.

Scaling follows cv2.resize's pixel-centre mapping, x_src = (x_dst + 0.5) / s - 0.5, so a point's
pixel maps as u' = (u + 0.5) s - 0.5: fx' = s fx, cx' = (cx + 0.5) s - 0.5 (same for y).
"""
from __future__ import annotations

import dataclasses
import pathlib
from typing import Any, Dict, Optional, Sequence, Tuple

import cv2
import numpy as np

from ..clip import RawClip
from ..clip.calibration import CameraCalibration, dump_camera_yaml, read_camera_yaml
from ..clip.errors import ClipError
from ..clip.io import atomic_write_text
from .common import frame_file, has_images, read_image, stage_dir, write_png
from .errors import ConfigError, StageInputError
from .stage import StagePlan

NAME = "resize"
PREREQUISITES: Tuple[str, ...] = ()
CALIBRATION_FOLDER = "calibration"
CAMERAS = ("left", "right", "side")
INTERPOLATION = {"nearest": cv2.INTER_NEAREST, "linear": cv2.INTER_LINEAR, "cubic": cv2.INTER_CUBIC,
                 "area": cv2.INTER_AREA, "lanczos4": cv2.INTER_LANCZOS4}


def scale_intrinsics(matrix: np.ndarray, scale_x: float, scale_y: float) -> np.ndarray:
    """K (3x3) or P (3x4) of the camera after resizing its images by (scale_x, scale_y)."""
    scaled = np.array(matrix, dtype=float, copy=True)
    scaled[0, :] *= scale_x
    scaled[1, :] *= scale_y
    # principal point: cv2.resize's half-pixel convention; P's column 3 (f * baseline) scales with f
    scaled[0, 2] += 0.5 * scale_x - 0.5
    scaled[1, 2] += 0.5 * scale_y - 0.5
    return scaled


def scaled_calibration(calib: CameraCalibration, width: int, height: int) -> CameraCalibration:
    sx, sy = width / calib.width, height / calib.height
    return dataclasses.replace(calib, width=int(width), height=int(height), K=scale_intrinsics(calib.K, sx, sy),
                               P=scale_intrinsics(calib.P, sx, sy))


def target_size(calib: CameraCalibration, config: Dict[str, Any]) -> Tuple[int, int]:
    """(width, height) of one camera's resized images: target_size, else scale times its own size."""
    if config["target_size"] is not None:
        size = config["target_size"]
        if len(size) != 2 or min(int(v) for v in size) <= 0:
            raise ConfigError(f"resize.target_size must be [width, height] or null, got {size!r}")
        return int(size[0]), int(size[1])
    scale = float(config["scale"])
    if not scale > 0:
        raise ConfigError(f"resize.scale must be a positive number, got {config['scale']!r}")
    return max(1, int(round(calib.width * scale))), max(1, int(round(calib.height * scale)))


def read_resized_calibration(clip_path, camera: str) -> CameraCalibration:
    return read_camera_yaml(stage_dir(clip_path, NAME) / CALIBRATION_FOLDER / f"{camera}.yaml")


@dataclasses.dataclass(frozen=True)
class _Context:
    clip_path: pathlib.Path
    out_dir: pathlib.Path
    sizes: Dict[str, Tuple[int, int]]
    interpolation: int
    png_compression: int


def resize_frame(context: _Context, index: int) -> None:
    clip = RawClip(context.clip_path)
    for camera, size in context.sizes.items():
        image = read_image(clip.image_path(camera, index))
        resized = cv2.resize(image, size, interpolation=context.interpolation)
        write_png(frame_file(context.out_dir / camera, index, ".png"), resized, context.png_compression)


def _cameras(clip: RawClip, requested: Optional[Sequence[str]]):
    if requested is None:
        return [c for c in CAMERAS if has_images(clip, c)]
    unknown = [c for c in requested if c not in CAMERAS]
    if unknown or not requested:
        raise ConfigError(f"resize.cameras must name some of {list(CAMERAS)} (or be null), got {requested!r}")
    missing = [c for c in requested if not has_images(clip, c)]
    if missing:
        raise StageInputError(f"resize.cameras names {missing} but the clip has no images of them")
    return list(requested)


def plan(clip: RawClip, config: Dict[str, Any], out_dir: pathlib.Path) -> StagePlan:
    if config["interpolation"] not in INTERPOLATION:
        raise ConfigError(f"resize.interpolation must be one of {list(INTERPOLATION)}")
    calibrations = {}
    for camera in _cameras(clip, config["cameras"]):
        try:
            calib = clip.camera_calibration(camera)
        except ClipError as err:
            raise StageInputError(f"the resize stage needs camera_calibration/{camera}.yaml to scale: {err}") from err
        calibrations[camera] = scaled_calibration(calib, *target_size(calib, config))
    sizes = {camera: (c.width, c.height) for camera, c in calibrations.items()}
    context = _Context(clip.path, out_dir, sizes, INTERPOLATION[config["interpolation"]],
                       int(config["png_compression"]))

    def finish(results):
        for camera, calib in calibrations.items():
            path = out_dir / CALIBRATION_FOLDER / f"{camera}.yaml"
            path.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_text(path, dump_camera_yaml(calib))
        return {"frames": len(results), "sizes": {camera: list(size) for camera, size in sizes.items()}}

    return StagePlan(function=resize_frame, context=context, tasks=clip.indices, finish=finish)
