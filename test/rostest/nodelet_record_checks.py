#!/usr/bin/env python3
"""Checks of nodelet_record.test: both recorders as nodelets beside camera_sim in one manager.

The test starts the launch files as a user would: record_online.launch sim:=true nodelet:=true
(manager, camera_sim nodelet, dvrk_sim, contact bridge, online recorder nodelet, ~duration 30 s)
and record_offline.launch nodelet:=true start_manager:=false (raw logger nodelet loaded into that
manager, ~duration RAW_DURATION_S). The raw logger ends by its ~duration and shuts the manager
down; the online recorder then stops on ROS shutdown and must still finalize its clip. Asserts:
both launches end by themselves, the online clip validates, every frame camera_sim published in
the raw log's span was written, and the clip detached_match.py makes of the raw log validates and
shows each frame's true capture time (the checks of offline_logger.test, shared).
"""
import json
import pathlib
import signal
import subprocess
import sys
import tempfile
import unittest

import rospy
import rostest
import yaml
from sensor_msgs.msg import Image

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from offline_logger_checks import (REPO, assert_frames_show_true_capture_time,  # noqa: E402
                                   assert_frames_written_equal_published, newest_raw_dir, run_match)
from online_recorder_checks import partial_files, wait_for_finished_clip  # noqa: E402

from surgsync.clip import errors, validate_clip  # noqa: E402
from surgsync.sim.publish_log import read_publish_log  # noqa: E402

WIDTH_PX, HEIGHT_PX = 320, 180  # modest: the 2-core test machine runs everything at once
RAW_DURATION_S = 4.0
ONLINE_DURATION_S = 30.0  # longer: ended by the manager's shutdown, not by itself
LAUNCH_TIMEOUT_S = 120


def sim_config(path, camera_publish_log):
    """config/sim.yaml with small images and a camera publish log."""
    config = yaml.safe_load((REPO / "config" / "sim.yaml").read_text())
    camera = config["camera_sim"]
    for prefix in ("stereo_", "side_"):
        camera[prefix + "width"], camera[prefix + "height"] = WIDTH_PX, HEIGHT_PX
    camera["publish_log"] = str(camera_publish_log)
    camera["rate_log_period_s"] = 0.5
    path.write_text(yaml.safe_dump(config))
    return path


def roslaunch(launch_file, log_path, *args):
    log = open(log_path, "w")
    return subprocess.Popen(["roslaunch", str(REPO / "launch" / launch_file), "output:=screen", *args],
                            stdout=log, stderr=subprocess.STDOUT)


def wait_or_kill(process, timeout_s):
    try:
        return process.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        process.send_signal(signal.SIGINT)  # roslaunch then stops its nodes
        process.wait(timeout=30)
        return None


class NodeletRecordTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("nodelet_record_checks")
        cls.work = pathlib.Path(tempfile.mkdtemp(prefix="surgsync_nodelet_rostest_"))
        camera_log = cls.work / "camera.publog"
        config = sim_config(cls.work / "sim.yaml", camera_log)
        cls.online_log = cls.work / "online_launch.log"
        cls.offline_log = cls.work / "offline_launch.log"
        online = roslaunch("record_online.launch", cls.online_log, "sim:=true", "nodelet:=true",
                           f"sim_config:={config}", "side_camera:=true", f"duration:={ONLINE_DURATION_S}",
                           f"data_root:={cls.work / 'online_root'}", "writer_threads:=2")
        try:
            # camera_sim is loaded: the manager exists, the raw logger can join it
            rospy.wait_for_message("/side/image_raw", Image, timeout=60)
            offline = roslaunch("record_offline.launch", cls.offline_log, "nodelet:=true",
                                "start_manager:=false", "side_camera:=true", f"duration:={RAW_DURATION_S}",
                                f"data_root:={cls.work / 'offline_root'}")
            cls.offline_rc = wait_or_kill(offline, LAUNCH_TIMEOUT_S)
        finally:
            cls.online_rc = wait_or_kill(online, LAUNCH_TIMEOUT_S)
        cls.clip = wait_for_finished_clip(cls.work / "online_root", 0.0, 10)
        cls.online_report = json.loads((cls.clip / "recording_report.json").read_text())
        cls.raw = newest_raw_dir(cls.work / "offline_root")
        cls.raw_report = json.loads((cls.raw / "meta" / "recording_report.json").read_text())
        cls.cam_published = read_publish_log(camera_log)
        cls.match = run_match(cls.raw, cls.work / "matched")
        cls.matched_clip = cls.work / "matched" / "offline_data" / "0"

    def logs(self):
        return self.online_log.read_text()[-4000:] + self.offline_log.read_text()[-4000:]

    def test_launches_end_when_the_recording_ends(self):
        self.assertIsNotNone(self.offline_rc, "record_offline.launch did not end:\n" + self.logs())
        self.assertIsNotNone(self.online_rc, "record_online.launch did not end:\n" + self.logs())
        self.assertTrue(self.raw_report["stop_reason"].startswith("duration"), self.raw_report["stop_reason"])
        self.assertEqual(self.online_report["stop_reason"], "ROS shutdown")

    def test_online_clip_is_valid(self):
        issues = errors(validate_clip(self.clip))
        self.assertEqual(issues, [], "\n".join(map(str, issues)))
        self.assertGreater(self.online_report["packets_written"], 10)
        self.assertEqual(partial_files(self.clip), [])

    def test_clips_name_their_tool_types(self):
        # sim:=true: the simulator's tool type per PSM, for process.py reproject (docs/toolbox.md)
        online = json.loads((self.clip / "meta_data.json").read_text())
        self.assertEqual(online["tool_types"], {arm: "SURGSYNC_SIM" for arm in ("PSM1", "PSM2", "PSM3")})
        # record_offline.launch ran without sim:=true (it joins the simulator's manager): none set,
        # and detached_match carries the raw log's entries into the clip
        matched = json.loads((self.matched_clip / "meta_data.json").read_text())
        self.assertEqual(matched["tool_types"], {"PSM1": None, "PSM2": None})

    def test_raw_logger_wrote_every_published_frame(self):
        assert_frames_written_equal_published(self, self.raw, self.raw_report, self.cam_published,
                                              min_frames=int(RAW_DURATION_S * 30 * 0.5))

    def test_raw_log_matches_into_a_valid_clip(self):
        self.assertEqual(self.match.returncode, 0, self.match.stdout + self.match.stderr)
        issues = errors(validate_clip(self.matched_clip))
        self.assertEqual(issues, [], "\n".join(map(str, issues)))

    def test_shared_frames_show_their_true_capture_time(self):
        # every shared-pointer frame is a fresh buffer, never rewritten after publish: each shows its own time
        assert_frames_show_true_capture_time(self, self.matched_clip, self.cam_published, min_frames=30)


if __name__ == "__main__":
    rostest.rosrun("surgsync", "nodelet_record", NodeletRecordTest)
