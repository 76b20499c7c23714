#!/usr/bin/env python3
"""Checks of bag_import.test: `rosbag record --split` of the simulator, bag_to_raw.py, then
detached_match.py.

The raw log holds exactly the bags' frames and samples (timetable stamps = the bags' header stamps,
record times = receive times); every camera stamp is one camera_sim published; the matched clip is
valid, every PNG's time code is the true capture time of the frame its stamp names, and the
interpolated kinematics (measured_cp arriving as TransformStamped) agree with the simulator's
analytic trajectory within 0.1 mm / 0.1 deg.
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
import rosbag
import rospy
import rostest
from sensor_msgs.msg import Image

from surgsync.bagimport.streams import Selection, recorded_topics, stream_table
from surgsync.clip import errors, validate_clip
from surgsync.detached_match import DEFAULT_KINEMATIC_MAX_GAP_MS
from surgsync.rawlog.recording import RawRecording
from surgsync.sim import arm_state, decode_capture_time_ns
from surgsync.sim.publish_log import read_publish_log

REPO = pathlib.Path(__file__).resolve().parents[2]
ARMS = ("PSM1", "PSM2", "ECM")
CLIP_FOLDERS = {"left": "image/left", "right": "image/right", "side": "image/side1"}
TIME_SYN_KEYS = {"left": "image_left_stamp", "right": "image_right_stamp", "side": "side_image_1_stamp"}
MAX_POSITION_ERROR_M = 1e-4  # 0.1 mm
MAX_ANGLE_ERROR_RAD = math.radians(0.1)
# Deadlines: at least 3x what a loaded 2-core machine needs.
RECORD_START_TIMEOUT_S = 60
STOP_TIMEOUT_S = 60
CONVERT_TIMEOUT_S = 240
MATCH_TIMEOUT_S = 240
PUBLISH_LOG_TIMEOUT_S = 30


def stamp_ns(stamp):
    return stamp["sec"] * 1_000_000_000 + stamp["nsec"]


def wait_until(condition, timeout_s, what, process=None):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return
        if process is not None and process.poll() is not None:
            raise AssertionError(f"{what}: the process exited with {process.returncode} first")
        time.sleep(0.1)
    raise AssertionError(f"{what}: not within {timeout_s} s")


def quaternion_angle_rad(a, b):
    dot = abs(float(np.dot(a, b)) / (np.linalg.norm(a) * np.linalg.norm(b)))
    return 2.0 * math.acos(min(1.0, dot))


def bag_stamps(bags, topic):
    """(header stamps, record times) of one topic over every bag, in record-time order."""
    items = []
    for path in bags:
        with rosbag.Bag(str(path)) as bag:
            items += [(t.to_nsec(), msg.header.stamp.to_nsec()) for _, msg, t in bag.read_messages(topics=[topic])]
    items.sort()
    return np.array([s for _, s in items], dtype=np.int64), np.array([r for r, _ in items], dtype=np.int64)


class BagImportTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("bag_import_checks")
        cls.camera_publish_log = rospy.get_param("~camera_publish_log")
        record_s = float(rospy.get_param("~record_s"))
        split_s = int(rospy.get_param("~split_s"))
        # The topics the raw logger would record, from the one stream table.
        cls.manifest = stream_table(Selection(arms=ARMS, side_camera=True, contact_arms=("PSM1", "PSM2")))
        topics = recorded_topics(cls.manifest)
        for entry in cls.manifest["streams"]:
            if entry["kind"] == "image":
                rospy.wait_for_message(entry["topic"], Image, timeout=60)  # the simulator is up
        cls.work = pathlib.Path(tempfile.mkdtemp(prefix="surgsync_bag_import_rostest_"))
        log = open(cls.work / "rosbag_record.log", "w")
        recorder = subprocess.Popen(["rosbag", "record", "--split", f"--duration={split_s}", "-O",
                                     str(cls.work / "session"), *topics, "__name:=bag_import_record"],
                                    stdout=log, stderr=subprocess.STDOUT)
        pieces = math.ceil(record_s / split_s)  # split bags wanted: the last one is cut by SIGINT
        wait_until(lambda: (cls.work / f"session_{pieces}.bag.active").exists(),
                   RECORD_START_TIMEOUT_S + record_s * 3, f"rosbag record reaching split {pieces}", recorder)
        recorder.send_signal(signal.SIGINT)  # rosbag closes (indexes) its bag on SIGINT
        cls.record_rc = recorder.wait(timeout=STOP_TIMEOUT_S)
        cls.bags = sorted(cls.work.glob("session_*.bag"), key=lambda p: int(p.stem.split("_")[1]))
        cls.convert = subprocess.run([sys.executable, str(REPO / "nodes" / "bag_to_raw.py"), *map(str, cls.bags),
                                      "--out", str(cls.work), "--user-id", "3", "--case-type", "Digital Simulation"],
                                     capture_output=True, text=True, timeout=CONVERT_TIMEOUT_S)
        cls.raw = cls.work / "offline_raw" / "0"
        cls.match = subprocess.run([sys.executable, str(REPO / "nodes" / "detached_match.py"), str(cls.raw),
                                    "--out", str(cls.work), "--no-progress"],
                                   capture_output=True, text=True, timeout=MATCH_TIMEOUT_S)
        cls.clip = cls.work / "offline_data" / "0"

    def test_recorded_split_bags_and_converted_them(self):
        self.assertEqual(self.record_rc, 0, (self.work / "rosbag_record.log").read_text())
        self.assertGreaterEqual(len(self.bags), 3, [p.name for p in self.work.iterdir()])
        self.assertEqual(self.convert.returncode, 0, self.convert.stdout + self.convert.stderr)
        self.assertNotIn("Traceback", self.convert.stderr)
        self.assertIn("complete", self.convert.stdout)
        print("bag_import: " + self.convert.stdout.strip())

    def test_raw_log_holds_every_frame_and_sample_of_the_bags(self):
        recording = RawRecording.open(self.raw)
        self.assertTrue(recording.clean_stop)
        self.assertEqual(recording.notes, [])
        published = read_publish_log(self.camera_publish_log)
        for name, camera in recording.cameras.items():
            stamps, receive = bag_stamps(self.bags, camera.topic)
            np.testing.assert_array_equal(camera.timetable.stamps_ns, stamps, err_msg=name)
            np.testing.assert_array_equal(camera.timetable.receive_ns, receive, err_msg=name)
            self.assertTrue(np.isin(stamps, published.topic_records(camera.topic)["stamp_ns"]).all(), name)
        self.assertEqual(sorted(recording.cameras), ["left", "right", "side"])
        self.assertGreaterEqual(len(recording.kinematics), 20)
        for stream in recording.kinematics + list(recording.contacts.values()):
            stamps, receive = bag_stamps(self.bags, stream.topic)
            np.testing.assert_array_equal(stream.stamps_ns, stamps, err_msg=stream.id)
            np.testing.assert_array_equal(stream.log.receive_ns, receive, err_msg=stream.id)
        self.assertEqual(sorted(recording.contacts), ["PSM1", "PSM2"])
        for name in ("left.yaml", "right.yaml", "stereo_calib_params.json"):
            self.assertTrue((self.raw / "camera_calibration" / name).is_file(), name)

    def test_matched_clip_is_valid(self):
        self.assertEqual(self.match.returncode, 0, self.match.stdout + self.match.stderr)
        self.assertEqual(errors(validate_clip(self.clip)), [])
        meta = json.loads((self.clip / "meta_data.json").read_text())
        self.assertEqual((meta["user_id"], meta["case_type"]), ("3", "Digital Simulation"))

    def test_every_frame_shows_its_true_capture_time(self):
        # camera_sim flushes its publish log once a second: wait until it holds the clip's last frame.
        frames = sorted(int(p.stem) for p in (self.clip / "time_syn").glob("*.json"))
        self.assertGreater(len(frames), 60)
        last = json.loads((self.clip / "time_syn" / f"{frames[-1]}.json").read_text())
        topics = {e["id"]: e["topic"] for e in self.manifest["streams"] if e["kind"] == "image"}

        def holds_last_frame():
            log = read_publish_log(self.camera_publish_log)
            return all(stamp_ns(last[key]) in set(log.topic_records(topics[name])["stamp_ns"].tolist())
                       for name, key in TIME_SYN_KEYS.items() if key in last)

        wait_until(holds_last_frame, PUBLISH_LOG_TIMEOUT_S, "camera_sim's publish log holding the last frame")
        published = read_publish_log(self.camera_publish_log)
        true_capture = {name: dict(zip(published.topic_records(topic)["stamp_ns"].tolist(),
                                       published.topic_records(topic)["sample_ns"].tolist()))
                        for name, topic in topics.items()}
        for index in frames:
            time_syn = json.loads((self.clip / "time_syn" / f"{index}.json").read_text())
            for name, key in TIME_SYN_KEYS.items():
                if key not in time_syn:
                    continue
                image = cv2.imread(str(self.clip / CLIP_FOLDERS[name] / f"{index}.png"))
                self.assertEqual(decode_capture_time_ns(image), true_capture[name][stamp_ns(time_syn[key])],
                                 f"frame {index} {name}")

    def test_every_frame_has_the_true_kinematics(self):
        """Each frame's interpolated kinematics = the analytic trajectory. A topic may be absent from
        a frame only where the bags themselves have a gap wider than the matcher's limit around it
        (rosbag record loses messages on a loaded machine; the raw log equals the bags, see above)."""
        recording = RawRecording.open(self.raw)
        stamps = {stream.id: stream.stamps_ns for stream in recording.kinematics}
        max_gap_ns = int(DEFAULT_KINEMATIC_MAX_GAP_MS * 1e6)
        worst_position_m, worst_angle_rad = 0.0, 0.0
        absent = 0
        frames = sorted(int(p.stem) for p in (self.clip / "time_syn").glob("*.json"))
        self.assertGreater(len(frames), 60)

        def check_absent(stream_id, t_ns, index):
            nonlocal absent
            absent += 1
            st = stamps[stream_id]
            i = int(np.searchsorted(st, t_ns))
            gap_ns = st[i] - st[i - 1] if 0 < i < len(st) else max_gap_ns + 1
            self.assertGreater(gap_ns, max_gap_ns, f"frame {index}: {stream_id} absent though the bags have "
                                                   f"samples {gap_ns / 1e6:.1f} ms apart around it")

        for index in frames:
            t_ns = stamp_ns(json.loads((self.clip / "time_syn" / f"{index}.json").read_text())["image_left_stamp"])
            for arm in ARMS:
                record = json.loads((self.clip / "kinematic" / arm / f"{index}.json").read_text())[0]
                measured = record["arm"]["measured_data"]
                truth = arm_state(arm, t_ns)
                if "measured_js" in measured:
                    joint_error = np.abs(np.array(measured["measured_js"]["position"]) - np.array(truth.position))
                    worst_position_m = max(worst_position_m, float(joint_error.max()))  # rad or m: 1e-4 < 0.1 deg
                else:
                    check_absent(f"{arm}/measured_js", t_ns, index)
                if "measured_cp" in measured:
                    position_error = np.linalg.norm(np.array(measured["measured_cp"]["position"]) -
                                                    np.array(truth.position_m))
                    worst_position_m = max(worst_position_m, float(position_error))
                    worst_angle_rad = max(worst_angle_rad, quaternion_angle_rad(
                        np.array(measured["measured_cp"]["orientation"]), np.array(truth.orientation_xyzw)))
                else:
                    check_absent(f"{arm}/measured_cp", t_ns, index)
                if arm.startswith("PSM"):
                    if "measured_data" in record["jaw"]:
                        jaw_error = abs(record["jaw"]["measured_data"]["position"][0] - truth.jaw_position_rad)
                        worst_angle_rad = max(worst_angle_rad, jaw_error)
                    else:
                        check_absent(f"{arm}/jaw/measured_js", t_ns, index)
        self.assertLess(worst_position_m, MAX_POSITION_ERROR_M)
        self.assertLess(worst_angle_rad, MAX_ANGLE_ERROR_RAD)
        self.assertLess(absent, len(frames) * len(ARMS))  # most frames are checked, not skipped
        print(f"bag_import: worst kinematic error {worst_position_m * 1e3:.6f} mm / "
              f"{math.degrees(worst_angle_rad):.6f} deg over {len(frames)} frames; {absent} topic values "
              "absent where the bags have gaps")


if __name__ == "__main__":
    rostest.rosrun("surgsync", "bag_import", BagImportTest)
