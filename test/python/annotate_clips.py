"""Synthetic clips for the annotation tool's tests, written with surgsync.clip.ClipWriter."""
import math

import numpy as np

from surgsync.clip import CameraCalibration, ClipWriter, kinematic_record, meta_data_record, schema, time_syn_record

T0_NS = 1_700_000_000_000_000_000
PERIOD_NS = 33_333_333
WIDTH, HEIGHT = 64, 48


def _calibration(name, tx=0.0):
    K = np.array([[80.0, 0, WIDTH / 2], [0, 80.0, HEIGHT / 2], [0, 0, 1]])
    P = np.hstack([K, [[-80.0 * tx], [0], [0]]])
    return CameraCalibration(width=WIDTH, height=HEIGHT, camera_name=name, K=K, D=np.zeros(5), R=np.eye(3), P=P,
                             T_stereo=np.array([-tx, 0.0, 0.0]))


def jaw_rad(arm, frame):
    """The jaw opening the fixture writes: a slow sine, out of phase between the PSMs."""
    return 0.6 + 0.5 * math.sin(frame / 5.0 + (0.0 if arm == "PSM1" else math.pi / 2))


def sensor_contact(frame):
    """Contact the fixture's 'sensor' reports: PSM1 in contact on frames 5..9, PSM2 never."""
    return {"PSM1": int(5 <= frame <= 9), "PSM2": 0}


def _topics(arm, frame):
    joints = {"position": [0.01 * frame] * schema.JOINT_COUNT[arm]}
    topics = {"measured_js": joints, "measured_cp": {"position": [0.0, 0.0, 0.1], "orientation": [0, 0, 0, 1.0]}}
    if arm in schema.PSM_ARMS:
        topics["jaw_measured_js"] = {"position": [jaw_rad(arm, frame)]}
    return topics


def write_clip(data_root, frames=20, dataset="online_test", images=True, meta=None):
    """A finalized clip of ``frames`` frames: grey-level images, jaw kinematics, sensor contact."""
    with ClipWriter.create(data_root, dataset) as writer:
        for i in range(frames):
            left_ns = T0_NS + i * PERIOD_NS
            grey = (7 * i) % 256
            shown = {s: np.full((HEIGHT, WIDTH, 3), grey, np.uint8) for s in ("left", "right")} if images else None
            kin = {arm: kinematic_record(arm, _topics(arm, i), 1000.0) for arm in schema.REQUIRED_ARMS}
            stamps = {arm: {"measured_js": left_ns} for arm in schema.REQUIRED_ARMS}
            writer.write_frame(i, kinematics=kin, time_syn=time_syn_record({"left": left_ns, "right": left_ns}, stamps),
                               contact=sensor_contact(i), images=shown)
        writer.write_calibration(_calibration("left"), _calibration("right", tx=0.005))
        writer.finalize(meta if meta is not None else meta_data_record(user_id="7", task="peg_transfer"))
    return writer.path
