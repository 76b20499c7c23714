"""Camera, stereo and hand-eye calibration files: ROS camera_info YAML (+ R_stereo/T_stereo),
OpenCV stereo JSON, and the dVRK registration JSON. Readers accept what real labs have on disk."""
from __future__ import annotations

import dataclasses
import json
import pathlib
from typing import Any, Dict, Sequence

import numpy as np
import yaml

from .errors import ClipFormatError
from .io import yaml_error_text


@dataclasses.dataclass(frozen=True)
class CameraCalibration:
    """One camera's intrinsics (camera_info YAML) and its pose relative to the left camera."""

    width: int
    height: int
    camera_name: str
    K: np.ndarray                      # 3x3
    D: np.ndarray                      # (5,) plumb_bob
    R: np.ndarray                      # 3x3 rectification
    P: np.ndarray                      # 3x4 projection
    distortion_model: str = "plumb_bob"
    R_stereo: np.ndarray = dataclasses.field(default_factory=lambda: np.eye(3))
    T_stereo: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))  # metres

    @property
    def baseline_m(self) -> float:
        """Stereo baseline from the right camera's projection: B = -P[0][3] / P[0][0]."""
        return float(-self.P[0, 3] / self.P[0, 0])


def _matrix(doc: Dict[str, Any], key: str, rows: int, cols: int, path) -> np.ndarray:
    try:
        block = doc[key]
        data = np.asarray(block["data"] if isinstance(block, dict) else block, dtype=float)
        if not np.all(np.isfinite(data)):
            raise ValueError("not finite")
        return data.reshape(rows, cols) if cols > 1 else data.reshape(-1)
    except (KeyError, TypeError, ValueError, OverflowError) as err:
        raise ClipFormatError(f"{path}: field {key!r} missing or not a {rows}x{cols} matrix") from err


def read_camera_yaml(path) -> CameraCalibration:
    """Read a ROS camera_info YAML; R_stereo/T_stereo default to identity/zeros when absent."""
    path = pathlib.Path(path)
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError) as err:
        raise ClipFormatError(f"cannot read camera calibration {path}: {err}") from err
    except yaml.YAMLError as err:
        raise ClipFormatError(f"{path} is not valid YAML: {yaml_error_text(err)}") from err
    if not isinstance(doc, dict) or "image_width" not in doc or "image_height" not in doc:
        raise ClipFormatError(f"{path} is not a camera_info YAML (needs image_width and image_height)")
    try:
        width, height = int(doc["image_width"]), int(doc["image_height"])
    except (TypeError, ValueError) as err:
        raise ClipFormatError(f"{path}: image_width/image_height must be integers") from err
    return CameraCalibration(
        width=width, height=height,
        camera_name=str(doc.get("camera_name", path.stem)),
        K=_matrix(doc, "camera_matrix", 3, 3, path),
        D=_matrix(doc, "distortion_coefficients", 1, 1, path),
        R=_matrix(doc, "rectification_matrix", 3, 3, path),
        P=_matrix(doc, "projection_matrix", 3, 4, path),
        distortion_model=str(doc.get("distortion_model", "plumb_bob")),
        R_stereo=_matrix(doc, "R_stereo", 3, 3, path) if "R_stereo" in doc else np.eye(3),
        T_stereo=_matrix(doc, "T_stereo", 3, 1, path) if "T_stereo" in doc else np.zeros(3),
    )


def _block(matrix: np.ndarray) -> Dict[str, Any]:
    matrix = np.atleast_2d(np.asarray(matrix, dtype=float))
    return {"rows": int(matrix.shape[0]), "cols": int(matrix.shape[1]),
            "data": [float(v) for v in matrix.reshape(-1)]}


def camera_yaml_dict(calib: CameraCalibration) -> Dict[str, Any]:
    """The camera_info YAML document the raw clip format requires (with R_stereo/T_stereo)."""
    return {
        "image_width": int(calib.width), "image_height": int(calib.height),
        "camera_name": calib.camera_name,
        "camera_matrix": _block(calib.K),
        "distortion_model": calib.distortion_model,
        "distortion_coefficients": _block(np.asarray(calib.D).reshape(1, -1)),
        "rectification_matrix": _block(calib.R),
        "projection_matrix": _block(calib.P),
        "R_stereo": _block(calib.R_stereo),
        "T_stereo": _block(np.asarray(calib.T_stereo).reshape(3, 1)),
    }


def dump_camera_yaml(calib: CameraCalibration) -> str:
    return yaml.safe_dump(camera_yaml_dict(calib), default_flow_style=None, sort_keys=False)


def _skew(t: Sequence[float]) -> np.ndarray:
    x, y, z = t
    return np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]], dtype=float)


def stereo_params_dict(left: CameraCalibration, right: CameraCalibration) -> Dict[str, Any]:
    """stereo_calib_params.json from the two cameras: R, T of right w.r.t. left, E = [T]x R, F."""
    R = np.asarray(right.R_stereo, dtype=float)
    T = np.asarray(right.T_stereo, dtype=float).reshape(3)
    E = _skew(T) @ R
    F = np.linalg.inv(right.K).T @ E @ np.linalg.inv(left.K)
    baseline = float(np.linalg.norm(T))
    if baseline <= 0:
        raise ClipFormatError("stereo baseline is zero: right.yaml has no T_stereo")

    def rows(m):
        return [[float(v) for v in row] for row in np.atleast_2d(m)]

    return {"cameraMatrixL": rows(left.K), "distCoeffsL": rows(np.reshape(left.D, (1, -1))),
            "cameraMatrixR": rows(right.K), "distCoeffsR": rows(np.reshape(right.D, (1, -1))),
            "R": rows(R), "T": rows(T.reshape(3, 1)), "E": rows(E), "F": rows(F),
            "baseline_m": baseline}


DVRK_FLIP = np.diag([-1.0, -1.0, 1.0, 1.0])


def read_hand_eye(path) -> np.ndarray:
    """Camera <- PSM-base 4x4 from a dVRK registration file.

    Accepts the open-cv form ``{"base-frame": {"transform": ...}}`` (also as a bare fragment
    without the outer braces, as some real files are) and the dVRK form. The dVRK variant holds the
    transform pre-multiplied by diag(-1,-1,1,1), whether it is written as ``{"name", "measured_cp"}``
    (raw clip format) or in the ``base-frame`` layout (the dVRK's own registration files): a file
    is taken as the dVRK variant when its name ends in ``-registration-dVRK.json`` or it has
    ``measured_cp``.
    """
    path = pathlib.Path(path)
    try:
        text = path.read_text().strip()
    except OSError as err:
        raise ClipFormatError(f"cannot read hand-eye file {path}: {err}") from err
    try:
        doc = json.loads(text)
    except json.JSONDecodeError:
        try:
            doc = json.loads("{" + text.rstrip(",") + "}")
        except json.JSONDecodeError as err:
            raise ClipFormatError(f"{path} is not JSON (nor a bare JSON fragment)") from err
    if not isinstance(doc, dict):
        raise ClipFormatError(f"{path}: expected a JSON object")
    dvrk_variant = path.name.endswith("-registration-dVRK.json") or "measured_cp" in doc
    try:
        if "measured_cp" in doc:
            matrix = np.asarray(doc["measured_cp"], dtype=float)
        elif "base-frame" in doc:
            matrix = np.asarray(doc["base-frame"]["transform"], dtype=float)
        else:
            raise ClipFormatError(f"{path}: no 'base-frame' or 'measured_cp' transform")
    except (KeyError, TypeError, ValueError) as err:
        raise ClipFormatError(f"{path}: the transform is not a 4x4 matrix") from err
    if matrix.shape != (4, 4):
        raise ClipFormatError(f"{path}: transform is {matrix.shape}, expected 4x4")
    return DVRK_FLIP @ matrix if dvrk_variant else matrix


def hand_eye_files_dict(arm: str, camera_T_base: np.ndarray,
                        camera_frame: str = "camera") -> Dict[str, Dict[str, Any]]:
    """Both registration files of one PSM, keyed by file name, as the raw clip format names them."""
    matrix = np.asarray(camera_T_base, dtype=float)
    rows = lambda m: [[float(v) for v in row] for row in m]  # noqa: E731
    return {
        f"{arm}-registration-open-cv.json": {
            "base-frame": {"reference-frame": camera_frame, "transform": rows(matrix)}},
        f"{arm}-registration-dVRK.json": {"name": arm, "measured_cp": rows(DVRK_FLIP @ matrix)},
    }


def read_stereo_json(path) -> Dict[str, np.ndarray]:
    path = pathlib.Path(path)
    try:
        doc = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise ClipFormatError(f"cannot read stereo calibration {path}: {err}") from err
    missing = [k for k in ("cameraMatrixL", "distCoeffsL", "cameraMatrixR", "distCoeffsR", "R", "T")
               if k not in doc]
    if missing:
        raise ClipFormatError(f"{path}: missing {missing}")
    out = {k: np.asarray(v, dtype=float) for k, v in doc.items() if isinstance(v, list)}
    out["baseline_m"] = float(doc.get("baseline_m", np.linalg.norm(out["T"])))
    return out
