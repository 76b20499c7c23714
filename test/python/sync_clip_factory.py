"""Simulator-like clips with a known camera latency, for the sync audit (surgsync.audit).

Each clip is what the online recorder would write from the simulator, built through the Python API:

- frames at ``fps`` (30 Hz); frame i of the endoscope pair is captured at c_i = start + i / fps, the
  side camera ``side_phase_ns`` later (it is not genlocked);
- every image is rendered as camera_sim renders it (src/sim/scene_renderer.cpp): a textured tissue
  plane at the contact depth seen through the camera's homography, per PSM a grey shaft line towards
  the remote centre and a filled disc of ``tip_marker_radius_px`` at ``true_tip_pixel(arm, c)``
  (1/16 px fixed-point drawing), then the time-code stripe of c on top;
- header stamps = capture time + the camera's latency (``latency_ms``: one number, or per camera);
- kinematics: the simulator's bit-exact samples (``surgsync.sim.arm_state``) at the 1 kHz tick nearest
  the left stamp, stamped with their sample time (as ``clip_factory.make_sim_clip``);
- calibration: the simulator's cameras scaled to ``size`` (left.yaml, right.yaml, side.yaml) and its
  hand-eye files (PSM1 open-cv, PSM2 dVRK form).

``still=True`` holds every arm at the pose of the first capture time (no motion; stamps still advance).
Images do not depend on the latency, so ``make_sync_clips`` renders one seed once and writes a clip
per latency (the PNG files hard-linked from the first clip). PNGs are encoded here (``png_bytes``,
zlib level ``png_compression``, default 0: stored rows, as the tests decode thousands of frames).
"""
from __future__ import annotations

import dataclasses
import math
import os
import pathlib
import shutil
import struct
import zlib
from typing import Dict, Mapping, Optional, Sequence, Tuple, Union

import cv2
import numpy as np

from surgsync.clip import (CameraCalibration, ClipWriter, RawClip, dump_camera_yaml, hand_eye_files_dict,
                           kinematic_record, time_syn_record)
from surgsync.clip import schema
from surgsync.clip.io import atomic_write_text
from surgsync.sim import arm_state, calibration as sim_calibration
from surgsync.sim.ground_truth import (TIP_MARKER_COLOURS_BGR, decode_capture_time_ns, encode_time_code, left_from_base, load_camera,
                                       simulator_parameters, tip_marker_radius_px, true_tip_pixel)
from surgsync.sim.trajectory import DEFAULT_SEED

from clip_factory import _sim_topics as _topics  # one model of the topics dvrk_sim publishes

SIZE = (320, 240)
FPS = 30.0
SECONDS = 8.0
TOOL_ARMS = ("PSM1", "PSM2")
CAMERAS = ("left", "right", "side")
KINEMATICS_PERIOD_NS = 1_000_000
SIDE_PHASE_NS = 11_000_000
#: equivalent_time_errors_ms counts a PSM in a frame only where its tip moves at least this fast.
MIN_SPEED_MPS = 0.005
SHAFT_DRAWN_LENGTH_M = 0.06      # kShaftDrawnLengthM of scene_renderer.h
SHAFT_COLOUR_BGR = (50, 50, 50)
SUBPIXEL_BITS = 4
TISSUE_HALF_EXTENT_M = 0.25
TISSUE_METRES_PER_PX = 0.0005    # coarser than camera_sim's 0.2 mm: the images are small
BACKGROUND_BGR = (40, 30, 60)


def trajectory_seed(seed: int) -> int:
    return DEFAULT_SEED + int(seed)


def start_ns(seed: int) -> int:
    return 1_000_000_000_000 + int(seed) * 37_000_000_000


def _latencies_ns(latency_ms: Union[float, Mapping[str, float]]) -> Dict[str, int]:
    if isinstance(latency_ms, Mapping):
        given = {camera: float(latency_ms.get(camera, latency_ms.get("left", 0.0))) for camera in CAMERAS}
    else:
        given = {camera: float(latency_ms) for camera in CAMERAS}
    return {camera: int(round(value * 1e6)) for camera, value in given.items()}


def tissue_texture(seed: int) -> np.ndarray:
    """The tissue texture of makeTissueTexture (blotches, grain, darker vessels), numpy's RNG."""
    side = int(round(2 * TISSUE_HALF_EXTENT_M / TISSUE_METRES_PER_PX))
    rng = np.random.default_rng(1000 + int(seed))
    coarse = rng.uniform(0, 1, (max(2, side // 24), max(2, side // 24))).astype(np.float32)
    blotches = cv2.resize(coarse, (side, side), interpolation=cv2.INTER_CUBIC)
    shade = np.clip(0.8 * blotches + 0.2 * rng.uniform(0, 1, (side, side)).astype(np.float32), 0, 1)
    texture = np.stack([80 + 50 * shade, 70 + 50 * shade, 160 + 70 * shade], axis=2).astype(np.uint8)
    for _ in range(12):
        point = rng.integers(0, side, 2)
        vessel = [point.copy()]
        for _ in range(7):
            point = point + rng.integers(-side // 10, side // 10 + 1, 2)
            vessel.append(point.copy())
        cv2.polylines(texture, [np.array(vessel, np.int32)], False, (70, 60, 140), max(1, side // 640),
                      cv2.LINE_AA)
    return texture


def tissue_view(camera: str, texture: np.ndarray, size: Tuple[int, int]) -> np.ndarray:
    """renderTissuePlane: the plane z = tissue_depth_m of the left camera through one homography."""
    model = load_camera(camera, None, tuple(size))
    depth_m = simulator_parameters()["camera_sim"]["tissue_depth_m"]
    s, e = TISSUE_METRES_PER_PX, TISSUE_HALF_EXTENT_M
    plane = np.array([[s, 0, -e], [0, s, -e], [0, 0, depth_m]])
    m = model.rotation_from_left @ plane
    m[:, 2] += model.translation_from_left_m
    homography = model.camera_matrix @ m
    return cv2.warpPerspective(texture, homography, tuple(size), flags=cv2.INTER_LINEAR,
                               borderMode=cv2.BORDER_CONSTANT, borderValue=BACKGROUND_BGR)


def _fixed(point) -> Tuple[int, int]:
    """cv drawing coordinates in 1/16 px (toFixedPoint: std::lround of the clamped value)."""
    limit = 1e6
    return tuple(int(math.floor(min(limit, max(-limit, float(c))) * (1 << SUBPIXEL_BITS) + 0.5)) for c in point)


def png_bytes(image_bgr: np.ndarray, level: int = 0) -> bytes:
    """An 8-bit RGB PNG of a BGR image (what cv2.imwrite writes, without its filter search: level 0
    stores the rows, which the tests decode fast)."""
    height, width = image_bgr.shape[:2]
    rows = np.empty((height, 1 + 3 * width), np.uint8)
    rows[:, 0] = 0  # filter type None
    rows[:, 1:] = image_bgr[:, :, ::-1].reshape(height, 3 * width)

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows.tobytes(), level))
            + chunk(b"IEND", b""))


def render(camera: str, t_ns: int, background: np.ndarray, seed: int, size: Tuple[int, int],
           time_code_ns: Optional[int] = None) -> np.ndarray:
    """One frame of ``camera`` captured at t_ns, drawn as SceneRenderer::render draws it."""
    model = load_camera(camera, None, tuple(size))
    frame = background.copy()
    markers = []
    for arm in TOOL_ARMS:
        tip_px = true_tip_pixel(arm, t_ns, camera, seed=trajectory_seed(seed), image_size=tuple(size))
        if tip_px is None:
            continue
        tip_base = np.asarray(arm_state(arm, t_ns, trajectory_seed(seed)).position_m)
        shaft_base = tip_base * (1.0 - SHAFT_DRAWN_LENGTH_M / np.linalg.norm(tip_base))
        camera_from_base = model.camera_from_left() @ left_from_base(arm)
        shaft_px = model.project((camera_from_base @ np.append(shaft_base, 1.0))[:3])
        radius = tip_marker_radius_px(arm, t_ns, camera, seed=trajectory_seed(seed), image_size=tuple(size))
        if shaft_px is not None:
            cv2.line(frame, _fixed(tip_px), _fixed(shaft_px), SHAFT_COLOUR_BGR, max(2, radius), cv2.LINE_8,
                     SUBPIXEL_BITS)
        markers.append((tip_px, radius, arm))
    for tip_px, radius, arm in markers:  # discs after every shaft
        cv2.circle(frame, _fixed(tip_px), radius << SUBPIXEL_BITS, TIP_MARKER_COLOURS_BGR[arm], cv2.FILLED,
                   cv2.LINE_8, SUBPIXEL_BITS)
    encode_time_code(t_ns if time_code_ns is None else time_code_ns, frame)
    return frame


def scaled_calibration(camera: str, size: Tuple[int, int]) -> CameraCalibration:
    model = load_camera(camera, None, tuple(size))
    return CameraCalibration(width=int(size[0]), height=int(size[1]), camera_name=camera, K=model.camera_matrix,
                             D=np.asarray(model.distortion, float), R=model.rectification, P=model.projection,
                             R_stereo=model.rotation_from_left, T_stereo=model.translation_from_left_m)


def _image_file(camera: str, index: int, dataset: str) -> pathlib.Path:
    return pathlib.Path(schema.image_folder(camera, schema.Variant.from_dataset_name(dataset))) / f"{index}.png"


def _link(source: pathlib.Path, target: pathlib.Path) -> None:
    target.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.link(source, target)
    except OSError:
        shutil.copyfile(source, target)


@dataclasses.dataclass(frozen=True)
class SyncClipSpec:
    """What a clip was made with (the tests' ground truth)."""

    path: pathlib.Path
    seed: int
    latency_ns: Dict[str, int]
    capture_ns: Tuple[int, ...]       # left/right capture time of each frame
    still: bool

    @property
    def trajectory_seed(self) -> int:
        return trajectory_seed(self.seed)


def make_sync_clips(data_root, latencies_ms: Sequence[Union[float, Mapping[str, float]]], seed: int = 0,
                    seconds: float = SECONDS, fps: float = FPS, size: Tuple[int, int] = SIZE, side: bool = True,
                    still: bool = False, dataset: str = "online_sync", hand_eye: bool = True,
                    calibration: bool = True, png_compression: int = 0,
                    hand_eye_error_m: Sequence[float] = (0.0, 0.0, 0.0)) -> list:
    """One clip per latency (same seed, same images); returns a SyncClipSpec per clip.

    ``hand_eye_error_m``: a translation (left camera frame) added to the hand-eye files written into
    the clip, while the images are rendered with the true ones (a miscalibrated registration)."""
    size = tuple(int(v) for v in size)
    cameras = CAMERAS if side else CAMERAS[:2]
    frames = int(round(seconds * fps))
    first_ns = start_ns(seed)
    capture = tuple(first_ns + int(round(i * 1e9 / fps)) for i in range(frames))
    hold_ns = capture[0]
    texture = tissue_texture(seed)
    backgrounds = {camera: tissue_view(camera, texture, size) for camera in cameras}
    specs, first = [], None
    for latency in latencies_ms:
        latency_ns = _latencies_ns(latency)
        with ClipWriter.create(data_root, dataset) as writer:
            for i, capture_ns in enumerate(capture):
                captured = {camera: capture_ns + (SIDE_PHASE_NS if camera == "side" else 0) for camera in cameras}
                stamps = {camera: captured[camera] + latency_ns[camera] for camera in cameras}
                for camera in cameras:
                    if first is None:
                        shown_ns = hold_ns if still else captured[camera]
                        image = render(camera, shown_ns, backgrounds[camera], seed, size,
                                       time_code_ns=captured[camera])
                        writer.write_image(camera, i, image, png_bytes=png_bytes(image, png_compression))
                    else:
                        _link(first / _image_file(camera, i, dataset), writer.path / _image_file(camera, i, dataset))
                sample_ns = int(round(stamps["left"] / KINEMATICS_PERIOD_NS)) * KINEMATICS_PERIOD_NS
                state_ns = hold_ns if still else sample_ns
                kinematics, kinematic_stamps = {}, {}
                for arm in schema.REQUIRED_ARMS:
                    topics = _topics(arm, arm_state(arm, state_ns, trajectory_seed(seed)))
                    kinematics[arm] = kinematic_record(arm, topics, 1000.0 if arm in schema.PSM_ARMS else None)
                    kinematic_stamps[arm] = {topic: sample_ns for topic in topics}
                writer.write_frame(i, kinematics=kinematics, time_syn=time_syn_record(stamps, kinematic_stamps),
                                   contact={})
            folder = writer.path / schema.CALIBRATION_FOLDER
            if calibration:
                writer.write_calibration(scaled_calibration("left", size), scaled_calibration("right", size))
                if side:
                    atomic_write_text(folder / "side.yaml", dump_camera_yaml(scaled_calibration("side", size)))
            if hand_eye and not any(hand_eye_error_m):
                writer.copy_hand_eye([sim_calibration.hand_eye_path("PSM1"),
                                      sim_calibration.hand_eye_path("PSM2", variant="dVRK")])
            elif hand_eye:
                for arm in TOOL_ARMS:
                    wrong = left_from_base(arm).copy()
                    wrong[:3, 3] += np.asarray(hand_eye_error_m, dtype=float)
                    writer.write_hand_eye(hand_eye_files_dict(arm, wrong, camera_frame="left_camera"))
        first = first or writer.path
        specs.append(SyncClipSpec(writer.path, seed, latency_ns, capture, still))
    return specs


def make_sync_clip(data_root, latency_ms: Union[float, Mapping[str, float]] = 45.0, seed: int = 0, **kwargs):
    """One clip; returns its SyncClipSpec (``.path`` is the clip folder)."""
    return make_sync_clips(data_root, [latency_ms], seed=seed, **kwargs)[0]


def equivalent_time_errors_ms(clip_path, seed: int) -> np.ndarray:
    """Ground truth of a clip's kinematic timing, one value per frame and PSM (ms).

    The time code of frame i's left image is its true capture time t (clips made here, and copies of
    them that keep the images). The clip's kinematics of the PSM give the tip position p
    (local_measured_cp); the simulator gives the true p*(t) and velocity v*(t). The equivalent time
    error dt = (p - p*) . v* / |v*|^2 is the shift of the true trajectory that best explains the
    position error: +45 ms for kinematics of 45 ms after the capture. Only where |v*| >=
    MIN_SPEED_MPS (slower, a time error hardly shows in the position)."""
    clip = RawClip(clip_path)
    found = []
    for index in clip.indices:
        capture_ns = decode_capture_time_ns(clip.read_image("left", index))
        for arm in TOOL_ARMS:
            position = np.asarray(clip.kinematics(arm, index)["arm"]["measured_data"]["local_measured_cp"]["position"])
            truth = arm_state(arm, capture_ns, trajectory_seed(seed))
            velocity = np.asarray(truth.linear_mps)
            if np.linalg.norm(velocity) >= MIN_SPEED_MPS:
                found.append(float((position - truth.position_m) @ velocity / (velocity @ velocity)) * 1e3)
    return np.asarray(found)
