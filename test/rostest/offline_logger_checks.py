#!/usr/bin/env python3
"""Checks of offline_logger.test: raw_logger on the simulator, then detached_match.py.

Clean run: frames written per camera = frames published in the recorded span, kinematic samples
recorded = published, binary logs parse; the matched clip is valid, every PNG's time code equals
the true capture time of the frame its stamp names, and interpolated kinematics agree with the
analytic trajectory within 0.1 mm / 0.1 deg. Killed run (SIGKILL): detached_match recovers every
sample up to the last flush and says what was cut.
"""
import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import tempfile
import time
import unittest

import cv2
import numpy as np
import rospy
import rostest
from catkin.find_in_workspaces import find_in_workspaces
from sensor_msgs.msg import Image
from std_srvs.srv import Trigger

from surgsync.rawlog import reader as rawlog
from surgsync.clip import errors, validate_clip
from surgsync.rawlog.recording import RawRecording
from surgsync.sim import arm_state, decode_capture_time_ns
from surgsync.sim.publish_log import read_publish_log

REPO = pathlib.Path(__file__).resolve().parents[2]
CAMERA_TOPICS = {"left": "/endoscope/left/image_raw", "right": "/endoscope/right/image_raw",
                 "side": "/side/image_raw"}
TIME_SYN_KEYS = {"left": "image_left_stamp", "right": "image_right_stamp", "side": "side_image_1_stamp"}
CLIP_FOLDERS = {"left": "image/left", "right": "image/right", "side": "image/side1"}
MAX_POSITION_ERROR_M = 1e-4  # 0.1 mm
MAX_ANGLE_ERROR_RAD = math.radians(0.1)
FLUSH_BOUND_S = 1.0  # generous: the logger flushes every 100 ms; this only catches "never flushed"


def stamp_ns(stamp):
    return stamp["sec"] * 1_000_000_000 + stamp["nsec"]


def logger_binary():
    found = find_in_workspaces(["libexec"], "surgsync", "raw_logger", first_matching_workspace_only=True)
    if not found:
        raise AssertionError("raw_logger executable not found in the workspace (build it first)")
    return found[0]


def start_logger(name, data_root, *extra):
    args = [logger_binary(), f"__name:={name}", f"_data_root:={data_root}", "_side_camera:=true",
            "_queue_size:=60", "_status_period:=0", *extra]
    log = open(pathlib.Path(data_root) / f"{name}.log", "w")
    return subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT)


def newest_raw_dir(data_root):
    dirs = sorted((p for p in (pathlib.Path(data_root) / "offline_raw").iterdir() if p.name.isdigit()),
                  key=lambda p: int(p.name))
    return dirs[-1]


def wait_for_frames(data_root, count, timeout_s=60):
    """Until the (only) raw log under data_root has `count` left frames in its timetable."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        time.sleep(0.25)
        tables = list((pathlib.Path(data_root) / "offline_raw").glob("*/meta/left_timetable.json"))
        if tables and tables[0].read_text().count("\n") >= count:
            return
    raise AssertionError(f"the logger under {data_root} did not write {count} left frames in {timeout_s} s")


def run_match(raw_dir, data_root, *extra):
    return subprocess.run([sys.executable, str(REPO / "nodes" / "detached_match.py"), str(raw_dir), "--out",
                           str(data_root), "--no-progress", *extra], capture_output=True, text=True, timeout=240)


def assert_frames_written_equal_published(test, raw, report, cam_published, min_frames):
    """Every camera of the raw log at `raw`: each frame published in the recorded span was
    received and written (timetable = publish log stamps), none dropped; at least min_frames."""
    for name, stem in (("left", "left"), ("right", "right"), ("side", "side1")):
        camera = report["cameras"][stem]
        table = rawlog.read_timetable(raw / "meta" / f"{stem}_timetable.json")
        test.assertTrue(table.finalized)
        test.assertEqual(len(table), camera["frames_written"])
        test.assertEqual(camera["frames_dropped"], 0, camera)
        test.assertEqual(camera["frames_written"], camera["frames_received"])
        published = cam_published.topic_records(CAMERA_TOPICS[name])["stamp_ns"]
        in_span = published[(published >= table.stamps_ns[0]) & (published <= table.stamps_ns[-1])]
        np.testing.assert_array_equal(np.sort(in_span), table.stamps_ns, err_msg=stem)
        test.assertGreater(len(table), min_frames, f"{stem}: the logger recorded almost nothing")


def assert_frames_show_true_capture_time(test, clip, cam_published, min_frames):
    """Every image of the matched clip at `clip` shows (time code) the true capture time of the
    frame its time_syn stamp names in camera_sim's publish log."""
    true_capture = {name: dict(zip(cam_published.topic_records(topic)["stamp_ns"].tolist(),
                                   cam_published.topic_records(topic)["sample_ns"].tolist()))
                    for name, topic in CAMERA_TOPICS.items()}
    frames = sorted(int(p.stem) for p in (clip / "time_syn").glob("*.json"))
    test.assertGreater(len(frames), min_frames)
    for index in frames:
        time_syn = json.loads((clip / "time_syn" / f"{index}.json").read_text())
        for name, key in TIME_SYN_KEYS.items():
            if key not in time_syn:
                continue
            image = cv2.imread(str(clip / CLIP_FOLDERS[name] / f"{index}.png"))
            test.assertEqual(decode_capture_time_ns(image), true_capture[name][stamp_ns(time_syn[key])],
                             f"frame {index} {name}")


def quaternion_angle_rad(a, b):
    dot = abs(float(np.dot(a, b)) / (np.linalg.norm(a) * np.linalg.norm(b)))
    return 2.0 * math.acos(min(1.0, dot))


class OfflineLoggerTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("offline_logger_checks")
        cls.kin_publish_log = rospy.get_param("~kin_publish_log")
        cls.camera_publish_log = rospy.get_param("~camera_publish_log")
        record_s = rospy.get_param("~record_s")
        for topic in CAMERA_TOPICS.values():  # the simulator is up before the logger starts
            rospy.wait_for_message(topic, Image, timeout=60)
        cls.work = pathlib.Path(tempfile.mkdtemp(prefix="surgsync_offline_rostest_"))
        logger = start_logger("raw_logger_clean", cls.work, f"_duration:={record_s}",
                              f"_hand_eye_dir:={REPO / 'config' / 'hand_eye'}", "_user_id:=5",
                              "_case_type:=Digital Simulation")
        cls.logger_rc = logger.wait(timeout=record_s + 60)
        cls.raw = newest_raw_dir(cls.work)
        cls.report = json.loads((cls.raw / "meta" / "recording_report.json").read_text())
        time.sleep(1.5)  # the simulator flushes its publish logs once a second
        cls.kin_published = read_publish_log(cls.kin_publish_log)
        cls.cam_published = read_publish_log(cls.camera_publish_log)
        cls.match = run_match(cls.raw, cls.work)
        cls.clip = cls.work / "offline_data" / "0"

    def test_logger_exits_cleanly_with_report(self):
        self.assertEqual(self.logger_rc, 0, (self.work / "raw_logger_clean.log").read_text())
        self.assertTrue(self.report["stop_reason"].startswith("duration"), self.report["stop_reason"])
        for name in ("start_times.json", "end_times.json", "config.json", "meta_data.json", "streams.json"):
            self.assertTrue((self.raw / "meta" / name).is_file(), name)
        for name in ("left.yaml", "right.yaml", "side.yaml"):
            self.assertTrue((self.raw / "camera_info" / name).is_file(), name)

    def test_meta_data_and_hand_eye_files_reach_the_clip(self):
        hand_eye = sorted(p.name for p in (REPO / "config" / "hand_eye").glob("*.json"))
        self.assertTrue(hand_eye)
        self.assertEqual(sorted(p.name for p in (self.raw / "hand_eye_calibration").iterdir()), hand_eye)
        self.assertEqual(sorted(p.name for p in (self.clip / "hand_eye_calibration").iterdir()), hand_eye)
        meta = json.loads((self.clip / "meta_data.json").read_text())
        self.assertEqual((meta["user_id"], meta["case_type"]), ("5", "Digital Simulation"))

    def test_stop_service_finalizes_the_log(self):
        data_root = self.work / "service"
        data_root.mkdir()
        logger = start_logger("raw_logger_service", data_root)
        wait_for_frames(data_root, 30)
        rospy.wait_for_service("/raw_logger_service/stop", timeout=30)
        response = rospy.ServiceProxy("/raw_logger_service/stop", Trigger)()
        self.assertTrue(response.success, response.message)
        self.assertEqual(logger.wait(timeout=60), 0)
        raw = newest_raw_dir(data_root)
        report = json.loads((raw / "meta" / "recording_report.json").read_text())
        self.assertIn("stop", report["stop_reason"])
        self.assertTrue((raw / "meta" / "end_times.json").is_file())
        self.assertTrue(rawlog.read_timetable(raw / "meta" / "left_timetable.json").finalized)

    def test_frames_written_equal_frames_published(self):
        assert_frames_written_equal_published(self, self.raw, self.report, self.cam_published, min_frames=50)

    def test_kinematic_samples_recorded_equal_published(self):
        recording = RawRecording.open(self.raw)
        self.assertEqual(recording.notes, [])
        self.assertGreaterEqual(len(recording.kinematics), 20)
        for stream in recording.kinematics:
            self.assertEqual(stream.log.truncated_bytes, 0)
            self.assertEqual(self.report["topics"][stream.id]["samples"], len(stream.log))
            published = self.kin_published.topic_records(stream.topic)["stamp_ns"]
            first, last = stream.stamps_ns[0], stream.stamps_ns[-1]
            in_span = published[(published >= first) & (published <= last)]
            np.testing.assert_array_equal(np.sort(in_span), stream.stamps_ns, err_msg=stream.id)
        self.assertEqual(sorted(recording.contacts), ["PSM1", "PSM2"])

    def test_matched_clip_is_valid(self):
        self.assertEqual(self.match.returncode, 0, self.match.stdout + self.match.stderr)
        self.assertEqual(errors(validate_clip(self.clip)), [])

    def test_every_frame_shows_its_true_capture_time(self):
        assert_frames_show_true_capture_time(self, self.clip, self.cam_published, min_frames=50)

    def test_interpolated_kinematics_match_the_trajectory(self):
        worst_position_m, worst_angle_rad = 0.0, 0.0
        frames = sorted(int(p.stem) for p in (self.clip / "time_syn").glob("*.json"))
        for index in frames:
            t_ns = stamp_ns(json.loads((self.clip / "time_syn" / f"{index}.json").read_text())["image_left_stamp"])
            for arm in ("PSM1", "PSM2", "ECM"):
                record = json.loads((self.clip / "kinematic" / arm / f"{index}.json").read_text())[0]
                measured = record["arm"]["measured_data"]
                truth = arm_state(arm, t_ns)
                joint_error = np.abs(np.array(measured["measured_js"]["position"]) - np.array(truth.position))
                worst_position_m = max(worst_position_m, float(joint_error.max()))  # rad or m: 1e-4 is < 0.1 deg
                position_error = np.linalg.norm(np.array(measured["measured_cp"]["position"]) -
                                                np.array(truth.position_m))
                worst_position_m = max(worst_position_m, float(position_error))
                worst_angle_rad = max(worst_angle_rad, quaternion_angle_rad(
                    np.array(measured["measured_cp"]["orientation"]), np.array(truth.orientation_xyzw)))
                if "jaw" in record:
                    jaw_error = abs(record["jaw"]["measured_data"]["position"][0] - truth.jaw_position_rad)
                    worst_angle_rad = max(worst_angle_rad, jaw_error)
        self.assertLess(worst_position_m, MAX_POSITION_ERROR_M)
        self.assertLess(worst_angle_rad, MAX_ANGLE_ERROR_RAD)
        print(f"offline_logger: worst interpolation error {worst_position_m * 1e3:.6f} mm / "
              f"{math.degrees(worst_angle_rad):.6f} deg over {len(frames)} frames")

    def test_sigkill_recovers_everything_up_to_the_last_flush(self):
        data_root = self.work / "killed"
        data_root.mkdir()
        logger = start_logger("raw_logger_killed", data_root)
        wait_for_frames(data_root, 120)
        os.kill(logger.pid, signal.SIGKILL)
        killed_ns = time.time_ns()
        logger.wait(timeout=10)
        raw = newest_raw_dir(data_root)
        self.assertFalse((raw / "meta" / "end_times.json").exists())
        time.sleep(1.5)
        kin_published = read_publish_log(self.kin_publish_log)
        recording = RawRecording.open(raw)
        self.assertGreaterEqual(len(recording.kinematics), 20)
        for stream in recording.kinematics:
            published = kin_published.topic_records(stream.topic)["stamp_ns"]
            in_span = published[(published >= stream.stamps_ns[0]) & (published <= stream.stamps_ns[-1])]
            np.testing.assert_array_equal(np.sort(in_span), stream.stamps_ns, err_msg=stream.id)
            lag_s = (killed_ns - int(stream.log.receive_ns[-1])) / 1e9
            self.assertLess(lag_s, FLUSH_BOUND_S, f"{stream.id}: last record on disk {lag_s:.3f} s before the kill")
        match = run_match(raw, data_root)
        output = match.stdout + match.stderr
        self.assertEqual(match.returncode, 0, output)
        self.assertIn("did not stop cleanly", output)
        self.assertNotIn("Traceback", output)
        clip = data_root / "offline_data" / "0"
        self.assertEqual(errors(validate_clip(clip)), [])
        report = json.loads((clip / "match_report.json").read_text())
        self.assertFalse(report["clean_stop"])
        self.assertTrue(report["cut"])
        left = recording.cameras["left"]
        self.assertGreaterEqual(len(left.timetable), 120)
        print("offline_logger: after SIGKILL: " + "; ".join(report["cut"]))


if __name__ == "__main__":
    rostest.rosrun("surgsync", "offline_logger", OfflineLoggerTest)
