#!/usr/bin/env python3
"""Checks of a clip recorded from gst_camera.py + dvrk_sim + contact_bridge (camera_record_online.test).

- the clip follows the raw clip format (surgsync.clip.validate);
- its images are the pipeline's (320x240, 3 channels) and its calibration the camera_info URLs';
- each frame's contact label is the simulator's true contact at the frame's left image stamp,
  except within CROSSING_MARGIN_NS of a true crossing (the held state changes on the event's
  arrival, a few ms after the crossing).
"""
import pathlib
import shutil
import subprocess
import sys
import time
import unittest

import cv2
from catkin.find_in_workspaces import find_in_workspaces
import rospy
import rostest
from sensor_msgs.msg import CameraInfo, Image, JointState, Joy

from checks_common import Recorder
from surgsync.clip import validate as clip_validate
from surgsync.clip.reader import RawClip
from surgsync.sim import ground_truth

MS = 1_000_000
CROSSING_MARGIN_NS = 300 * MS
DATA_ROOT = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 and not sys.argv[1].startswith("--") else "/tmp")


#: Streams that must flow before recording starts (the recorder's required ones, and contact).
CONTACT_PSMS = ("PSM1", "PSM2")
STREAMS = [("/endoscope/left/image_raw", Image), ("/endoscope/right/image_raw", Image),
           ("/endoscope/left/camera_info", CameraInfo), ("/endoscope/right/camera_info", CameraInfo),
           ("/PSM1/measured_js", JointState), ("/ECM/measured_js", JointState),
           ("/PSM1/contact", Joy), ("/PSM2/contact", Joy)]


def wait_for_contact_events(psms, timeout_s=60):
    """Until the bridge has seen an event of each PSM: before that its state is initial_contact,
    which the simulator (like the dVRK, events on change only) never confirms."""
    recorders = {psm: Recorder(f"/{psm}/contact", Joy) for psm in psms}
    for recorder in recorders.values():
        recorder.wait_for(lambda m: len({msg.buttons[0] for msg, _ in m}) > 1, "a contact change", timeout_s)
        recorder.sub.unregister()


def record():
    """Run online_recorder (parameters set by the .test) once every stream flows; its output."""
    for topic, msg_type in STREAMS:
        rospy.wait_for_message(topic, msg_type, timeout=60)
    wait_for_contact_events(CONTACT_PSMS)
    # The sourced workspace's binary (a source-tree search would also find other workspaces' copies).
    found = find_in_workspaces(["libexec"], project="surgsync", path="online_recorder",
                               first_matching_workspace_only=True)
    if not found:
        raise AssertionError("online_recorder not built in the sourced workspace")
    recorder = found[0]
    result = subprocess.run([recorder, "__name:=online_recorder"], capture_output=True, text=True, timeout=90)
    if result.returncode != 0:
        raise AssertionError(f"online_recorder exited {result.returncode}: {result.stdout}{result.stderr}")
    return result.stdout + result.stderr


def wait_for_clip(started_s, timeout_s=90):
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        for clip in (DATA_ROOT / "online").glob("*"):
            report = clip / "recording_report.json"
            if report.exists() and report.stat().st_mtime >= started_s \
                    and not (clip / ".recording_in_progress").exists():
                return clip
        time.sleep(0.5)
    raise AssertionError(f"no finished clip under {DATA_ROOT}/online within {timeout_s} s")


class CameraRecordOnline(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(DATA_ROOT / "online", ignore_errors=True)  # a clip of an earlier run
        started_s = time.time() - 1.0
        record()
        cls.clip = RawClip(wait_for_clip(started_s))

    def test_clip_is_a_valid_raw_clip(self):
        problems = clip_validate.errors(clip_validate.validate_clip(self.clip.path))
        self.assertEqual(problems, [], "\n".join(str(p) for p in problems))
        report = (self.clip.path / "recording_report.json").read_text()
        self.assertGreater(len(self.clip), 30, f"fewer than 30 frames in 4 s at 30 Hz; report: {report}")

    def test_images_and_calibration_come_from_the_camera_node(self):
        for stream in ("left", "right"):
            image = cv2.imread(str(self.clip.image_path(stream, self.clip.indices[0])), cv2.IMREAD_UNCHANGED)
            self.assertEqual(image.shape, (240, 320, 3), stream)
        left = self.clip.camera_calibration("left")
        self.assertEqual((left.width, left.height), (320, 240))
        self.assertAlmostEqual(float(left.K[0, 0]), 300.0)
        right = self.clip.camera_calibration("right")
        self.assertAlmostEqual(right.baseline_m, 0.005)

    def test_contact_labels_are_the_simulated_contact(self):
        depth_m = rospy.get_param("/dvrk_sim/tissue_depth_m")
        seed = rospy.get_param("/dvrk_sim/seed")
        compared = 0
        seen = set()
        for index in self.clip.indices:
            time_syn = self.clip.time_syn(index)
            left_ns = time_syn["images"]["left"]
            labels = self.clip.contact(index)
            held = (time_syn.get("raw") or {}).get("contact_stamps") or {}
            for psm in CONTACT_PSMS:
                # Before the recorder's first contact message (a loaded machine connects it late)
                # the state is unknown: written 0 and counted as optional_absent, only at the start.
                if psm not in held:
                    self.assertNotIn(psm, seen, f"frame {index} {psm}: contact state missing after it was held")
                    continue
                seen.add(psm)
                window = [ground_truth.in_contact(psm, t, tissue_depth_m=depth_m, seed=seed)
                          for t in (left_ns - CROSSING_MARGIN_NS, left_ns)]
                if window[0] != window[1]:
                    continue  # a crossing within the margin: either label is right
                self.assertEqual(labels[psm], int(window[1]), f"frame {index} {psm}")
                compared += 1
        self.assertGreater(compared, len(self.clip))


if __name__ == "__main__":
    rospy.init_node("camera_record_online_checks")
    rostest.rosrun("surgsync", "camera_record_online", CameraRecordOnline)
