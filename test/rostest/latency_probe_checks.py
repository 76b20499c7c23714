#!/usr/bin/env python3
"""rostest node for latency_probe.test: latency_probe.py --no-display recovers camera_sim's latencies.

- each camera's mean latency is latency + jitter / 2 (the jitter is uniform in [0, jitter]) within
  1 ms, its minimum and p99 lie inside [latency, latency + jitter], its std is near jitter / sqrt(12);
- --out and --json hold the same {camera: {latency_ms, std_ms, p99_ms, n}} and read back;
- with its window (offscreen Qt: repainted by a timer, refresh period the screen's nominal 60 Hz),
  half the refresh period is subtracted as the display latency and stated in the report; --update
  replaces the measured camera's entry of an existing file and keeps the others;
- a topic that sends nothing ends a probe in 5 s with one FATAL line, no traceback, no file.
"""
import json
import os
import pathlib
import time
import unittest

import rospy
import rostest

from checks_common import finish, start_node
from surgsync.latency import estimate

LOG_DIR = pathlib.Path(os.environ.get("ROS_LOG_DIR", "/tmp"))
DURATION_S = 5.0


class LatencyProbeChecks(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("latency_probe_checks")
        stereo_ms = rospy.get_param("/camera_sim/stereo_latency_ms")
        side_ms = rospy.get_param("/camera_sim/side_latency_ms")
        cls.configured = {"left": (stereo_ms, rospy.get_param("/camera_sim/stereo_jitter_ms")),
                          "right": (stereo_ms, rospy.get_param("/camera_sim/stereo_jitter_ms")),
                          "side": (side_ms, rospy.get_param("/camera_sim/side_jitter_ms"))}
        cls.rates_hz = {"left": rospy.get_param("/camera_sim/stereo_rate_hz"),
                        "right": rospy.get_param("/camera_sim/stereo_rate_hz"),
                        "side": rospy.get_param("/camera_sim/side_rate_hz")}
        cls.out = LOG_DIR / "latency_probe_out.json"
        cls.json = LOG_DIR / "latency_probe_report.json"
        cls.silent_out = LOG_DIR / "latency_probe_silent.json"
        cls.window_out = LOG_DIR / "latency_probe_window.json"
        for path in (cls.out, cls.json, cls.silent_out, cls.window_out):
            path.unlink(missing_ok=True)
        cls.kept = {"left": estimate.CameraLatency(12.5, 0.5, 13.5, 100),
                    "side": estimate.CameraLatency(999.0, 0.5, 999.5, 100)}
        estimate.write_latency_file(cls.window_out, cls.kept)
        start = time.monotonic()
        probe = start_node("latency_probe.py", "probe_under_test", "--no-display",
                           "--duration-s", str(DURATION_S), "--settle-s", "0.5",
                           "--out", str(cls.out), "--json", str(cls.json))
        silent = start_node("latency_probe.py", "probe_silent_topic", "--no-display",
                            "--cameras", "left", "nothing=/no_such_camera/image_raw",
                            "--duration-s", "20", "--out", str(cls.silent_out))
        window = start_node("latency_probe.py", "probe_with_window", "--windowed", "--cameras", "side",
                            "--duration-s", "3", "--settle-s", "0.5", "--update", "--out", str(cls.window_out),
                            env=dict(os.environ, QT_QPA_PLATFORM="offscreen"))
        cls.silent_rc, cls.silent_output = finish(silent, timeout_s=20)
        cls.silent_s = time.monotonic() - start
        cls.rc, cls.output = finish(probe, timeout_s=20)
        cls.window_rc, cls.window_output = finish(window, timeout_s=20)

    def test_probe_succeeds_and_states_the_display_latency(self):
        self.assertEqual(self.rc, 0, self.output)
        print(self.output)
        self.assertIn("display latency subtracted from every frame: 0.000 ms", self.output)
        self.assertIn("[simulator stripe]", self.output)
        self.assertNotIn("Traceback", self.output)

    def test_each_camera_latency_within_1_ms(self):
        self.assertEqual(self.rc, 0, self.output)
        records = estimate.read_latency_records(self.out)
        self.assertEqual(set(records), set(self.configured))
        for camera, (latency_ms, jitter_ms) in self.configured.items():
            record = records[camera]
            expected_ms = latency_ms + jitter_ms / 2
            self.assertLess(abs(record.latency_ms - expected_ms), 1.0,
                            f"{camera}: {record} vs {latency_ms} ms + jitter {jitter_ms} ms")
            self.assertGreaterEqual(record.p99_ms, latency_ms, camera)
            self.assertLessEqual(record.p99_ms, latency_ms + jitter_ms + 0.001, camera)
            self.assertLess(abs(record.std_ms - jitter_ms / 12 ** 0.5), 0.25, f"{camera}: {record}")
            self.assertGreaterEqual(record.n, 0.4 * DURATION_S * self.rates_hz[camera], f"{camera}: {record}")
            print(f"{camera}: configured {latency_ms} ms + uniform [0, {jitter_ms}] ms, measured "
                  f"{record.latency_ms:.3f} ms (error {record.latency_ms - expected_ms:+.3f} ms), "
                  f"std {record.std_ms:.3f}, p99 {record.p99_ms:.3f}, n {record.n}")

    def test_out_and_json_files_are_the_same_and_read_back(self):
        self.assertEqual(self.rc, 0, self.output)
        data = json.loads(self.out.read_text())
        self.assertEqual(data, json.loads(self.json.read_text()))
        for camera, entry in data.items():
            self.assertEqual(set(entry), {"latency_ms", "std_ms", "p99_ms", "n"}, camera)
        self.assertEqual(estimate.read_latency_file(self.json),
                         {camera: entry["latency_ms"] for camera, entry in data.items()})

    def test_window_subtracts_half_the_refresh_period(self):
        self.assertEqual(self.window_rc, 0, self.window_output)
        self.assertIn("display latency subtracted from every frame: 8.333 ms (half the display's "
                      "refresh period, the screen's nominal 16.667 ms (60.0 Hz)", self.window_output)
        latency_ms, jitter_ms = self.configured["side"]
        records = estimate.read_latency_records(self.window_out)
        self.assertEqual(records["left"], self.kept["left"])  # --update keeps it
        record = records["side"]
        self.assertLess(abs(record.latency_ms - (latency_ms + jitter_ms / 2 - 1000 / 60 / 2)), 1.0, record)

    def test_silent_topic_is_one_fatal_line_after_5_s(self):
        self.assertEqual(self.silent_rc, 1, self.silent_output)
        fatal = [line for line in self.silent_output.splitlines() if "[FATAL]" in line]
        self.assertEqual(len(fatal), 1, self.silent_output)
        self.assertIn("nothing: no message on /no_such_camera/image_raw in 5 s", fatal[0])
        self.assertNotIn("Traceback", self.silent_output)
        self.assertLess(self.silent_s, 15.0)
        self.assertFalse(self.silent_out.exists())


if __name__ == "__main__":
    rostest.rosrun("surgsync", "latency_probe", LatencyProbeChecks)
