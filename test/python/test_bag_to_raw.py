"""bag_to_raw.py (surgsync.bagimport) on small bags written here with the rosbag API: raw and
compressed cameras, every kinematic message type, split bags, and the broken inputs (missing
topics, .bag.active, truncated bag, no bag). The raw log is read back with surgsync.rawlog.reader /
RawRecording and the video reader, frame by frame and sample by sample, then matched."""
import json
import math
import os
import pathlib
import shutil
import subprocess
import sys

import cv2
import numpy as np
import pytest

from conftest import REPO_ROOT, workspace_binary

rosbag = pytest.importorskip("rosbag", reason="needs Debian's python3-rosbag (run with /usr/bin/python3)")
import rospy  # noqa: E402  (with rosbag: genpy's Time)
from geometry_msgs.msg import PoseStamped, TransformStamped, TwistStamped  # noqa: E402
from sensor_msgs.msg import CameraInfo, CompressedImage, Image, JointState, Joy  # noqa: E402

from surgsync.rawlog import reader as rawlog  # noqa: E402
from surgsync.bagimport import cli  # noqa: E402
from surgsync.clip import errors, validate_clip  # noqa: E402
from surgsync.detached_match import MatchOptions, run_match  # noqa: E402
from surgsync.rawlog.recording import RawRecording, read_mjpeg_frame  # noqa: E402

T0_NS = 1_700_000_000_000_000_000
WIDTH, HEIGHT = 48, 32
CAMERA_HZ = 30.0
KIN_HZ = 200.0
DURATION_S = 1.0
RECEIVE_DELAY_NS = 2_000_000  # record time = stamp + 2 ms
JPEG_PADDING = b"\0" * 7  # a grabber's bytes after the end-of-image marker: not stored
JOINTS = {"PSM1": 6, "ECM": 4}


@pytest.fixture(autouse=True)
def _stream_table_of_the_workspace(monkeypatch):
    monkeypatch.setenv("SURGSYNC_STREAM_TABLE", str(workspace_binary("stream_table")))


def _time(ns):
    return rospy.Time(int(ns // 1_000_000_000), int(ns % 1_000_000_000))


def camera_stamps(offset_ns=0, rate_hz=CAMERA_HZ):
    return [T0_NS + offset_ns + int(round(i * 1e9 / rate_hz)) for i in range(int(DURATION_S * rate_hz))]


def kin_stamps():
    start = T0_NS - 20_000_000
    return [start + int(round(i * 1e9 / KIN_HZ)) for i in range(int((DURATION_S + 0.05) * KIN_HZ))]


def frame_image(camera, number):
    """A frame whose pixels encode camera and number (a gradient, so JPEG has work to do)."""
    base = {"left": 40, "right": 90, "side": 140}[camera]
    image = np.zeros((HEIGHT, WIDTH, 3), dtype=np.uint8)
    image[:, :, 0] = (base + 3 * number) % 256
    image[:, :, 1] = np.arange(WIDTH, dtype=np.uint8)[None, :] * 4
    image[:, :, 2] = np.arange(HEIGHT, dtype=np.uint8)[:, None] * 6
    return image


def side_jpeg(number):
    ok, data = cv2.imencode(".jpg", frame_image("side", number), [cv2.IMWRITE_JPEG_QUALITY, 80])
    assert ok
    return data.tobytes()


def joint_value(arm, joint, t_ns):
    return 0.1 * (joint + 1) + 0.02 * (joint + 1) * (t_ns - T0_NS) / 1e9 + (0.3 if arm == "ECM" else 0.0)


def position(t_ns):
    t_s = (t_ns - T0_NS) / 1e9
    return (0.01 + 0.002 * t_s, -0.02 + 0.001 * t_s, 0.1 - 0.003 * t_s)


def orientation(t_ns):
    angle = 0.5 * (t_ns - T0_NS) / 1e9
    return (0.0, 0.0, math.sin(angle / 2), math.cos(angle / 2))


def contact_events():
    return [(T0_NS + 100_000_000, 0), (T0_NS + 300_000_000, 1), (T0_NS + 600_000_000, 0)]


def camera_info(camera):
    msg = CameraInfo()
    msg.header.frame_id = camera
    msg.width, msg.height = WIDTH, HEIGHT
    msg.distortion_model = "plumb_bob"
    msg.D = [0.01, 0.0, 0.0, 0.0, 0.0]
    msg.K = [50.0, 0, WIDTH / 2, 0, 50.0, HEIGHT / 2, 0, 0, 1]
    msg.R = [1.0, 0, 0, 0, 1, 0, 0, 0, 1]
    tx = -50.0 * 0.005 if camera == "right" else 0.0
    msg.P = [50.0, 0, WIDTH / 2, tx, 0, 50.0, HEIGHT / 2, 0, 0, 0, 1, 0]
    return msg


def bag_messages(arms=("PSM1", "ECM"), left=True, info=True):
    """Every message of the scenario as (record ns, topic, message), in record-time order."""
    out = []
    cameras = [("left", 0), ("right", 1_000_000)] if left else [("right", 1_000_000)]
    for camera, offset in cameras:
        for number, stamp in enumerate(camera_stamps(offset)):
            msg = Image(height=HEIGHT, width=WIDTH, encoding="bgr8" if camera == "left" else "rgb8",
                        step=WIDTH * 3)
            image = frame_image(camera, number)
            msg.data = (image if camera == "left" else image[:, :, ::-1]).tobytes()
            msg.header.stamp = _time(stamp)
            out.append((stamp + RECEIVE_DELAY_NS, f"/endoscope/{camera}/image_raw", msg))
            if info and number % 10 == 0:
                cam_info = camera_info(camera)
                cam_info.header.stamp = _time(stamp)
                out.append((stamp + RECEIVE_DELAY_NS, f"/endoscope/{camera}/camera_info", cam_info))
    for number, stamp in enumerate(camera_stamps(3_000_000, CAMERA_HZ / 2)):
        msg = CompressedImage(format="jpeg", data=side_jpeg(number) + JPEG_PADDING)
        msg.header.stamp = _time(stamp)
        out.append((stamp + RECEIVE_DELAY_NS, "/side/image_raw/compressed", msg))
    for stamp in kin_stamps():
        receive = stamp + RECEIVE_DELAY_NS
        for arm in arms:
            joints = JOINTS[arm]
            js = JointState(position=[joint_value(arm, j, stamp) for j in range(joints)],
                            velocity=[0.02 * (j + 1) for j in range(joints)], effort=[])
            js.header.stamp = _time(stamp)
            out.append((receive, f"/{arm}/measured_js", js))
            cp = PoseStamped()
            cp.header.stamp = _time(stamp)
            (cp.pose.position.x, cp.pose.position.y, cp.pose.position.z) = position(stamp)
            (cp.pose.orientation.x, cp.pose.orientation.y, cp.pose.orientation.z,
             cp.pose.orientation.w) = orientation(stamp)
            out.append((receive, f"/{arm}/measured_cp", cp))
            setpoint = TransformStamped()
            setpoint.header.stamp = _time(stamp)
            t = setpoint.transform
            (t.translation.x, t.translation.y, t.translation.z) = position(stamp)
            (t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w) = orientation(stamp)
            out.append((receive, f"/{arm}/setpoint_cp", setpoint))
            cv = TwistStamped()
            cv.header.stamp = _time(stamp)
            cv.twist.linear.x, cv.twist.angular.z = 0.002, 0.5
            out.append((receive, f"/{arm}/measured_cv", cv))
            if arm.startswith("PSM"):
                jaw = JointState(position=[0.2 + 0.1 * (stamp - T0_NS) / 1e9], velocity=[0.1], effort=[0.0])
                jaw.header.stamp = _time(stamp)
                out.append((receive, f"/{arm}/jaw/measured_js", jaw))
    for stamp, state in contact_events():
        joy = Joy(buttons=[state])
        joy.header.stamp = _time(stamp)
        out.append((stamp, "/PSM1/contact", joy))
    out.sort(key=lambda item: item[0])
    return out


def write_bag(path, messages, close=True):
    bag = rosbag.Bag(str(path), "w", chunk_threshold=64 * 1024)
    for receive_ns, topic, msg in messages:
        bag.write(topic, msg, _time(receive_ns))
    if close:
        bag.close()
    else:  # as a killed `rosbag record` leaves it: the chunks so far on disk, no index
        bag._file.flush()
        os.fsync(bag._file.fileno())
    return path


def convert(capsys, *args):
    rc = cli.main([str(a) for a in args])
    captured = capsys.readouterr()
    return rc, captured.out, captured.err


def raw_dirs(root):
    return sorted((root / "offline_raw").iterdir(), key=lambda p: int(p.name)) if (root / "offline_raw").is_dir() else []


@pytest.fixture(scope="module")
def messages():
    return bag_messages()


def _prefix(got, sent, cut_ns, what):
    """got is sent (or, with cut_ns, a prefix of it holding at least everything recorded before
    cut_ns): the indices of sent that were converted."""
    if cut_ns is None:
        assert len(got) == len(sent), what
        return len(sent)
    assert len(got) >= sum(1 for r, _ in sent if r < cut_ns), what
    return len(got)


def assert_raw_log_holds(raw, messages, cut=False):
    """Every frame and sample of `messages` is in the raw log, in order, exactly; cut: a prefix in
    record time (a reindexed bag), up to the last record time the raw log holds."""
    recording = RawRecording.open(raw)
    sent = {}
    for receive_ns, topic, msg in messages:
        sent.setdefault(topic, []).append((receive_ns, msg))
    cut_ns = None
    if cut:
        cut_ns = max([int(c.timetable.receive_ns[-1]) for c in recording.cameras.values()] +
                     [int(s.log.receive_ns[-1]) for s in recording.kinematics])
    for camera, topic in (("left", "/endoscope/left/image_raw"), ("right", "/endoscope/right/image_raw"),
                          ("side", "/side/image_raw/compressed")):
        stream = recording.cameras[camera]
        table = stream.timetable
        count = _prefix(table.stamps_ns, sent[topic], cut_ns, camera)
        expected = sent[topic][:count]
        np.testing.assert_array_equal(table.stamps_ns, [m.header.stamp.to_nsec() for _, m in expected])
        np.testing.assert_array_equal(table.receive_ns, [r for r, _ in expected])
        for number, (offset, size) in enumerate(zip(table.byte_offsets, table.byte_sizes)):
            with open(stream.video_path, "rb") as handle:
                handle.seek(int(offset))
                stored = handle.read(int(size))
            if camera == "side":  # the camera's own JPEG, byte for byte, without the padding
                assert stored == side_jpeg(number)
            else:  # a raw frame: OpenCV's JPEG of its pixels (rgb8 converted to BGR first)
                ok, jpeg = cv2.imencode(".jpg", frame_image(camera, number), [cv2.IMWRITE_JPEG_QUALITY, 90])
                assert stored == jpeg.tobytes(), f"{camera} frame {number}"
            decoded = read_mjpeg_frame(stream.video_path, int(offset), int(size))
            assert decoded.shape == (HEIGHT, WIDTH, 3)
        capture = cv2.VideoCapture(str(stream.video_path), cv2.CAP_FFMPEG)  # ffmpeg reads it too (-f mjpeg)
        frames = 0
        while capture.grab():
            frames += 1
        assert frames == len(table), camera
    kinematics = {stream.topic: stream for stream in recording.kinematics}
    for topic, every in sent.items():
        if "image" in topic or "camera_info" in topic or topic.endswith("contact"):
            continue
        log = kinematics[topic].log
        expected = every[:_prefix(log.stamps_ns, every, cut_ns, topic)]
        np.testing.assert_array_equal(log.stamps_ns, [m.header.stamp.to_nsec() for _, m in expected])
        np.testing.assert_array_equal(log.receive_ns, [r for r, _ in expected])
        msg = expected[0][1]
        if isinstance(msg, JointState):
            np.testing.assert_array_equal(log.group("position"), [m.position for _, m in expected])
            np.testing.assert_array_equal(log.group("velocity"), [m.velocity for _, m in expected])
            assert log.group("effort").shape[1] == len(msg.effort)
        elif isinstance(msg, PoseStamped):
            np.testing.assert_array_equal(log.group("position"), [position(m.header.stamp.to_nsec())
                                                                  for _, m in expected])
            np.testing.assert_array_equal(log.group("orientation"), [orientation(m.header.stamp.to_nsec())
                                                                     for _, m in expected])
        elif isinstance(msg, TransformStamped):
            assert log.message_type is rawlog.KinMessageType.POSE
            np.testing.assert_array_equal(log.group("orientation"), [orientation(m.header.stamp.to_nsec())
                                                                     for _, m in expected])
        else:
            np.testing.assert_array_equal(log.group("linear"), [[0.002, 0, 0]] * len(expected))
            np.testing.assert_array_equal(log.group("angular"), [[0, 0, 0.5]] * len(expected))
    contact = recording.contacts["PSM1"].log
    events = contact_events()  # (stamp = record time, state)
    events = events[:_prefix(contact.stamps_ns, events, cut_ns, "contact")]
    np.testing.assert_array_equal(contact.stamps_ns, [s for s, _ in events])
    np.testing.assert_array_equal(contact.values[:, 0], [float(v) for _, v in events])
    return recording


def test_converts_every_frame_and_sample_exactly(tmp_path, capsys, messages):
    bag = write_bag(tmp_path / "session.bag", messages)
    rc, out, err = convert(capsys, bag, "--out", tmp_path / "data", "--user-id", "4",
                           "--case-type", "Digital Simulation", "--hand-eye-dir", REPO_ROOT / "config" / "hand_eye")
    assert rc == 0, err
    assert "Traceback" not in err
    raw = tmp_path / "data" / "offline_raw" / "0"
    assert f"wrote {raw}" in out
    recording = assert_raw_log_holds(raw, messages)
    assert recording.clean_stop and recording.notes == []
    # The logger's manifest for the selection the bag fits: PSM1 and ECM, side camera compressed.
    manifest = json.loads((raw / "meta" / "streams.json").read_text())
    ids = [entry["id"] for entry in manifest["streams"]]
    assert ids[:3] == ["left", "right", "side"]
    assert "PSM1/jaw/measured_js" in ids and "ECM/measured_js" in ids and "PSM1/contact" in ids
    assert not any(i.startswith("PSM2") for i in ids)
    side = next(entry for entry in manifest["streams"] if entry["id"] == "side")
    assert (side["image_transport"], side["file"], side["topic"]) == ("compressed", "side1.mjpeg",
                                                                       "/side/image_raw/compressed")
    # Required streams the bag lacks (e.g. local/measured_cp) are said, one line each.
    assert "topic /PSM1/local/measured_cp (required stream PSM1/local/measured_cp) is not in the bag(s)" in err
    for name in ("start_times.json", "end_times.json", "config.json", "meta_data.json", "recording_report.json",
                 "left_dropped.json"):
        assert (raw / "meta" / name).is_file(), name
    meta = json.loads((raw / "meta" / "meta_data.json").read_text())
    assert (meta["user_id"], meta["case_type"], meta["recorder"]) == ("4", "Digital Simulation",
                                                                       "surgsync bag_to_raw")
    report = json.loads((raw / "meta" / "recording_report.json").read_text())
    assert report["cameras"]["left"]["frames_written"] == len(camera_stamps())
    assert report["cameras"]["side1"]["width"] == WIDTH
    assert report["topics"]["PSM1/measured_js"]["samples"] == len(kin_stamps())
    # Calibration from camera_info: the right camera's stereo extrinsics from its projection.
    from surgsync.clip.calibration import read_camera_yaml
    right = read_camera_yaml(raw / "camera_calibration" / "right.yaml")
    np.testing.assert_allclose(right.T_stereo, [-0.005, 0, 0])
    assert (raw / "camera_info" / "stereo_calib_params.json").is_file()
    assert sorted(p.name for p in (raw / "hand_eye_calibration").iterdir()) == sorted(
        p.name for p in (REPO_ROOT / "config" / "hand_eye").glob("*.json"))
    # detached_match.py turns it into a valid clip whose kinematics are the bag's, interpolated.
    result = run_match(raw, tmp_path / "data", MatchOptions(workers=1), log=lambda line: None)
    assert errors(validate_clip(result.clip_dir)) == []
    assert result.frames >= len(camera_stamps()) - 3
    for index in range(result.frames):
        time_syn = json.loads((result.clip_dir / "time_syn" / f"{index}.json").read_text())
        t_ns = time_syn["image_left_stamp"]["sec"] * 1_000_000_000 + time_syn["image_left_stamp"]["nsec"]
        record = json.loads((result.clip_dir / "kinematic" / "PSM1" / f"{index}.json").read_text())[0]
        np.testing.assert_allclose(record["arm"]["measured_data"]["measured_js"]["position"],
                                   [joint_value("PSM1", j, t_ns) for j in range(6)], atol=1e-9)
        np.testing.assert_allclose(record["arm"]["setpoint_data"]["setpoint_cp"]["position"], position(t_ns),
                                   atol=1e-9)


def test_split_bags_are_merged_in_time_order(tmp_path, capsys, messages):
    middle = messages[len(messages) // 2][0]
    first = write_bag(tmp_path / "session_0.bag", [m for m in messages if m[0] < middle])
    second = write_bag(tmp_path / "session_1.bag", [m for m in messages if m[0] >= middle])
    rc, _, err = convert(capsys, second, first, "--out", tmp_path / "data")  # order given does not matter
    assert rc == 0, err
    recording = assert_raw_log_holds(raw_dirs(tmp_path / "data")[0], messages)
    assert recording.clean_stop


def test_missing_topics_are_named_and_the_rest_converted(tmp_path, capsys):
    messages = bag_messages(arms=("PSM1",), info=False)
    bag = write_bag(tmp_path / "no_ecm.bag", messages)
    rc, _, err = convert(capsys, bag, "--out", tmp_path / "data", "--arms", "PSM1 ECM")
    assert rc == 0, err
    assert "Traceback" not in err
    assert "topic /ECM/measured_js (required stream ECM/measured_js) is not in the bag(s)" in err
    assert "no /endoscope/left/camera_info in the bag(s)" in err
    raw = raw_dirs(tmp_path / "data")[0]
    recording = RawRecording.open(raw)
    assert "ECM/measured_js" in recording.empty_streams
    assert {s.topic for s in recording.kinematics} >= {"/PSM1/measured_js", "/PSM1/measured_cp"}


def test_no_left_camera_is_one_line_and_writes_nothing(tmp_path, capsys):
    bag = write_bag(tmp_path / "no_left.bag", bag_messages(left=False))
    rc, _, err = convert(capsys, bag, "--out", tmp_path / "data")
    assert rc == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "no left camera" in lines[0] and "/endoscope/left/image_raw" in lines[0]
    assert raw_dirs(tmp_path / "data") == []


def test_active_bag_is_reindexed_in_a_copy(tmp_path, capsys, messages):
    active = write_bag(tmp_path / "session.bag.active", messages, close=False)
    before = active.read_bytes()
    rc, out, err = convert(capsys, active, "--out", tmp_path / "data")
    assert rc == 0, err
    assert "Traceback" not in err
    assert f"{active}: unindexed (rosbag record did not close it): reindexed a temporary copy" in err
    assert active.read_bytes() == before  # the user's file is never changed
    raw = raw_dirs(tmp_path / "data")[0]
    assert "cut" in out
    recording = assert_raw_log_holds(raw, messages, cut=True)  # every chunk on disk, exactly
    assert not recording.clean_stop  # no end_times.json: detached_match says it was cut
    result = run_match(raw, tmp_path / "data", MatchOptions(workers=1), log=lambda line: None)
    assert errors(validate_clip(result.clip_dir)) == []


def test_truncated_bag_keeps_what_was_read(tmp_path, capsys, messages):
    whole = write_bag(tmp_path / "whole.bag", messages)
    data = whole.read_bytes()
    cut = tmp_path / "cut.bag"
    cut.write_bytes(data[:int(len(data) * 0.6)])
    rc, _, err = convert(capsys, cut, "--out", tmp_path / "data")
    assert rc == 0, err
    assert "Traceback" not in err
    assert f"{cut}: not indexed or cut short (truncated): reindexed a temporary copy" in err
    raw = raw_dirs(tmp_path / "data")[0]
    recording = assert_raw_log_holds(raw, messages, cut=True)
    assert not recording.clean_stop
    recovered = len(recording.cameras["left"].timetable)
    assert 0.2 * len(camera_stamps()) < recovered < len(camera_stamps())  # a real prefix, not all


@pytest.mark.parametrize("case", ["missing_file", "no_bag", "not_a_bag"])
def test_no_bag_is_one_line(tmp_path, capsys, case):
    args = {"missing_file": [tmp_path / "nope.bag"], "no_bag": [],
            "not_a_bag": [tmp_path / "notes.bag"]}[case]
    (tmp_path / "notes.bag").write_text("not a bag\n")
    rc, _, err = convert(capsys, *args, "--out", tmp_path / "data")
    assert rc == 1
    assert "Traceback" not in err
    line = err.strip().splitlines()[-1]
    expected = {"missing_file": "nope.bag: no such bag file", "no_bag": "no bag given",
                "not_a_bag": "none of the bags could be read"}[case]
    assert expected in line, err
    assert raw_dirs(tmp_path / "data") == []


def test_node_runs_as_a_script(tmp_path, messages):
    bag = write_bag(tmp_path / "session.bag", messages[:len(messages) // 4])
    env = dict(os.environ, PYTHONPATH=f"{REPO_ROOT / 'src'}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    done = subprocess.run([sys.executable, str(REPO_ROOT / "nodes" / "bag_to_raw.py"), str(bag), "--out",
                           str(tmp_path / "data")], capture_output=True, text=True, timeout=120, env=env)
    assert done.returncode == 0, done.stderr
    assert "wrote" in done.stdout
    assert os.access(REPO_ROOT / "nodes" / "bag_to_raw.py", os.X_OK)


def test_messages_that_cannot_be_samples_are_counted_not_fatal(tmp_path, capsys, messages):
    bad = list(messages)
    png = CompressedImage(format="png", data=b"\x89PNG\r\n\x1a\n")
    png.header.stamp = _time(T0_NS + 500_000_000)
    wrong = JointState(position=[1.0])  # a joint state on a pose topic
    wrong.header.stamp = _time(T0_NS + 500_000_000)
    bad += [(T0_NS + 500_000_001, "/side/image_raw/compressed", png), (T0_NS + 500_000_001, "/PSM1/measured_cp", wrong)]
    bad.sort(key=lambda item: item[0])
    bag = write_bag(tmp_path / "bad.bag", bad)
    rc, _, err = convert(capsys, bag, "--out", tmp_path / "data")
    assert rc == 0, err
    assert "side: 1 message(s) not converted: PNG-compressed image" in err
    assert "PSM1/measured_cp: 1 message(s) not converted: " in err
    raw = raw_dirs(tmp_path / "data")[0]
    assert_raw_log_holds(raw, messages)  # everything else, exactly
    assert json.loads((raw / "meta" / "side1_dropped.json").read_text()) == [
        {"timestamp_ns": T0_NS + 500_000_000, "reason": "rejected"}]
    report = json.loads((raw / "meta" / "recording_report.json").read_text())
    assert report["topics"]["PSM1/measured_cp"]["messages_rejected"] == 1
