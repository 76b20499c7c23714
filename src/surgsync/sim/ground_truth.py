"""Ground truth of the simulator for tests and benchmarks (no ROS needed).

- ``decode_capture_time_ns(image_bgr)``: the capture time written in a frame's time-code stripe
  (the layout is documented in include/surgsync/sim/time_code.h; this is its Python decoder,
  ``encode_time_code`` its encoder). It is the frame's true capture time t_c, except for frames
  camera_sim replays from its JPEG loop (``compressed_replay_frames``): those show an earlier pass's
  pixels under a fresh stamp, and their truth comes from the publish log by stamp,
  ``surgsync.sim.publish_log.PublishLog.true_capture_ns(topic, stamp_ns, decoded_ns)``.
- ``true_tip_pixel(arm, t_ns, camera)``: where the tool tip of a PSM really was in a camera's
  image at time t_ns (the centre of the disc camera_sim draws).
- ``true_yaw_link_pixel(arm, t_ns, camera)``: the same for the tool-yaw link point (the wrist-yaw
  joint origin, ``PSM_WRIST_TO_TIP_M`` behind the tip along the tool z axis), which the toolbox's
  reprojection projects by default.
- ``in_contact(arm, t_ns)``: the simulated contact input's true state.
Calibration and hand-eye come from the same config files the simulator nodes read.
"""
from __future__ import annotations

import functools
import pathlib
from typing import Optional, Tuple, Union

import numpy as np
import yaml

from surgsync.sim import calibration
from surgsync.sim.calibration import CameraCalibration
from surgsync.sim.trajectory import DEFAULT_SEED, PSM_WRIST_TO_TIP_M, PSMS, arm_state, rotate

TIME_CODE_SYNC = (1, 0, 1, 1, 0, 0, 1, 0)
TIME_CODE_DATA_CELLS = 64
TIME_CODE_CRC_CELLS = 16
TIME_CODE_CELLS = len(TIME_CODE_SYNC) + TIME_CODE_DATA_CELLS + TIME_CODE_CRC_CELLS
STRIPE_HEIGHT_DIVISOR = 48
MIN_STRIPE_HEIGHT_PX = 8
# Colours of the tool-tip discs camera_sim draws (BGR; src/sim/scene_renderer.cpp). The tissue
# texture never produces these exact values, so an exact-colour mask finds a disc.
TIP_MARKER_COLOURS_BGR = {"PSM1": (255, 255, 0), "PSM2": (0, 255, 0), "PSM3": (255, 0, 255)}
TIP_MARKER_RADIUS_M = 0.003  # disc radius: focal * this / depth, clamped to [4, 80] px
TIP_MARKER_RADIUS_PX = (4, 80)


class TimeCodeError(ValueError):
    """The frame carries no readable time-code stripe (not a simulator frame, or damaged)."""


class GroundTruthError(ValueError):
    """A ground-truth query that has no answer (unknown camera, arm without a tool)."""


def crc16_ccitt(data: bytes) -> int:
    crc = 0xFFFF
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def _cell_start_px(cell: int, width_px: int) -> int:
    return (cell * width_px) // TIME_CODE_CELLS


def stripe_height_px(image_height_px: int) -> int:
    # C++ std::lround: halves away from zero (Python's round() would round half to even)
    height = int(np.floor(image_height_px / STRIPE_HEIGHT_DIVISOR + 0.5))
    return min(image_height_px, max(MIN_STRIPE_HEIGHT_PX, height))


def _time_code_bits(t_ns: int) -> Tuple[int, ...]:
    value = int(t_ns) & ((1 << 64) - 1)
    crc = crc16_ccitt(value.to_bytes(8, "big"))
    data = tuple((value >> (63 - i)) & 1 for i in range(TIME_CODE_DATA_CELLS))
    check = tuple((crc >> (15 - i)) & 1 for i in range(TIME_CODE_CRC_CELLS))
    return TIME_CODE_SYNC + data + check


def encode_time_code(t_ns: int, image_bgr: np.ndarray) -> None:
    """Draw the stripe for t_ns into the top rows of image_bgr (in place), as camera_sim does."""
    height = stripe_height_px(image_bgr.shape[0])
    width = image_bgr.shape[1]
    for i, bit in enumerate(_time_code_bits(t_ns)):
        image_bgr[:height, _cell_start_px(i, width):_cell_start_px(i + 1, width)] = 255 if bit else 0


def decode_capture_time_ns(image_bgr: np.ndarray) -> int:
    """The capture time (int ns) encoded in a simulator frame (t_c, or for a replayed JPEG frame
    its pixel time: see the module docstring); TimeCodeError if unreadable."""
    image = np.asarray(image_bgr)
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8 or image.size == 0:
        raise TimeCodeError("time code: expected a non-empty 8-bit 3-channel (BGR) image")
    height_px, width_px = image.shape[:2]
    if width_px < 2 * TIME_CODE_CELLS:
        raise TimeCodeError(f"time code: image narrower than {2 * TIME_CODE_CELLS} px")
    stripe = stripe_height_px(height_px)
    y0 = stripe // 4
    y1 = max(y0 + 1, (3 * stripe) // 4)
    levels = []
    for i in range(TIME_CODE_CELLS):
        x0 = _cell_start_px(i, width_px)
        width = _cell_start_px(i + 1, width_px) - x0
        inner0 = x0 + width // 4
        inner1 = max(inner0 + 1, x0 + (3 * width) // 4)
        levels.append(float(image[y0:y1, inner0:inner1].astype(np.float64).mean()))
    white = np.mean([lv for lv, bit in zip(levels, TIME_CODE_SYNC) if bit])
    black = np.mean([lv for lv, bit in zip(levels, TIME_CODE_SYNC) if not bit])
    if white - black < 64.0:
        raise TimeCodeError("time code: no stripe (sync contrast too low) - not a simulator frame?")
    threshold = 0.5 * (white + black)
    bits = tuple(1 if level > threshold else 0 for level in levels)
    if bits[:len(TIME_CODE_SYNC)] != TIME_CODE_SYNC:
        raise TimeCodeError("time code: sync pattern not found")
    value = 0
    for bit in bits[len(TIME_CODE_SYNC):len(TIME_CODE_SYNC) + TIME_CODE_DATA_CELLS]:
        value = (value << 1) | bit
    t_ns = value - (1 << 64) if value >= (1 << 63) else value
    if _time_code_bits(t_ns) != bits:
        raise TimeCodeError("time code: check code mismatch (damaged stripe)")
    return t_ns


@functools.lru_cache(maxsize=None)
def simulator_parameters(config_dir: Optional[str] = None) -> dict:
    """config/sim.yaml: the nodes' parameter defaults ({"dvrk_sim": {...}, "camera_sim": {...}})."""
    path = (calibration.CONFIG_DIR if config_dir is None else pathlib.Path(config_dir)) / "sim.yaml"
    try:
        return yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as err:
        raise GroundTruthError(f"{path}: cannot read the simulator parameters ({err})") from err


@functools.lru_cache(maxsize=None)
def load_camera(camera: str, config_dir: Optional[str] = None,
                image_size: Optional[Tuple[int, int]] = None) -> CameraCalibration:
    """The calibration of camera 'left', 'right' or 'side', optionally scaled to (width, height)."""
    if camera not in calibration.CAMERAS:
        raise GroundTruthError(f"unknown camera {camera!r}: use one of {', '.join(calibration.CAMERAS)}")
    model = calibration.load_camera_calibration(calibration.camera_yaml_path(camera, config_dir))
    if image_size is not None:
        model = model.scaled_to(int(image_size[0]), int(image_size[1]))
    return model


@functools.lru_cache(maxsize=None)
def left_from_base(arm: str, config_dir: Optional[str] = None) -> np.ndarray:
    """Left endoscope camera <- PSM base, from the shipped hand-eye file."""
    if arm not in PSMS:
        raise GroundTruthError(f"{arm} has no tool in the images: use one of {', '.join(PSMS)}")
    return calibration.load_hand_eye(calibration.hand_eye_path(arm, config_dir))


def _transform_point(t: np.ndarray, p) -> np.ndarray:
    return np.array([t[r, 0] * p[0] + t[r, 1] * p[1] + t[r, 2] * p[2] + t[r, 3] for r in range(3)])


def true_tip_camera_m(arm: str, t_ns: int, camera: Union[str, CameraCalibration] = "left", *,
                      seed: int = DEFAULT_SEED, config_dir: Optional[str] = None) -> np.ndarray:
    """The PSM's tool tip at t_ns in the camera's frame (metres)."""
    model = load_camera(camera, config_dir) if isinstance(camera, str) else camera
    camera_from_base = model.camera_from_left() @ left_from_base(arm, config_dir)
    return _transform_point(camera_from_base, arm_state(arm, t_ns, seed).position_m)


def true_tip_pixel(arm: str, t_ns: int, camera: Union[str, CameraCalibration] = "left", *,
                   seed: int = DEFAULT_SEED, image_size: Optional[Tuple[int, int]] = None,
                   config_dir: Optional[str] = None) -> Optional[Tuple[float, float]]:
    """Pixel (u, v) of the PSM's tool tip at t_ns in a camera image ('left', 'right', 'side' or a
    CameraCalibration), for images of image_size (width, height) (default: the calibration's).
    None when the tip is behind the camera. The pixel may lie outside the image."""
    model = load_camera(camera, config_dir, image_size) if isinstance(camera, str) else camera
    return model.project(true_tip_camera_m(arm, t_ns, model, seed=seed, config_dir=config_dir))


def true_yaw_link_camera_m(arm: str, t_ns: int, camera: Union[str, CameraCalibration] = "left", *,
                           seed: int = DEFAULT_SEED, config_dir: Optional[str] = None) -> np.ndarray:
    """The PSM's wrist-yaw joint origin (on the tool-yaw link) at t_ns in the camera's frame (metres):
    the simulator's chain ends with the fixed wrist-to-tip offset along the tool z axis."""
    model = load_camera(camera, config_dir) if isinstance(camera, str) else camera
    state = arm_state(arm, t_ns, seed)
    axis = rotate(state.orientation_xyzw, (0.0, 0.0, 1.0))
    wrist_base = [p - PSM_WRIST_TO_TIP_M * a for p, a in zip(state.position_m, axis)]
    return _transform_point(model.camera_from_left() @ left_from_base(arm, config_dir), wrist_base)


def true_yaw_link_pixel(arm: str, t_ns: int, camera: Union[str, CameraCalibration] = "left", *,
                        seed: int = DEFAULT_SEED, image_size: Optional[Tuple[int, int]] = None,
                        config_dir: Optional[str] = None) -> Optional[Tuple[float, float]]:
    """Pixel of the tool-yaw link point (see true_yaw_link_camera_m), as true_tip_pixel."""
    model = load_camera(camera, config_dir, image_size) if isinstance(camera, str) else camera
    return model.project(true_yaw_link_camera_m(arm, t_ns, model, seed=seed, config_dir=config_dir))


def tip_marker_radius_px(arm: str, t_ns: int, camera: str = "left", *,
                         seed: int = DEFAULT_SEED, image_size: Optional[Tuple[int, int]] = None,
                         config_dir: Optional[str] = None) -> int:
    """Radius of the disc camera_sim draws for the PSM's tip (as SceneRenderer computes it)."""
    model = load_camera(camera, config_dir, image_size)
    depth_m = true_tip_camera_m(arm, t_ns, model, seed=seed, config_dir=config_dir)[2]
    radius = int(np.floor(float(model.camera_matrix[0, 0]) * TIP_MARKER_RADIUS_M / depth_m + 0.5))
    return min(TIP_MARKER_RADIUS_PX[1], max(TIP_MARKER_RADIUS_PX[0], radius))


def in_contact(arm: str, t_ns: int, *, tissue_depth_m: Optional[float] = None,
               seed: int = DEFAULT_SEED, config_dir: Optional[str] = None) -> bool:
    """The simulated contact input of the PSM at t_ns: tip deeper than the tissue plane
    (default: dvrk_sim's tissue_depth_m in config/sim.yaml)."""
    if tissue_depth_m is None:
        tissue_depth_m = simulator_parameters(config_dir)["dvrk_sim"]["tissue_depth_m"]
    return bool(true_tip_camera_m(arm, t_ns, "left", seed=seed, config_dir=config_dir)[2]
                > tissue_depth_m)
