#!/usr/bin/env python3
"""Checks of synced_publish.test: the online recorder's live packets (~synced) are the clip's.

The script subscribes twice to /online_recorder/synced (a subscriber that keeps every packet, and
one that sleeps 1 s in its callback), then starts online_recorder for RECORD_S seconds. Every
packet kept must equal the clip frame with the same left stamp (every stamp; joint values; the
left image's pixels), every clip frame must have been published, and the slow subscriber must
not have cost the clip a frame (no writer queue overflow, every admitted packet written).
"""
import argparse
import json
import os
import pathlib
import resource
import shutil
import subprocess
import sys
import threading
import time
import unittest

import numpy as np
import rospy
import rostest

from surgsync.clip import RawClip, errors, validate_clip
from surgsync.msg import SyncedFrame
from reliability_common import executable

ARGS = None
RECORD_S = 6.0
TOPIC = "/online_recorder/synced"
FIELD_OF = {"measured_js": "measured_js", "setpoint_js": "setpoint_js", "measured_cp": "measured_cp",
            "setpoint_cp": "setpoint_cp", "local/measured_cp": "local_measured_cp", "measured_cv": "measured_cv",
            "jaw/measured_js": "jaw_measured_js", "jaw/setpoint_js": "jaw_setpoint_js"}


SLOW_CONSUMER = """
import pathlib, sys, time
import rospy
from surgsync.msg import SyncedFrame
rospy.init_node("slow_consumer", anonymous=True)
out = pathlib.Path(sys.argv[2])
def on_frame(frame):
    with out.open("a") as f:
        f.write(f"{frame.frame_index}\\n")
    time.sleep(1.0)
rospy.Subscriber(sys.argv[1], SyncedFrame, on_frame, queue_size=1, buff_size=1 << 26)
out.write_text("")
rospy.spin()
"""


def wait_until(condition, timeout_s, what):
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout_s:.0f} s waiting for {what}")
        time.sleep(0.05)


class Recording:
    @classmethod
    def run(cls):
        rospy.init_node("synced_publish_checks")
        cls.root = pathlib.Path(ARGS.data_root)
        shutil.rmtree(cls.root, ignore_errors=True)
        cls.kept, cls.slow = [], []
        lock = threading.Lock()

        def keep(frame):
            with lock:
                cls.kept.append(frame)

        rospy.Subscriber(TOPIC, SyncedFrame, keep, queue_size=1000, buff_size=1 << 26)
        # The slow consumer is a process of its own: rospy serves two subscribers of one topic in
        # one thread, so a sleeping callback here would also stall `keep`.
        slow_log = cls.root.parent / f"{cls.root.name}_slow.txt"
        slow_log.unlink(missing_ok=True)
        slow = subprocess.Popen([sys.executable, "-c", SLOW_CONSUMER, TOPIC, str(slow_log)])
        wait_until(lambda: slow_log.exists(), 30, "the slow consumer to subscribe")
        log = open(cls.root.parent / f"{cls.root.name}_recorder.log", "w")
        recorder = subprocess.Popen(
            [executable("online_recorder"), "__name:=online_recorder", f"_data_root:={cls.root}",
             "_side_camera:=true", f"_duration:={RECORD_S}", "_publish_synced:=true", "_writer_threads:=2",
             "_arrival_wait_ms:=1500", "_buffer_span:=3.0", "_realtime_priority:=10"], stdout=log,
            stderr=subprocess.STDOUT)
        cls.rc = recorder.wait(timeout=RECORD_S + 60)
        slow.terminate()
        slow.wait(timeout=10)
        cls.slow = [line for line in slow_log.read_text().splitlines() if line]
        clips = sorted((cls.root / "online").iterdir())
        cls.clip = RawClip(clips[-1])
        cls.report = json.loads((clips[-1] / "recording_report.json").read_text())
        wait_until(lambda: len(cls.kept) >= cls.report["synced"]["published"], 10, "the last packets")
        # write false: the same matching, published only, nothing on disk.
        cls.live_root = cls.root.parent / f"{cls.root.name}_live"
        shutil.rmtree(cls.live_root, ignore_errors=True)
        kept_before = len(cls.kept)
        cls.recorded = list(cls.kept)  # the packets of the recording with a clip
        live = subprocess.run(
            [executable("online_recorder"), "__name:=online_recorder", f"_data_root:={cls.live_root}",
             "_side_camera:=true", "_duration:=3", "_write:=false", "_arrival_wait_ms:=1500", "_buffer_span:=3.0"],
            capture_output=True, text=True, timeout=60)
        cls.live_rc, cls.live_output = live.returncode, live.stdout + live.stderr
        cls.live_received = len(cls.kept) - kept_before


def stamp_ns(stamp):
    return stamp.secs * 1_000_000_000 + stamp.nsecs


class SyncedPublishChecks(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        Recording.run()
        cls.r = Recording
        cls.by_left = {}
        for index in cls.r.clip.indices:
            cls.by_left[cls.r.clip.time_syn(index)["images"]["left"]] = index

    def test_recorder_exits_with_a_valid_clip(self):
        self.assertEqual(self.r.rc, 0)
        self.assertEqual(errors(validate_clip(self.r.clip.path)), [])
        self.assertGreater(len(self.r.clip), 60)

    def test_every_clip_frame_was_published_and_kept(self):
        synced = self.r.report["synced"]
        self.assertEqual(synced["dropped_queue_full"], 0, synced)
        self.assertEqual(synced["published"], self.r.report["packets_admitted"], synced)
        kept_left = {stamp_ns(f.header.stamp) for f in self.r.recorded}
        self.assertEqual(set(self.by_left) - kept_left, set(), "clip frames never received live")
        self.assertGreater(synced["latency_ms"]["count"], 0)
        for part in ("decision_ms", "handoff_ms", "publish_ms"):  # the latency's parts, per packet
            self.assertEqual(synced[part]["count"], synced["latency_ms"]["count"], part)
            self.assertGreaterEqual(synced[part]["median_ms"], 0.0, part)

    def test_publisher_thread_got_the_realtime_priority_where_permitted(self):
        # realtime_priority 10 (set above; the default is 0): root always may; others only with RLIMIT_RTPRIO.
        granted = os.geteuid() == 0 or resource.getrlimit(resource.RLIMIT_RTPRIO)[0] >= 10
        self.assertEqual(self.r.report["synced"]["realtime_priority"], 10 if granted else 0)

    def test_each_packet_equals_its_clip_frame(self):
        checked = 0
        for frame in self.r.recorded:
            left_ns = stamp_ns(frame.header.stamp)
            index = self.by_left.get(left_ns)
            self.assertIsNotNone(index, f"published packet {frame.frame_index} is not in the clip")
            time_syn = self.r.clip.time_syn(index)
            stamps = dict(zip(frame.stream_ids, frame.offsets_ms))
            for camera, stamp in time_syn["images"].items():
                self.assertAlmostEqual(stamps[camera], (stamp - left_ns) / 1e6, places=6)
            for arm in frame.arms:
                for suffix, field in FIELD_OF.items():
                    message = getattr(arm, field)
                    clip_stamp = time_syn["kinematics"].get(arm.arm, {}).get(field)
                    if clip_stamp is None:
                        self.assertEqual(stamp_ns(message.header.stamp), 0, f"{arm.arm}/{suffix}")
                        continue
                    self.assertEqual(stamp_ns(message.header.stamp), clip_stamp, f"{arm.arm}/{suffix}")
                js = self.r.clip.kinematics(arm.arm, index)["arm"]["measured_data"]["measured_js"]["position"]
                np.testing.assert_array_equal(np.asarray(arm.measured_js.position), np.asarray(js))
            left = next(image for image in frame.images if image.camera == "left")
            pixels = np.frombuffer(left.image.data, np.uint8).reshape(left.image.height, left.image.width, 3)
            np.testing.assert_array_equal(pixels, self.r.clip.read_image("left", index))
            checked += 1
        self.assertGreater(checked, 60)

    def test_write_false_publishes_and_leaves_no_clip(self):
        self.assertEqual(self.r.live_rc, 0, self.r.live_output[-2000:])
        self.assertFalse((self.r.live_root / "online").exists(), "write:=false left a clip folder")
        self.assertGreater(self.r.live_received, 40)
        self.assertIn("matching and publishing only", self.r.live_output)

    def test_a_slow_subscriber_costs_the_clip_nothing(self):
        self.assertLess(len(self.r.slow), RECORD_S + 3)  # it really was slow
        self.assertEqual(self.r.report["drops"]["queue_overflow"], 0)
        self.assertEqual(self.r.report["packets_written"], self.r.report["packets_admitted"])


def main():
    global ARGS
    parser = argparse.ArgumentParser()
    parser.add_argument("--data-root", required=True)
    ARGS, _ = parser.parse_known_args(rospy.myargv(sys.argv)[1:])
    rostest.rosrun("surgsync", "synced_publish", SyncedPublishChecks, sys.argv)


if __name__ == "__main__":
    main()
