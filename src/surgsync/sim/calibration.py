"""The simulator's calibration files: loaders (the same reading as src/sim/camera_model.cpp) and
the generator of the shipped files (``python3 -m surgsync.sim.calibration config``).

Conventions: a camera YAML is ROS camera_info YAML plus ``R_stereo``/``T_stereo``, the camera's
pose relative to the left endoscope camera in OpenCV's convention ``X_cam = R X_left + T``
(identity/zeros for left; for the side camera the same relation to the left camera). A hand-eye
file gives camera (left endoscope) <- PSM base; the dVRK variant is diag(-1, -1, 1, 1) times it.
"""
from __future__ import annotations

import json
import pathlib
import sys
from typing import NamedTuple, Optional, Sequence, Tuple

import numpy as np

from ..clip import calibration as clip_calibration
from ..clip.errors import ClipError

CAMERAS = ("left", "right", "side")
CONFIG_DIR = pathlib.Path(__file__).resolve().parents[3] / "config"
DVRK_FLIP = clip_calibration.DVRK_FLIP


class CalibrationError(ValueError):
    """A calibration or hand-eye file is missing or malformed."""


class CameraCalibration(NamedTuple):
    camera_name: str
    width_px: int
    height_px: int
    camera_matrix: np.ndarray      # 3x3
    distortion: Tuple[float, ...]  # k1 k2 p1 p2 k3 (plumb_bob)
    rectification: np.ndarray      # 3x3
    projection: np.ndarray         # 3x4
    rotation_from_left: np.ndarray  # R_stereo, 3x3
    translation_from_left_m: np.ndarray  # T_stereo, 3

    def scaled_to(self, width_px: int, height_px: int) -> "CameraCalibration":
        """The same camera at another resolution (intrinsics scaled per axis)."""
        scale = np.diag([width_px / self.width_px, height_px / self.height_px, 1.0])
        return self._replace(width_px=width_px, height_px=height_px,
                             camera_matrix=scale @ self.camera_matrix,
                             projection=scale @ self.projection)

    def camera_from_left(self) -> np.ndarray:
        t = np.eye(4)
        t[:3, :3] = self.rotation_from_left
        t[:3, 3] = self.translation_from_left_m
        return t

    def project(self, point_camera_m: Sequence[float]) -> Optional[Tuple[float, float]]:
        """Pixel (u, v) of a point in this camera's frame; None when not in front of it.
        Same operations as CameraModel::project in C++."""
        px, py, pz = (float(c) for c in point_camera_m)
        if pz <= 1e-4:
            return None
        x = px / pz
        y = py / pz
        r2 = x * x + y * y
        k1, k2, p1, p2, k3 = self.distortion
        radial = 1.0 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2
        xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
        yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
        k = self.camera_matrix
        return (float(k[0, 0]) * xd + float(k[0, 1]) * yd + float(k[0, 2]),
                float(k[1, 1]) * yd + float(k[1, 2]))


def load_camera_calibration(path) -> CameraCalibration:
    """Read a camera YAML (camera_info + R_stereo/T_stereo) through the clip format's reader."""
    try:
        calib = clip_calibration.read_camera_yaml(path)
    except ClipError as err:
        raise CalibrationError(str(err)) from err
    if calib.D.size != 5:
        raise CalibrationError(f"{path}: distortion_coefficients must hold 5 plumb_bob values")
    return CameraCalibration(
        camera_name=calib.camera_name, width_px=calib.width, height_px=calib.height,
        camera_matrix=calib.K, distortion=tuple(float(v) for v in calib.D),
        rectification=calib.R, projection=calib.P, rotation_from_left=calib.R_stereo,
        translation_from_left_m=np.asarray(calib.T_stereo, dtype=float).ravel())


def load_hand_eye(path) -> np.ndarray:
    """camera <- PSM base (4x4) from a registration file (either variant, or a bare fragment)."""
    try:
        return clip_calibration.read_hand_eye(path)
    except ClipError as err:
        raise CalibrationError(f"malformed hand-eye file: {err}") from err


def camera_yaml_path(camera: str, config_dir=None) -> pathlib.Path:
    return pathlib.Path(config_dir or CONFIG_DIR) / "calibration" / f"{camera}.yaml"


def hand_eye_path(arm: str, config_dir=None, variant: str = "open-cv") -> pathlib.Path:
    return pathlib.Path(config_dir or CONFIG_DIR) / "hand_eye" / f"{arm}-registration-{variant}.json"


# ---------------------------------------------------------------------------------------------
# The simulated world, written into the shipped files. Everything the renderer and the ground
# truth use is read back from those files; these numbers are only their source.
WIDTH_PX, HEIGHT_PX = 1920, 1080
WORKSPACE_CENTRE_M = np.array([0.0, 0.0, 0.10])  # in the left endoscope camera frame
# Each tool's nominal tip point (the workspace centre plus this offset): left hand on the left.
TIP_OFFSETS_M = {"PSM1": (-0.02, 0.005, 0.0), "PSM2": (0.02, 0.005, 0.0), "PSM3": (0.0, -0.02, 0.0)}
RCM_TO_WORKSPACE_M = 0.12  # nominal insertion + wrist offset of trajectory.py
SHAFT_DIRECTIONS = {"PSM1": (0.55, 0.35, 0.75), "PSM2": (-0.55, 0.35, 0.75),
                    "PSM3": (0.0, 0.65, 0.75)}
ENDOSCOPE_K = np.array([[1100.0, 0.0, 960.0], [0.0, 1100.0, 540.0], [0.0, 0.0, 1.0]])
ENDOSCOPE_D = (-0.03, 0.01, 0.0, 0.0, 0.0)
BASELINE_M = 0.005
SIDE_K = np.array([[1300.0, 0.0, 960.0], [0.0, 1300.0, 540.0], [0.0, 0.0, 1.0]])
SIDE_D = (0.0, 0.0, 0.0, 0.0, 0.0)
SIDE_CENTRE_IN_LEFT_M = np.array([0.10, -0.08, -0.05])  # in front of the tissue, 40 deg oblique


def _normalized(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _look_at_rotation(z_axis) -> np.ndarray:
    """Columns x, y, z of a frame whose z is z_axis and whose x is horizontal in the camera."""
    z = _normalized(z_axis)
    x = _normalized(np.cross((0.0, 1.0, 0.0), z))
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def default_hand_eye(arm: str) -> np.ndarray:
    direction = _normalized(SHAFT_DIRECTIONS[arm])
    t = np.eye(4)
    t[:3, :3] = _look_at_rotation(direction)
    t[:3, 3] = WORKSPACE_CENTRE_M + np.array(TIP_OFFSETS_M[arm]) - RCM_TO_WORKSPACE_M * direction
    return t


def _side_extrinsics() -> Tuple[np.ndarray, np.ndarray]:
    rotation_left_from_side = _look_at_rotation(WORKSPACE_CENTRE_M - SIDE_CENTRE_IN_LEFT_M)
    r = rotation_left_from_side.T
    return r, -r @ SIDE_CENTRE_IN_LEFT_M


def _camera(name, k, d, projection, rotation, translation) -> clip_calibration.CameraCalibration:
    return clip_calibration.CameraCalibration(
        width=WIDTH_PX, height=HEIGHT_PX, camera_name=name, K=np.asarray(k, dtype=float),
        D=np.asarray(d, dtype=float), R=np.eye(3), P=projection, R_stereo=rotation,
        T_stereo=np.asarray(translation, dtype=float))


def write_default_config(config_dir) -> None:
    """Write config/calibration/* and config/hand_eye/* of the simulated world."""
    config_dir = pathlib.Path(config_dir)
    (config_dir / "calibration").mkdir(parents=True, exist_ok=True)
    (config_dir / "hand_eye").mkdir(parents=True, exist_ok=True)
    t_right = np.array([-BASELINE_M, 0.0, 0.0])
    p_left = np.hstack([ENDOSCOPE_K, np.zeros((3, 1))])
    p_right = p_left.copy()
    p_right[0, 3] = ENDOSCOPE_K[0, 0] * t_right[0]  # -fx * B
    r_side, t_side = _side_extrinsics()
    p_side = np.hstack([SIDE_K, np.zeros((3, 1))])
    cameras = {
        "left": _camera("left", ENDOSCOPE_K, ENDOSCOPE_D, p_left, np.eye(3), np.zeros(3)),
        "right": _camera("right", ENDOSCOPE_K, ENDOSCOPE_D, p_right, np.eye(3), t_right),
        "side": _camera("side", SIDE_K, SIDE_D, p_side, r_side, t_side),
    }
    for camera, calib in cameras.items():
        (config_dir / "calibration" / f"{camera}.yaml").write_text(clip_calibration.dump_camera_yaml(calib))
    stereo = clip_calibration.stereo_params_dict(cameras["left"], cameras["right"])
    (config_dir / "calibration" / "stereo_calib_params.json").write_text(json.dumps(stereo, indent=2) + "\n")
    for arm in SHAFT_DIRECTIONS:
        files = clip_calibration.hand_eye_files_dict(arm, default_hand_eye(arm), camera_frame="left_camera")
        dvrk = files[f"{arm}-registration-dVRK.json"]
        # Both published shapes of the dVRK variant: {name, measured_cp} and the registration fragment.
        dvrk["base-frame"] = {"reference-frame": "left_camera", "transform": dvrk["measured_cp"]}
        for name, document in files.items():
            (config_dir / "hand_eye" / name).write_text(json.dumps(document, indent=2) + "\n")


if __name__ == "__main__":
    write_default_config(sys.argv[1] if len(sys.argv) > 1 else CONFIG_DIR)
