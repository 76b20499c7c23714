"""Synthetic raw clips with known answers, written through surgsync.clip.ClipWriter.

The scene is a flat textured plane facing the camera: the left image of frame i is a window of a
large random texture moved by ``window_step_px`` per frame (so the flow from frame i to i + 1 is
-window_step_px everywhere), and the right image is the same window moved by ``disparity_px``
(so every pixel has that disparity). Cameras are ideal pinholes (no distortion) with baseline
BASELINE_M; tips are given in the left camera frame and written through a known hand-eye transform.
"""
from __future__ import annotations

import math
from typing import Dict, Mapping, Optional, Sequence

import cv2
import numpy as np

from surgsync.clip import (CameraCalibration, ClipWriter, hand_eye_files_dict, kinematic_record,
                           meta_data_record, time_syn_record)
from surgsync.clip import schema

WIDTH, HEIGHT = 160, 120
FOCAL_PX = 200.0
CENTER = ((WIDTH - 1) / 2.0, (HEIGHT - 1) / 2.0)
BASELINE_M = 0.005
T0_NS = 1_700_000_000_000_000_000
PERIOD_NS = 33_333_333
#: camera <- PSM base used for every PSM: 180 deg about x (the camera looks down on the base) + offset.
CAMERA_T_BASE = np.array([[1.0, 0, 0, 0.01], [0, -1, 0, 0.02], [0, 0, -1, 0.15], [0, 0, 0, 1]])
#: Default kinematic stamp offsets from the left image stamp (ns), per topic.
KINEMATIC_OFFSET_NS = {"measured_js": 200_000, "measured_cp": -300_000, "measured_cv": 400_000,
                       "local_measured_cp": -500_000, "setpoint_js": 600_000, "setpoint_cp": -700_000,
                       "jaw_measured_js": 800_000, "jaw_setpoint_js": -900_000}
RIGHT_OFFSET_NS = 1_000


def calibration(name: str, baseline_m: float = 0.0) -> CameraCalibration:
    K = np.array([[FOCAL_PX, 0, CENTER[0]], [0, FOCAL_PX, CENTER[1]], [0, 0, 1]])
    P = np.hstack([K, [[-FOCAL_PX * baseline_m], [0], [0]]])
    return CameraCalibration(width=WIDTH, height=HEIGHT, camera_name=name, K=K, D=np.zeros(5), R=np.eye(3),
                             P=P, T_stereo=np.array([-baseline_m, 0.0, 0.0]))


def texture(height: int, width: int, seed: int = 7) -> np.ndarray:
    """Smooth random BGR texture: enough gradient everywhere for stereo and flow."""
    rng = np.random.default_rng(seed)
    noise = rng.uniform(0, 255, (height, width)).astype(np.float32)
    smooth = cv2.GaussianBlur(noise, (0, 0), 1.5)
    smooth = (smooth - smooth.min()) / (smooth.max() - smooth.min()) * 255
    return cv2.cvtColor(smooth.astype(np.uint8), cv2.COLOR_GRAY2BGR)


def window(scene: np.ndarray, x: int, y: int) -> np.ndarray:
    return np.ascontiguousarray(scene[y:y + HEIGHT, x:x + WIDTH])


def pose(position: Sequence[float], quaternion_xyzw: Sequence[float] = (0, 0, 0, 1)) -> dict:
    return {"position": [float(v) for v in position], "orientation": [float(v) for v in quaternion_xyzw]}


def arm_topics(arm: str, cp: dict) -> dict:
    joints = schema.JOINT_COUNT[arm]
    js = {"position": [0.1] * joints, "velocity": [0.0] * joints, "effort": [0.0] * joints}
    topics = {"measured_js": js, "setpoint_js": js, "measured_cp": cp, "setpoint_cp": cp,
              "local_measured_cp": cp, "measured_cv": {"linear": [0.0] * 3, "angular": [0.0] * 3}}
    if arm in schema.PSM_ARMS:
        topics["jaw_measured_js"] = {"position": [0.3]}
        topics["jaw_setpoint_js"] = {"position": [0.3]}
    return topics


def base_point(point_cam: Sequence[float], camera_T_base: np.ndarray = CAMERA_T_BASE) -> np.ndarray:
    return (np.linalg.inv(camera_T_base) @ np.append(np.asarray(point_cam, float), 1.0))[:3]


def expected_pixel(point_cam: Sequence[float]):
    x, y, z = point_cam
    return FOCAL_PX * x / z + CENTER[0], FOCAL_PX * y / z + CENTER[1]


def make_clip(data_root, frames: int = 3, dataset: str = "online_test", disparity_px: int = 8,
              window_step_px: Sequence[int] = (3, 2), tips_cam: Optional[Mapping[str, Sequence]] = None,
              hand_eye_arms: Sequence[str] = ("PSM1", "PSM2"), ecm_poses: Optional[Sequence[dict]] = None,
              kinematic_offset_ns: Optional[Mapping[str, int]] = None, side: bool = False,
              period_ns: Sequence[int] = (), stereo: bool = True):
    """Write a finalized clip; returns its folder.

    ``tips_cam``: per PSM, one left-camera-frame point per frame (default: a circle in front of the
    camera). ``ecm_poses``: per frame, the ECM local_measured_cp pose block (default identity).
    ``period_ns``: per-frame intervals of the left stamps (default PERIOD_NS each).
    """
    scene = texture(HEIGHT + 64, WIDTH + 64 + disparity_px)
    offsets = dict(KINEMATIC_OFFSET_NS, **(kinematic_offset_ns or {}))
    if tips_cam is None:
        tips_cam = {arm: [(0.02 * math.cos(i) - 0.01 * k, 0.015 * math.sin(i), 0.12) for i in range(frames)]
                    for k, arm in enumerate(("PSM1", "PSM2"))}
    left_ns = T0_NS
    with ClipWriter.create(data_root, dataset) as writer:
        for i in range(frames):
            if i:
                left_ns += period_ns[i - 1] if len(period_ns) >= i else PERIOD_NS
            x, y = window_step_px[0] * i, window_step_px[1] * i
            images = {"left": window(scene, x, y)}
            if stereo:
                images["right"] = window(scene, x + disparity_px, y)
            if side:
                images["side"] = window(scene, 0, 0)
            kinematics, stamps = {}, {}
            for arm in schema.REQUIRED_ARMS:
                if arm == "ECM":
                    cp = ecm_poses[i] if ecm_poses else pose((0, 0, 0))
                else:
                    cp = pose(base_point(tips_cam[arm][i]))
                topics = arm_topics(arm, cp)
                kinematics[arm] = kinematic_record(arm, topics, 1000.0 if arm != "ECM" else None)
                stamps[arm] = {topic: left_ns + offsets[topic] for topic in topics}
            image_stamps = {"left": left_ns, "right": left_ns + RIGHT_OFFSET_NS}
            if side:
                image_stamps["side"] = left_ns - 5_000_000
            writer.write_frame(i, kinematics=kinematics, time_syn=time_syn_record(image_stamps, stamps),
                               contact={"PSM1": i % 2}, images=images, phase="3" if i else None)
        writer.write_calibration(calibration("left"), calibration("right", BASELINE_M))
        for arm in hand_eye_arms:
            writer.write_hand_eye(hand_eye_files_dict(arm, CAMERA_T_BASE))
        writer.finalize(meta_data_record(user_id="1", case_type="Digital Simulation"))
    return writer.path


# --- simulator clips ---------------------------------------------------------------------------
SIM_LATENCY_NS = 20_000_000  # header stamp of an image = its true capture time + this (camera_sim's default)
SIM_KINEMATICS_PERIOD_NS = 1_000_000  # dvrk_sim publishes at 1 kHz


def _sim_topics(arm: str, state) -> dict:
    """The topics dvrk_sim publishes for one sample (no base frame: measured_cp = local/measured_cp)."""
    joints = {"position": state.position, "velocity": state.velocity, "effort": state.effort}
    cp = {"position": state.position_m, "orientation": state.orientation_xyzw}
    topics = {"measured_js": joints, "setpoint_js": joints, "measured_cp": cp, "setpoint_cp": cp,
              "local_measured_cp": cp, "measured_cv": {"linear": state.linear_mps, "angular": state.angular_radps}}
    if arm in schema.PSM_ARMS:
        jaw = {"position": [state.jaw_position_rad]}
        topics.update(jaw_measured_js=jaw, jaw_setpoint_js=jaw)
    return topics


def make_sim_clip(data_root, frames: int = 6, frame_step_ns: int = 700_000_000,
                  start_ns: int = 1_000_000_000_000, dataset: str = "online_sim"):
    """A clip as the online recorder would write from the simulator, built through its Python API.

    Images are black with the simulator's time code of their true capture time t_c; their header
    stamps are t_c + SIM_LATENCY_NS; kinematics are the simulator's (bit-exact) samples at the
    1 kHz tick nearest the left stamp, stamped with their sample time. Calibration and hand-eye
    files are the ones the simulator ships (PSM2 only in its dVRK form).
    """
    import shutil

    from surgsync.sim import arm_state, calibration as sim_calibration
    from surgsync.sim.ground_truth import encode_time_code

    left_doc = sim_calibration.load_camera_calibration(sim_calibration.camera_yaml_path("left"))
    size = (left_doc.height_px, left_doc.width_px, 3)
    with ClipWriter.create(data_root, dataset) as writer:
        for i in range(frames):
            capture_ns = start_ns + i * frame_step_ns
            left_ns = capture_ns + SIM_LATENCY_NS
            sample_ns = int(round(left_ns / SIM_KINEMATICS_PERIOD_NS)) * SIM_KINEMATICS_PERIOD_NS
            images = {}
            for camera in ("left", "right"):
                image = np.zeros(size, np.uint8)
                encode_time_code(capture_ns, image)  # the stereo pair is genlocked: one capture time
                images[camera] = image
            kinematics, stamps = {}, {}
            for arm in schema.REQUIRED_ARMS:
                topics = _sim_topics(arm, arm_state(arm, sample_ns))
                kinematics[arm] = kinematic_record(arm, topics, 1000.0 if arm in schema.PSM_ARMS else None)
                stamps[arm] = {topic: sample_ns for topic in topics}
            writer.write_frame(i, kinematics=kinematics,
                               time_syn=time_syn_record({"left": left_ns, "right": left_ns}, stamps),
                               contact={}, images=images)
        folder = writer.path / "camera_calibration"
        for name in ("left.yaml", "right.yaml", "stereo_calib_params.json"):
            shutil.copyfile(sim_calibration.CONFIG_DIR / "calibration" / name, folder / name)
        writer.copy_hand_eye([sim_calibration.hand_eye_path("PSM1"),
                              sim_calibration.hand_eye_path("PSM2", variant="dVRK")])
        # as the recorders write it with sim:=true: the simulator's tool type per PSM (reproject reads it)
        writer.finalize(meta_data_record(case_type="Digital Simulation",
                                         tool_types={arm: "SURGSYNC_SIM" for arm in schema.PSM_ARMS}))
    return writer.path
