#!/usr/bin/env python3
"""Checks of latency_record.test: calibrate with latency_probe.py, record with the file it wrote,
and measure the true synchronization error of both recorders' clips against the simulator's
ground truth (the time code of each written left image; dvrk_sim stamps samples at their time).
"""
import argparse
import json
import pathlib
import shutil
import subprocess
import sys
import unittest

import numpy as np
import rospy
import rostest

from checks_common import finish, start_node
from reliability_common import REPO, executable
from surgsync import sync_report
from surgsync.clip import errors, validate_clip

ARGS = None
RECORD_S = 5.0
MAX_MEAN_ERROR_MS = 1.0


def newest_clip(folder: pathlib.Path) -> pathlib.Path:
    return max(folder.iterdir(), key=lambda p: int(p.name))


def kinematic_truth_errors_ms(clip: pathlib.Path):
    """Per frame and kinematic topic: sample stamp - the left image's true capture time, in ms."""
    stamps = sync_report.read_clip_stamps(clip)
    values = [error_ns / 1e6 for topic, pairs in stamps.truth_error_ns.items() if not topic.startswith("image_")
              for _, error_ns in pairs]
    return np.asarray(values)


class LatencyRecordChecks(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("latency_record_checks")
        work = pathlib.Path(ARGS.work)
        shutil.rmtree(work, ignore_errors=True)
        work.mkdir(parents=True)
        cls.latency_file = work / "camera_latency.json"
        probe = start_node("latency_probe.py", "probe", "--no-display", "--duration-s", "3", "--settle-s", "0.5",
                           "--out", str(cls.latency_file))
        cls.probe_rc, cls.probe_output = finish(probe, timeout_s=30)
        common = ["_side_camera:=true", "_contact:=false", f"_duration:={RECORD_S}",
                  f"_latency_file:={cls.latency_file}"]
        logs = {name: open(work / f"{name}.log", "w") for name in ("online", "offline")}
        online = subprocess.Popen([executable("online_recorder"), "__name:=online_recorder",
                                   f"_data_root:={work / 'root'}", "_arrival_wait_ms:=1500", "_buffer_span:=3.0",
                                   *common], stdout=logs["online"], stderr=subprocess.STDOUT)
        offline = subprocess.Popen([executable("raw_logger"), "__name:=raw_logger", f"_data_root:={work / 'root'}",
                                    *common], stdout=logs["offline"], stderr=subprocess.STDOUT)
        cls.online_rc = online.wait(timeout=RECORD_S + 60)
        cls.offline_rc = offline.wait(timeout=RECORD_S + 60)
        cls.online_clip = newest_clip(work / "root" / "online")
        raw = newest_clip(work / "root" / "offline_raw")
        cls.match = subprocess.run([sys.executable, str(REPO / "nodes" / "detached_match.py"), str(raw), "--out",
                                    str(work / "matched"), "--fps", "30", "--workers", "1", "--no-progress"],
                                   capture_output=True, text=True, timeout=120)
        cls.offline_clip = newest_clip(work / "matched" / "offline_data") if cls.match.returncode == 0 else None
        cls.raw = raw

    def test_the_probe_wrote_each_cameras_latency(self):
        self.assertEqual(self.probe_rc, 0, self.probe_output[-2000:])
        latencies = json.loads(self.latency_file.read_text())
        for camera, expected_ms in (("left", 36.0), ("right", 36.0), ("side", 71.0)):
            self.assertAlmostEqual(latencies[camera]["latency_ms"], expected_ms, delta=1.0)

    def test_online_clip_is_truly_synchronized(self):
        self.assertEqual(self.online_rc, 0)
        self.assertEqual(errors(validate_clip(self.online_clip)), [])
        report = json.loads((self.online_clip / "recording_report.json").read_text())
        self.assertTrue(report["camera_latency_ms"]["left"]["source"].startswith("latency_file"))
        errors_ms = kinematic_truth_errors_ms(self.online_clip)
        self.assertGreater(len(errors_ms), 100)
        self.assertLessEqual(abs(errors_ms.mean()), MAX_MEAN_ERROR_MS, f"mean {errors_ms.mean():.3f} ms")
        self.assertLessEqual(np.abs(errors_ms).mean(), MAX_MEAN_ERROR_MS)
        print(f"latency_record: online true error {errors_ms.mean():+.3f} ms mean, "
              f"{np.abs(errors_ms).mean():.3f} ms mean |error|, {np.abs(errors_ms).max():.3f} max")

    def test_offline_clip_is_truly_synchronized(self):
        self.assertEqual(self.offline_rc, 0)
        self.assertEqual(self.match.returncode, 0, self.match.stderr)
        manifest = json.loads((self.raw / "meta" / "streams.json").read_text())
        left = next(s for s in manifest["streams"] if s["id"] == "left")
        self.assertAlmostEqual(left["latency_ms"], 36.0, delta=1.0)  # raw stamps kept, latency recorded
        errors_ms = kinematic_truth_errors_ms(self.offline_clip)
        self.assertGreater(len(errors_ms), 100)
        self.assertLessEqual(abs(errors_ms.mean()), MAX_MEAN_ERROR_MS, f"mean {errors_ms.mean():.3f} ms")
        self.assertLessEqual(np.abs(errors_ms).mean(), MAX_MEAN_ERROR_MS)
        print(f"latency_record: offline true error {errors_ms.mean():+.3f} ms mean, "
              f"{np.abs(errors_ms).mean():.3f} ms mean |error|, {np.abs(errors_ms).max():.3f} max")


def main():
    global ARGS
    parser = argparse.ArgumentParser()
    parser.add_argument("--work", required=True)
    ARGS, _ = parser.parse_known_args(rospy.myargv(sys.argv)[1:])
    rostest.rosrun("surgsync", "latency_record", LatencyRecordChecks, sys.argv)


if __name__ == "__main__":
    main()
