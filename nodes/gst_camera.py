#!/usr/bin/env python3
"""gscam-compatible camera node: a GStreamer pipeline -> camera/image_raw + camera/camera_info.

Same parameters and topics as gscam (which is not packaged in Debian), so launch/camera/*.launch
work with either. Logic: surgsync.camera. Parameters and defaults: config/gst_camera.yaml.
"""
import os
import sys

import rospkg
import rospy
from sensor_msgs.msg import CameraInfo, CompressedImage, Image

from surgsync import params
from surgsync.camera import camera_info, frames
from surgsync.camera.capture import CaptureError, EndOfStream, GstCapture
from surgsync.camera.params import CameraConfig, CameraConfigError

NODE_NAME = "gst_camera"
PULL_TIMEOUT_S = 0.1


class CameraNode:
    def __init__(self, config, calibration):
        self.config = config
        self.calibration = calibration
        self.compressed = config.image_encoding == "jpeg"
        if self.compressed:
            self.image_pub = rospy.Publisher("camera/image_raw/compressed", CompressedImage, queue_size=5)
        else:
            self.image_pub = rospy.Publisher("camera/image_raw", Image, queue_size=5)
        self.info_pub = rospy.Publisher("camera/camera_info", CameraInfo, queue_size=5)
        self.info_msg = None
        self.frame_count = 0

    def run(self):
        """Capture until shutdown; returns the exit code."""
        while not rospy.is_shutdown():
            try:
                with GstCapture(self.config.pipeline_description(), self.config.start_timeout_s,
                                self.config.preroll) as capture:
                    rospy.loginfo(f"{NODE_NAME}: pipeline ({self.config.config_source}) playing: "
                                  f"{self.config.gscam_config}")
                    self.stream(capture)
            except EndOfStream:
                if not self.config.reopen_on_eof:
                    rospy.loginfo(f"{NODE_NAME}: end of stream after {self.frame_count} frames")
                    return 0
                rospy.logwarn_throttle(10.0, f"{NODE_NAME}: end of stream, reopening the pipeline (reopen_on_eof)")
            except CaptureError as err:
                rospy.logfatal(f"{NODE_NAME}: {err}")
                return 1
        return 0

    def stream(self, capture):
        # ROS-minus-pipeline-clock offset, measured once, for use_gst_timestamps (as gscam does).
        ros_minus_clock_ns = rospy.Time.now().to_nsec() - capture.clock_time_ns()
        last_frame_ns = rospy.Time.now().to_nsec()
        while not rospy.is_shutdown():
            frame = capture.pull(PULL_TIMEOUT_S)
            arrival_ns = rospy.Time.now().to_nsec()
            for warning in capture.warnings:
                rospy.logwarn(f"{NODE_NAME}: GStreamer warning: {warning}")
            capture.warnings.clear()
            if frame is None:
                if arrival_ns - last_frame_ns > self.config.no_frame_warn_s * 1e9:
                    rospy.logwarn_throttle(10.0, f"{NODE_NAME}: no frame from the pipeline for "
                                                 f"{self.config.no_frame_warn_s} s")
                continue
            last_frame_ns = arrival_ns
            if self.config.use_gst_timestamps:
                try:
                    stamp_ns = frames.gst_stamp_ns(frame.pts_ns, capture.base_time_ns(), ros_minus_clock_ns)
                except frames.FrameError as err:
                    raise CaptureError(str(err)) from err
            else:
                stamp_ns = arrival_ns
            self.publish(frame, rospy.Time(0, stamp_ns))

    def publish(self, frame, stamp):
        if self.info_msg is None:
            self.info_msg = self.make_info(frame.width, frame.height)
        if self.compressed:
            msg = CompressedImage(format="jpeg", data=frame.data)
        else:
            try:
                data, step = frames.packed_rows(frame.data, frame.width, frame.height,
                                                self.config.bytes_per_pixel)
            except frames.FrameError as err:
                rospy.logwarn_throttle(5.0, f"{NODE_NAME}: frame dropped: {err}")
                return
            msg = Image(height=frame.height, width=frame.width, encoding=self.config.image_encoding,
                        is_bigendian=0, step=step, data=data)
        msg.header.stamp = stamp
        msg.header.frame_id = self.config.frame_id
        self.info_msg.header.stamp = stamp
        self.image_pub.publish(msg)
        self.info_pub.publish(self.info_msg)
        self.frame_count += 1

    def make_info(self, width, height):
        mismatch = camera_info.size_mismatch(self.calibration, width, height)
        if mismatch:
            rospy.logwarn(f"{NODE_NAME}: {mismatch}")
        msg = CameraInfo(**camera_info.camera_info_fields(self.calibration, width, height))
        msg.header.frame_id = self.config.frame_id
        return msg


ROSPACK = rospkg.RosPack()


def package_path(name):
    """A package's folder, None when ROS does not know it (for package:// URLs)."""
    try:
        return ROSPACK.get_path(name)
    except rospkg.ResourceNotFound:
        return None


def main():
    rospy.init_node(NODE_NAME)
    try:
        defaults = params.load_defaults(f"{package_path('surgsync')}/config/{NODE_NAME}.yaml")
        for name in params.unknown_params(rospy.get_param_names(), rospy.get_name(), defaults):
            rospy.logwarn(f"unknown parameter {name} ignored (known: config/{NODE_NAME}.yaml)")
        config = CameraConfig.from_params(params.read_params(defaults, rospy.get_param), os.environ)
        calibration = camera_info.load_calibration(config.camera_info_url, config.camera_name, package_path)
    except (CameraConfigError, camera_info.CameraInfoError, params.ParamError) as err:
        rospy.logfatal(f"{NODE_NAME}: {err}")
        return 1
    if rospy.get_namespace() == "/":
        rospy.logwarn(f"{NODE_NAME}: started in the global namespace, so topics are /camera/image_raw; "
                      "use launch/camera/*.launch or start it with __ns:=/endoscope/left")
    return CameraNode(config, calibration).run()


if __name__ == "__main__":
    sys.exit(main())
