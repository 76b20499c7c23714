"""Synthetic offline raw logs (docs/raw_log_format.md) for the detached-matching tests.

Kinematics are linear in time (joint i = a_i + b_i t, position likewise) and orientations rotate
about z at a constant rate, so linear interpolation and slerp have exact answers; each video frame
is a flat grey whose level encodes its frame number.
"""
import json
import math
import pathlib

import cv2
import numpy as np

from surgsync.rawlog import reader as rawlog
from surgsync.clip.calibration import CameraCalibration, dump_camera_yaml
from surgsync.rawlog.reader import KinMessageType
from surgsync.rawlog.writer import MjpegVideoWriter

T0_NS = 1_700_000_000_000_000_000
WIDTH, HEIGHT = 32, 24
ARMS = ("PSM1", "PSM2", "ECM")
JOINTS = {"PSM1": 6, "PSM2": 6, "ECM": 4}
# clip topic -> (message type, topic suffix)
ARM_TOPICS = {"measured_js": KinMessageType.JOINT_STATE, "measured_cp": KinMessageType.POSE,
              "measured_cv": KinMessageType.TWIST, "setpoint_js": KinMessageType.JOINT_STATE,
              "jaw_measured_js": KinMessageType.JOINT_STATE}
ANGULAR_RATE_RAD_S = 0.5


def grey_level(frame_number):
    return (7 * frame_number) % 200 + 20


def joint_value(arm, joint, t_ns):
    t_s = (t_ns - T0_NS) / 1e9
    return 0.1 * (joint + 1) + 0.01 * (joint + 1) * t_s + (0.5 if arm == "PSM2" else 0.0)


def position_value(t_ns):
    t_s = (t_ns - T0_NS) / 1e9
    return np.array([0.01 + 0.002 * t_s, -0.02 + 0.001 * t_s, 0.1 - 0.003 * t_s])


def orientation_value(t_ns):
    angle = ANGULAR_RATE_RAD_S * (t_ns - T0_NS) / 1e9
    return np.array([0.0, 0.0, math.sin(angle / 2), math.cos(angle / 2)])


def topic_values(arm, message_type, stamps_ns, joints):
    rows = []
    for t in stamps_ns:
        if message_type is KinMessageType.JOINT_STATE:
            q = [joint_value(arm, j, t) for j in range(joints)]
            rows.append(q + [0.01 * (j + 1) for j in range(joints)] + [0.0] * joints)
        elif message_type is KinMessageType.POSE:
            rows.append(list(position_value(t)) + list(orientation_value(t)))
        else:
            rows.append([0.002, 0.001, -0.003, 0.0, 0.0, ANGULAR_RATE_RAD_S])
    return np.array(rows, dtype=float).reshape(len(stamps_ns), -1)


def camera_stamps(rate_hz, duration_s, offset_ns):
    count = int(duration_s * rate_hz)
    return T0_NS + offset_ns + np.round(np.arange(count) * 1e9 / rate_hz).astype(np.int64)


def frame_image(number):
    return np.full((HEIGHT, WIDTH, 3), grey_level(number), dtype=np.uint8)


def write_video(raw, stem, stamps_ns, finalized=True, codec="mjpeg"):
    timetable = raw / "meta" / f"{stem}_timetable.json"
    if codec == "mjpeg":  # through the one Python writer of the format
        mjpeg = MjpegVideoWriter(raw / f"{stem}.mjpeg", timetable)
        for number, stamp in enumerate(stamps_ns):
            ok, jpeg = cv2.imencode(".jpg", frame_image(number), [cv2.IMWRITE_JPEG_QUALITY, 95])
            assert ok
            mjpeg.append(jpeg.tobytes(), int(stamp), int(stamp) + 3_000_000)
        mjpeg.close(finalize=finalized)
        if not len(stamps_ns):  # the writer creates its files at the first frame; the logger at start
            (raw / f"{stem}.mjpeg").write_bytes(b"")
            timetable.write_text("[]" if finalized else "")
        return
    entries = []
    writer = cv2.VideoWriter(str(raw / f"{stem}.mkv"), cv2.CAP_FFMPEG, cv2.VideoWriter_fourcc(*"FFV1"), 30.0,
                             (WIDTH, HEIGHT))
    for number, stamp in enumerate(stamps_ns):
        entries.append({"frame": number, "timestamp_ns": int(stamp), "receive_ns": int(stamp) + 3_000_000})
        writer.write(frame_image(number))
    writer.release()
    if finalized:
        timetable.write_text(json.dumps(entries))
    else:
        timetable.write_text("".join(json.dumps(e) + "\n" for e in entries))


def make_raw_log(root, duration_s=1.0, left_hz=30.0, kin_hz=1000.0, side=True, contact=True, clean=True,
                 codec="mjpeg"):
    """Write a raw log under root/offline_raw/0 and return its path."""
    raw = pathlib.Path(root) / "offline_raw" / "0"
    for folder in ("kin", "meta", "camera_info", "camera_calibration", "hand_eye_calibration"):
        (raw / folder).mkdir(parents=True, exist_ok=True)
    streams = []
    cameras = [("left", "left", left_hz, 0), ("right", "right", left_hz, 2_000_000)]
    if side:
        cameras.append(("side", "side1", left_hz / 2, 5_000_000))
    for name, stem, rate, offset in cameras:
        write_video(raw, stem, camera_stamps(rate, duration_s, offset), finalized=clean, codec=codec)
        extension = ".mkv" if codec == "ffv1" else ".mjpeg"
        streams.append({"id": name, "topic": f"/{name}/image_raw", "kind": "image", "arm": "", "required": True,
                        "clip_topic": name, "file": f"{stem}{extension}", "timetable": f"meta/{stem}_timetable.json",
                        "codec": codec})
    kin_stamps = T0_NS - 50_000_000 + np.round(np.arange(int((duration_s + 0.1) * kin_hz)) * 1e9 / kin_hz
                                                ).astype(np.int64)
    for arm in ARMS:
        for topic, message_type in ARM_TOPICS.items():
            if topic.startswith("jaw") and arm == "ECM":
                continue
            joints = 1 if topic.startswith("jaw") else JOINTS[arm]
            counts = {KinMessageType.JOINT_STATE: (joints,) * 3, KinMessageType.POSE: (3, 4),
                      KinMessageType.TWIST: (3, 3)}[message_type]
            values = topic_values(arm, message_type, kin_stamps, joints)
            stem = f"{arm}_{topic}"
            (raw / "kin" / f"{stem}.bin").write_bytes(rawlog.encode_kin_log(
                f"/{arm}/{topic}", message_type, counts, kin_stamps, kin_stamps + 100_000, values))
            streams.append({"id": f"{arm}/{topic}", "topic": f"/{arm}/{topic}", "kind": message_type.name.lower(),
                            "arm": arm, "required": True, "clip_topic": topic, "file": f"kin/{stem}.bin"})
    if contact:
        # PSM1: on at 0.3 s, off at 0.6 s (events only: the state holds in between)
        events = np.array([T0_NS + 100_000_000, T0_NS + 300_000_000, T0_NS + 600_000_000], dtype=np.int64)
        (raw / "kin" / "PSM1_contact.bin").write_bytes(rawlog.encode_kin_log(
            "/PSM1/contact", KinMessageType.CONTACT, (1,), events, events, np.array([[0.0], [1.0], [0.0]])))
        streams.append({"id": "PSM1/contact", "topic": "/PSM1/contact", "kind": "contact", "arm": "PSM1",
                        "required": False, "clip_topic": "contact", "file": "kin/PSM1_contact.bin"})
    (raw / "meta" / "streams.json").write_text(json.dumps({"format_version": 1, "streams": streams}))
    (raw / "meta" / "meta_data.json").write_text(json.dumps({
        "user_id": "7", "operator_skill_level": "Novice", "case_type": "Digital Simulation",
        "tool": {"PSM1": None, "PSM2": None}, "failure": [], "recovery": [], "task": None,
        "recorder": "surgsync raw_logger"}))
    if clean:
        (raw / "meta" / "end_times.json").write_text("{}")
    for name in ("left", "right"):
        calibration = CameraCalibration(width=WIDTH, height=HEIGHT, camera_name=name, K=np.eye(3), D=np.zeros(5),
                                        R=np.eye(3), P=np.hstack([np.eye(3), [[-0.005 if name == "right" else 0],
                                                                                  [0], [0]]]),
                                        T_stereo=np.array([-0.005 if name == "right" else 0.0, 0, 0]))
        (raw / "camera_info" / f"{name}.yaml").write_text(dump_camera_yaml(calibration))
    return raw
