"""camera_info URLs (camera_info_manager conventions) to calibration.

Supported: ``""`` (no calibration: a blank camera_info of the frame size), ``file:///abs/path.yaml``
and ``package://<pkg>/<path>``; ``${NAME}`` is replaced by the camera name and ``${ROS_HOME}`` by
the ROS home folder. The YAML is read by surgsync.clip.calibration (the format the recorders copy).
"""
from __future__ import annotations

import os
import pathlib
from typing import Callable, Optional

from surgsync.clip.calibration import CameraCalibration, read_camera_yaml
from surgsync.clip.errors import ClipFormatError


class CameraInfoError(ValueError):
    """A camera_info URL that does not lead to a readable calibration."""


def expand_url(url: str, camera_name: str, ros_home: str) -> str:
    return url.replace("${NAME}", camera_name).replace("${ROS_HOME}", ros_home)


def resolve_url(url: str, camera_name: str, package_path: Callable[[str], Optional[str]],
                ros_home: Optional[str] = None) -> Optional[pathlib.Path]:
    """The calibration file a URL names, or None for an empty URL. ``package_path(name)`` gives a
    package's folder, None when there is no such package."""
    if not url:
        return None
    home = ros_home or os.environ.get("ROS_HOME") or str(pathlib.Path.home() / ".ros")
    url = expand_url(url, camera_name, home)
    if url.startswith("file://"):
        return pathlib.Path(url[len("file://"):])
    if url.startswith("package://"):
        package, _, relative = url[len("package://"):].partition("/")
        if not package or not relative:
            raise CameraInfoError(f"camera_info_url {url!r}: expected package://<package>/<path>")
        folder = package_path(package)
        if folder is None:
            raise CameraInfoError(f"camera_info_url {url!r}: package {package!r} not found")
        return pathlib.Path(folder) / relative
    raise CameraInfoError(f"camera_info_url {url!r}: only file:// and package:// URLs are supported")


def load_calibration(url: str, camera_name: str, package_path: Callable[[str], Optional[str]],
                     ros_home: Optional[str] = None) -> Optional[CameraCalibration]:
    path = resolve_url(url, camera_name, package_path, ros_home)
    if path is None:
        return None
    if not path.is_file():
        raise CameraInfoError(f"camera_info_url {url!r}: {path} does not exist (calibrate the camera, "
                              "see docs/camera_calibration.md, or set ~camera_info_url to '')")
    try:
        return read_camera_yaml(path)
    except ClipFormatError as err:
        raise CameraInfoError(f"camera_info_url {url!r}: {err}") from err


def camera_info_fields(calibration: Optional[CameraCalibration], width: int, height: int) -> dict:
    """sensor_msgs/CameraInfo fields; without a calibration, a blank one of the frame size (as
    camera_info_manager publishes for an uncalibrated camera)."""
    if calibration is None:
        return {"width": width, "height": height, "distortion_model": "", "D": [],
                "K": [0.0] * 9, "R": [0.0] * 9, "P": [0.0] * 12}
    return {"width": calibration.width, "height": calibration.height,
            "distortion_model": calibration.distortion_model,
            "D": [float(v) for v in calibration.D.reshape(-1)],
            "K": [float(v) for v in calibration.K.reshape(-1)],
            "R": [float(v) for v in calibration.R.reshape(-1)],
            "P": [float(v) for v in calibration.P.reshape(-1)]}


def size_mismatch(calibration: Optional[CameraCalibration], width: int, height: int) -> Optional[str]:
    """A one-line warning when the calibration was made at another resolution than the frames."""
    if calibration is None or (calibration.width, calibration.height) == (width, height):
        return None
    return (f"calibration is {calibration.width}x{calibration.height} but frames are {width}x{height}: "
            "recalibrate at this resolution or fix the pipeline's caps")
