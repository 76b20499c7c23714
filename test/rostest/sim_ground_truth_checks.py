#!/usr/bin/env python3
"""rostest node for sim_ground_truth.test: what the simulator publishes is its ground truth.

- a frame's time code decodes to its capture time t_c = stamp - latency (jitter 0 here), exactly;
- each tool-tip disc found by its colour lies within 1 px of surgsync.sim.true_tip_pixel;
- kinematics messages equal surgsync.sim.arm_state at their stamp (setpoint: stamp + lead), bit
  for bit, with frame_id <ARM>_base;
- contact events are exactly the tissue-plane crossings of the true tip;
- the publish log lists every message received, with stamp == sample time.
"""
import threading
import time
import unittest

import cv2
import numpy as np
import rospy
import rostest
from geometry_msgs.msg import PoseStamped, TwistStamped
from sensor_msgs.msg import CameraInfo, Image, JointState, Joy

from surgsync.sim import ground_truth, publish_log
from surgsync.sim.trajectory import arm_state

MS = 1_000_000


def stamp_ns(msg):
    return msg.header.stamp.to_nsec()


class Collector:
    """Keeps the first `limit` messages of a topic, then unsubscribes."""

    def __init__(self, topic, msg_type, limit, queue_size=1000, every=1):
        self.messages = []
        self.arrivals_ns = []
        self.limit = limit
        self._every = every
        self._seen = 0
        self.done = threading.Event()
        self._sub = rospy.Subscriber(topic, msg_type, self._on_message, queue_size=queue_size,
                                     buff_size=2**26)

    def _on_message(self, msg):
        self._seen += 1
        if (self._seen - 1) % self._every:
            return
        if len(self.messages) < self.limit:
            self.messages.append(msg)
            self.arrivals_ns.append(time.time_ns())
        if len(self.messages) >= self.limit and not self.done.is_set():
            self.done.set()
            self._sub.unregister()

    def stop(self):
        if not self.done.is_set():
            self._sub.unregister()


class SimGroundTruth(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("sim_ground_truth_checks")
        # The simulator's own parameters, as the nodes read them.
        stereo_ns = int(round(rospy.get_param("/camera_sim/stereo_latency_ms") * MS))
        cls.latency_ns = {"left": stereo_ns, "right": stereo_ns,
                          "side": int(round(rospy.get_param("/camera_sim/side_latency_ms") * MS))}
        cls.lead_ns = int(round(rospy.get_param("/dvrk_sim/setpoint_lead_ms") * MS))
        cls.tissue_depth_m = rospy.get_param("/dvrk_sim/tissue_depth_m")
        cls.log_path = rospy.get_param("/dvrk_sim/publish_log")
        cls.camera_log_path = rospy.get_param("/camera_sim/publish_log")
        cls.psms = ("PSM1", "PSM2")
        topics = {"left": "/endoscope/left/image_raw", "right": "/endoscope/right/image_raw",
                  "side": "/side/image_raw"}
        cls.image_topics = topics
        # frames spread over ~3 s, so that the tools are seen in several configurations
        cls.frames = {cam: Collector(t, Image, 6, queue_size=1, every=12 if cam != "side" else 6)
                      for cam, t in topics.items()}
        cls.info = Collector("/endoscope/left/camera_info", CameraInfo, 1)
        cls.kinematics = {
            "PSM1/measured_cp": Collector("/PSM1/measured_cp", PoseStamped, 300),
            "PSM1/setpoint_cp": Collector("/PSM1/setpoint_cp", PoseStamped, 300),
            "PSM2/measured_js": Collector("/PSM2/measured_js", JointState, 300),
            "PSM2/jaw/setpoint_js": Collector("/PSM2/jaw/setpoint_js", JointState, 300),
            "ECM/measured_cv": Collector("/ECM/measured_cv", TwistStamped, 300),
        }
        cls.contact = {arm: Collector(f"/IO/IO1/{arm}_contact", Joy, 10_000) for arm in cls.psms}
        cls.contact_start_ns = time.time_ns()
        for collector in list(cls.frames.values()) + list(cls.kinematics.values()) + [cls.info]:
            if not collector.done.wait(30.0):
                collector.stop()
        time.sleep(max(0.0, 8.0 - (time.time_ns() - cls.contact_start_ns) * 1e-9))
        for collector in cls.contact.values():
            collector.stop()
        cls.contact_end_ns = time.time_ns()
        time.sleep(1.5)  # the nodes flush their publish log every rate_log_period_s (1 s here)

    def test_frames_carry_their_capture_time(self):
        for camera, collector in self.frames.items():
            self.assertGreaterEqual(len(collector.messages), 3, f"{camera}: too few frames")
            for msg in collector.messages:
                self.assertEqual(msg.encoding, "bgr8")
                image = np.frombuffer(msg.data, np.uint8).reshape(msg.height, msg.width, 3)
                t_c_ns = ground_truth.decode_capture_time_ns(image)
                self.assertEqual(t_c_ns, stamp_ns(msg) - self.latency_ns[camera], camera)

    def test_drawn_tips_are_within_one_pixel_of_the_truth(self):
        checked = 0
        for camera, collector in self.frames.items():
            for msg in collector.messages:
                image = np.frombuffer(msg.data, np.uint8).reshape(msg.height, msg.width, 3)
                t_c_ns = stamp_ns(msg) - self.latency_ns[camera]
                size = (msg.width, msg.height)
                truths = {arm: ground_truth.true_tip_pixel(arm, t_c_ns, camera, image_size=size)
                          for arm in self.psms}
                radii = {arm: ground_truth.tip_marker_radius_px(arm, t_c_ns, camera, image_size=size)
                         for arm in self.psms}
                stripe = ground_truth.stripe_height_px(msg.height)
                for arm, truth in truths.items():
                    margin = radii[arm] + 2
                    clear = (margin < truth[0] < msg.width - margin
                             and stripe + margin < truth[1] < msg.height - margin
                             and all(np.hypot(truth[0] - other[0], truth[1] - other[1])
                                     > margin + radii[a] + 2
                                     for a, other in truths.items() if a != arm))
                    if not clear:
                        continue  # partly off-frame, under the stripe, or overlapping a disc
                    colour = np.array(ground_truth.TIP_MARKER_COLOURS_BGR[arm], np.uint8)
                    mask = cv2.inRange(image, colour, colour)
                    moments = cv2.moments(mask, binaryImage=True)
                    self.assertGreater(moments["m00"], 20, f"{arm} disc not found in {camera}")
                    centre = (moments["m10"] / moments["m00"], moments["m01"] / moments["m00"])
                    self.assertLess(np.hypot(centre[0] - truth[0], centre[1] - truth[1]), 1.0,
                                    f"{arm} in {camera} at {t_c_ns}: drawn {centre}, true {truth}")
                    checked += 1
        self.assertGreaterEqual(checked, 6, "too few unoccluded discs to check")

    def test_camera_info_matches_the_calibration_file(self):
        info = self.info.messages[0]
        model = ground_truth.load_camera("left", image_size=(info.width, info.height))
        np.testing.assert_allclose(np.array(info.K).reshape(3, 3), model.camera_matrix)
        self.assertEqual(info.distortion_model, "plumb_bob")
        np.testing.assert_allclose(info.D, model.distortion)

    def test_kinematics_equal_the_ground_truth_bit_for_bit(self):
        for key, collector in self.kinematics.items():
            arm, topic = key.split("/", 1)
            self.assertGreater(len(collector.messages), 50, key)
            for msg in collector.messages:
                self.assertEqual(msg.header.frame_id, f"{arm}_base")
                t = stamp_ns(msg)
                truth = arm_state(arm, t + (self.lead_ns if topic.startswith("setpoint") or
                                            "/setpoint" in topic else 0))
                if topic.endswith("_cp"):
                    p, q = msg.pose.position, msg.pose.orientation
                    self.assertEqual((p.x, p.y, p.z), truth.position_m, key)
                    self.assertEqual((q.x, q.y, q.z, q.w), truth.orientation_xyzw, key)
                elif topic == "jaw/setpoint_js":
                    self.assertEqual(msg.position, (truth.jaw_position_rad,), key)
                elif topic.endswith("_js"):
                    self.assertEqual(msg.position, truth.position, key)
                    self.assertEqual(msg.velocity, truth.velocity, key)
                    self.assertEqual(msg.effort, truth.effort, key)
                else:
                    lin, ang = msg.twist.linear, msg.twist.angular
                    self.assertEqual((lin.x, lin.y, lin.z), truth.linear_mps, key)
                    self.assertEqual((ang.x, ang.y, ang.z), truth.angular_radps, key)
            stamps = [stamp_ns(m) for m in collector.messages]
            self.assertEqual(stamps, sorted(stamps), f"{key}: stamps out of order")
            self.assertEqual(min(np.diff(stamps)), MS, f"{key}: stamps not on the 1 ms schedule")

    def test_contact_events_are_the_tissue_plane_crossings(self):
        # Window well inside the subscription (connection set-up, late deliveries on a busy host).
        lo, hi = self.contact_start_ns + 2000 * MS, self.contact_end_ns - 1000 * MS
        for arm in self.psms:
            received = [(stamp_ns(m), m.buttons[0]) for m in self.contact[arm].messages]
            for t, pressed in received:
                self.assertEqual(t % MS, 0, "contact stamps are sample times")
                depth_ok = ground_truth.in_contact(arm, t, tissue_depth_m=self.tissue_depth_m)
                self.assertEqual(bool(pressed), depth_ok, f"{arm} event at {t}")
            start = lo - lo % MS
            states = [ground_truth.in_contact(arm, t, tissue_depth_m=self.tissue_depth_m)
                      for t in range(start, hi, MS)]
            predicted = [(start + i * MS, int(states[i])) for i in range(1, len(states))
                         if states[i] != states[i - 1]]
            in_window = [(t, b) for t, b in received if start < t < hi]
            self.assertEqual(in_window, predicted, f"{arm}: events differ from the crossings")

    def test_publish_log_lists_what_was_published(self):
        log = publish_log.read_publish_log(self.log_path)
        received = [stamp_ns(m) for m in self.kinematics["PSM1/measured_cp"].messages]
        logged = log.topic_records("/PSM1/measured_cp")
        self.assertTrue(set(received) <= set(logged["stamp_ns"].tolist()))
        np.testing.assert_array_equal(logged["stamp_ns"], logged["sample_ns"])
        self.assertTrue(np.all(logged["publish_wall_ns"] >= logged["sample_ns"]))
        counts = log.counts()
        self.assertGreater(counts["/PSM2/jaw/measured_js"], 1000)
        self.assertIn("/IO/IO1/PSM1_contact", log.topics)

    def test_camera_publish_log_gives_each_frames_capture_time(self):
        log = publish_log.read_publish_log(self.camera_log_path)
        self.assertEqual(set(log.topics), set(self.image_topics.values()))
        for camera, collector in self.frames.items():
            records = log.topic_records(self.image_topics[camera])
            capture_by_stamp = dict(zip(records["stamp_ns"].tolist(), records["sample_ns"].tolist()))
            for msg in collector.messages:
                image = np.frombuffer(msg.data, np.uint8).reshape(msg.height, msg.width, 3)
                self.assertEqual(capture_by_stamp[stamp_ns(msg)],
                                 ground_truth.decode_capture_time_ns(image), camera)


if __name__ == "__main__":
    rostest.rosrun("surgsync", "sim_ground_truth", SimGroundTruth)
