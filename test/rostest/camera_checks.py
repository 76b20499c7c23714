#!/usr/bin/env python3
"""rostest checks of gst_camera.py on videotestsrc pipelines (camera_stereo.test)."""
import unittest

import rospy
import rostest
import yaml
from sensor_msgs.msg import CameraInfo, Image

from checks_common import REPO, Recorder

TEST_YAML = "test/data/camera_info_320x240.yaml"
FRAMES = 10


class CameraTopics(unittest.TestCase):
    def check_images(self, ns, width, frame_id, bgr):
        images = Recorder(f"/{ns}/image_raw", Image)
        got = images.wait_for(lambda m: len(m) >= FRAMES, f"{FRAMES} images on /{ns}/image_raw")
        for msg, received in got:
            self.assertEqual((msg.width, msg.height, msg.encoding), (width, 240, "bgr8"))
            self.assertEqual(msg.step, width * 3)
            self.assertEqual(len(msg.data), width * 3 * 240)
            self.assertEqual(msg.header.frame_id, frame_id)
            self.assertLessEqual(msg.header.stamp, received)  # stamped on arrival, before delivery
        self.assertEqual(bytes(got[0][0].data[:6]), bgr * 2)
        stamps = [m.header.stamp for m, _ in got]
        self.assertTrue(all(a < b for a, b in zip(stamps, stamps[1:])), "stamps not increasing")

    def test_left_right_images(self):
        self.check_images("endoscope/left", 320, "endoscope_left", b"\x00\x00\xff")
        self.check_images("endoscope/right", 320, "endoscope_right", b"\xff\x00\x00")

    def test_side_image_without_row_padding(self):
        self.check_images("side", 322, "side", b"\x00\xff\x00")

    def test_camera_info_from_url(self):
        expected = yaml.safe_load((REPO / TEST_YAML).read_text())
        for ns in ("endoscope/left", "endoscope/right"):
            infos = Recorder(f"/{ns}/camera_info", CameraInfo)
            msg = infos.wait_for(lambda m: len(m) >= 2, f"camera_info on /{ns}")[-1][0]
            self.assertEqual((msg.width, msg.height), (320, 240))
            self.assertEqual(list(msg.K), expected["camera_matrix"]["data"])
            self.assertEqual(list(msg.D), expected["distortion_coefficients"]["data"])
            self.assertEqual(list(msg.P), expected["projection_matrix"]["data"])
            self.assertEqual(msg.distortion_model, "plumb_bob")

    def test_camera_info_stamp_matches_image(self):
        images = Recorder("/endoscope/left/image_raw", Image)
        infos = Recorder("/endoscope/left/camera_info", CameraInfo)
        images.wait_for(lambda m: len(m) >= 5, "images")
        infos.wait_for(lambda m: len(m) >= 5, "camera_info")
        image_stamps = {m.header.stamp for m, _ in images.messages}
        self.assertTrue(any(m.header.stamp in image_stamps for m, _ in infos.messages))

    def test_uncalibrated_side_has_a_blank_camera_info(self):
        infos = Recorder("/side/camera_info", CameraInfo)
        msg = infos.wait_for(lambda m: m, "camera_info on /side")[-1][0]
        self.assertEqual((msg.width, msg.height), (322, 240))
        self.assertEqual(list(msg.K), [0.0] * 9)


if __name__ == "__main__":
    rospy.init_node("camera_checks")
    rostest.rosrun("surgsync", "camera_stereo", CameraTopics)
