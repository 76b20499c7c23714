"""The simulator's calibration files: loaders (the same reading as src/sim/camera_model.cpp) and
the generator of the shipped files (``python3 -m surgsync.sim.calibration config``).

Conventions: a camera YAML is ROS camera_info YAML plus ``R_stereo``/``T_stereo``, the camera's
pose relative to the left endoscope camera in OpenCV's convention ``X_cam = R X_left + T``
(identity/zeros for left; for the side camera the same relation to the left camera). A hand-eye
file gives camera (left endoscope) <- PSM base; the dVRK variant is diag(-1, -1, 1, 1) times it.
"""
from __future__ import annotations

import json
import math
import pathlib
import sys
from typing import NamedTuple, Optional, Sequence, Tuple

import numpy as np
import yaml

CAMERAS = ("left", "right", "side")
CONFIG_DIR = pathlib.Path(__file__).resolve().parents[3] / "config"
DVRK_FLIP = np.diag([-1.0, -1.0, 1.0, 1.0])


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


def _matrix(root: dict, key: str, rows: int, cols: int, path) -> np.ndarray:
    node = root.get(key)
    data = node.get("data") if isinstance(node, dict) else None
    if not isinstance(data, list) or len(data) != rows * cols:
        raise CalibrationError(f"{path}: '{key}' must be a {rows}x{cols} matrix {{rows, cols, data}}")
    return np.array(data, dtype=float).reshape(rows, cols)


def load_camera_calibration(path) -> CameraCalibration:
    """Read a camera YAML (camera_info + R_stereo/T_stereo)."""
    try:
        root = yaml.safe_load(pathlib.Path(path).read_text())
    except (OSError, yaml.YAMLError) as err:
        raise CalibrationError(f"{path}: cannot read camera calibration ({err})") from err
    if not isinstance(root, dict) or "image_width" not in root or "image_height" not in root:
        raise CalibrationError(f"{path}: image_width and image_height are required")
    return CameraCalibration(
        camera_name=str(root.get("camera_name", "")),
        width_px=int(root["image_width"]), height_px=int(root["image_height"]),
        camera_matrix=_matrix(root, "camera_matrix", 3, 3, path),
        distortion=tuple(_matrix(root, "distortion_coefficients", 1, 5, path).ravel()),
        rectification=_matrix(root, "rectification_matrix", 3, 3, path),
        projection=_matrix(root, "projection_matrix", 3, 4, path),
        rotation_from_left=_matrix(root, "R_stereo", 3, 3, path),
        translation_from_left_m=_matrix(root, "T_stereo", 3, 1, path).ravel())


def load_hand_eye(path) -> np.ndarray:
    """camera <- PSM base (4x4) from a ``<PSM>-registration-open-cv.json`` file; accepts the bare
    ``"base-frame": {...}`` fragment some real files are."""
    try:
        text = pathlib.Path(path).read_text().strip()
    except OSError as err:
        raise CalibrationError(f"{path}: cannot open hand-eye file ({err})") from err
    if not text.startswith("{"):
        text = "{" + text + "}"
    try:
        matrix = np.array(json.loads(text)["base-frame"]["transform"], dtype=float)
    except (ValueError, KeyError, TypeError) as err:
        raise CalibrationError(f"{path}: malformed hand-eye file ({err})") from err
    if matrix.shape != (4, 4):
        raise CalibrationError(f"{path}: transform must be 4x4")
    return matrix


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


def _yaml_matrix(name: str, m: np.ndarray) -> str:
    m = np.atleast_2d(m)
    data = ", ".join(repr(float(v)) for v in m.ravel())
    return f"{name}:\n  rows: {m.shape[0]}\n  cols: {m.shape[1]}\n  data: [{data}]\n"


def _camera_yaml(name, k, d, projection, rotation, translation) -> str:
    return (f"image_width: {WIDTH_PX}\nimage_height: {HEIGHT_PX}\ncamera_name: {name}\n"
            + _yaml_matrix("camera_matrix", k)
            + "distortion_model: plumb_bob\n"
            + _yaml_matrix("distortion_coefficients", np.array(d))
            + _yaml_matrix("rectification_matrix", np.eye(3))
            + _yaml_matrix("projection_matrix", projection)
            + _yaml_matrix("R_stereo", rotation)
            + _yaml_matrix("T_stereo", np.asarray(translation).reshape(3, 1)))


def _skew(t) -> np.ndarray:
    return np.array([[0.0, -t[2], t[1]], [t[2], 0.0, -t[0]], [-t[1], t[0], 0.0]])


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
    files = {
        "left": _camera_yaml("left", ENDOSCOPE_K, ENDOSCOPE_D, p_left, np.eye(3), np.zeros(3)),
        "right": _camera_yaml("right", ENDOSCOPE_K, ENDOSCOPE_D, p_right, np.eye(3), t_right),
        "side": _camera_yaml("side", SIDE_K, SIDE_D, p_side, r_side, t_side),
    }
    for camera, text in files.items():
        (config_dir / "calibration" / f"{camera}.yaml").write_text(text)
    essential = _skew(t_right) @ np.eye(3)
    k_inv = np.linalg.inv(ENDOSCOPE_K)
    fundamental = k_inv.T @ essential @ k_inv
    stereo = {"cameraMatrixL": ENDOSCOPE_K.tolist(), "distCoeffsL": [list(ENDOSCOPE_D)],
              "cameraMatrixR": ENDOSCOPE_K.tolist(), "distCoeffsR": [list(ENDOSCOPE_D)],
              "R": np.eye(3).tolist(), "T": t_right.reshape(3, 1).tolist(),
              "E": essential.tolist(), "F": fundamental.tolist(), "baseline_m": BASELINE_M}
    (config_dir / "calibration" / "stereo_calib_params.json").write_text(
        json.dumps(stereo, indent=2) + "\n")
    for arm in SHAFT_DIRECTIONS:
        transform = default_hand_eye(arm)
        open_cv = {"base-frame": {"reference-frame": "left_camera", "transform": transform.tolist()}}
        dvrk_matrix = (DVRK_FLIP @ transform).tolist()
        # Both published shapes of the dVRK variant: the registration fragment and {name, measured_cp}.
        dvrk = {"name": arm, "measured_cp": dvrk_matrix,
                "base-frame": {"reference-frame": "left_camera", "transform": dvrk_matrix}}
        hand_eye_path(arm, config_dir).write_text(json.dumps(open_cv, indent=2) + "\n")
        hand_eye_path(arm, config_dir, "dVRK").write_text(json.dumps(dvrk, indent=2) + "\n")


if __name__ == "__main__":
    write_default_config(sys.argv[1] if len(sys.argv) > 1 else CONFIG_DIR)
