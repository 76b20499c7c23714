#!/usr/bin/env python3
"""rostest checks of gst_camera.py's exit codes and messages (camera_errors.test). Each case
starts the node as a subprocess on the test's master."""
import os
import unittest

import rospy
import rostest
from sensor_msgs.msg import Image

from checks_common import Recorder, finish, start_node, stop

TEST_SOURCE = "videotestsrc num-buffers={n} ! video/x-raw,width=64,height=48,framerate=30/1 ! videoconvert"


def env_without_gscam_config(**extra):
    env = {k: v for k, v in os.environ.items() if k != "GSCAM_CONFIG"}
    env.update(extra)
    return env


class CameraErrors(unittest.TestCase):
    def assert_fails(self, name, expected, *args, env=None):
        code, output = finish(start_node("gst_camera.py", name, *args, env=env or env_without_gscam_config()))
        self.assertEqual(code, 1, output)
        self.assertIn(expected, output)
        self.assertNotIn("Traceback", output)
        fatal_lines = [line for line in output.splitlines() if "[FATAL]" in line]
        self.assertEqual(len(fatal_lines), 1, output)

    def test_bad_pipeline(self):
        self.assert_fails("bad_pipeline", 'no element "nosuchelement"', "_gscam_config:=videotestsrc ! nosuchelement")

    def test_missing_device(self):
        self.assert_fails("missing_device", "Cannot identify device '/dev/surgsync_no_camera'",
                          "_gscam_config:=v4l2src device=/dev/surgsync_no_camera ! videoconvert")

    def test_no_pipeline_at_all(self):
        self.assert_fails("no_pipeline", "set ~gscam_config or the GSCAM_CONFIG environment variable")

    def test_missing_calibration(self):
        self.assert_fails("missing_calibration", "/nonexistent/left.yaml does not exist",
                          f"_gscam_config:={TEST_SOURCE.format(n=1)}",
                          "_camera_info_url:=file:///nonexistent/${NAME}.yaml", "_camera_name:=left")

    def test_bad_encoding(self):
        self.assert_fails("bad_encoding", "~image_encoding 'yuv' is not one of",
                          "_gscam_config:=videotestsrc", "_image_encoding:=yuv")

    def test_env_pipeline_and_end_of_stream_exit_zero(self):
        images = Recorder("/env_camera/camera/image_raw", Image)
        # 60 frames paced at 30 Hz (sync_sink): 2 s, time for the subscription to connect.
        code, output = finish(start_node("gst_camera.py", "camera", "__ns:=/env_camera", "_sync_sink:=true",
                                         env=env_without_gscam_config(GSCAM_CONFIG=TEST_SOURCE.format(n=60))))
        self.assertEqual(code, 0, output)
        self.assertIn("pipeline (env) playing", output)
        self.assertIn("end of stream after 60 frames", output)
        self.assertGreater(len(images.messages), 0, "no image published")
        self.assertEqual(images.messages[0][0].encoding, "rgb8")  # gscam's default encoding

    def test_reopen_on_eof_keeps_publishing(self):
        images = Recorder("/reopen_camera/camera/image_raw", Image)
        proc = start_node("gst_camera.py", "camera", "__ns:=/reopen_camera", f"_gscam_config:={TEST_SOURCE.format(n=3)}",
                          "_reopen_on_eof:=true", env=env_without_gscam_config())
        try:
            images.wait_for(lambda m: len(m) >= 7, "images from three or more pipeline runs", timeout_s=30)
            self.assertIsNone(proc.poll(), "node exited at end of stream despite reopen_on_eof")
        finally:
            code, output = stop(proc)
        self.assertIn("reopening the pipeline", output)


if __name__ == "__main__":
    rospy.init_node("camera_errors_checks")
    rostest.rosrun("surgsync", "camera_errors", CameraErrors)
