#!/usr/bin/env python3
"""rostest node for sim_faults.test: dvrk_sim's fault injection and TransformStamped mode, judged
on the messages received and on the node's publish log (what was published, and when)."""
import time
import unittest

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import TransformStamped
from sensor_msgs.msg import JointState

from surgsync.sim import publish_log
from surgsync.sim.trajectory import arm_state

MS = 1_000_000


class SimFaults(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("sim_faults_checks")
        p = lambda name: rospy.get_param("/dvrk_sim/" + name)  # noqa: E731
        cls.burst_period_ns = int(round(p("burst_period_s") * 1e9))
        cls.burst_samples = p("burst_samples")
        cls.pause = (int(round(p("pause_start_s") * 1e9)), int(round(p("pause_duration_s") * 1e9)))
        cls.zero_period_ns = int(round(p("zero_stamp_period_s") * 1e9))
        cls.cp = []
        cls.js = []
        subs = [rospy.Subscriber("/PSM1/measured_cp", TransformStamped, cls.cp.append,
                                 queue_size=5000),
                rospy.Subscriber("/PSM1/measured_js", JointState, cls.js.append, queue_size=5000)]
        run_s = (cls.pause[0] + cls.pause[1]) * 1e-9 + 1.5
        time.sleep(run_s)
        for sub in subs:
            sub.unregister()
        time.sleep(1.5)  # publish log flushed every rate_log_period_s
        cls.log = publish_log.read_publish_log(p("publish_log"))
        cls.start_ns = int(cls.log.records["sample_ns"].min())

    def _samples(self, topic):
        rec = self.log.topic_records(topic)
        return rec, (rec["sample_ns"] - self.start_ns) // MS

    def test_transform_stamped_mode_carries_the_pose(self):
        self.assertGreater(len(self.cp), 100)
        for msg in self.cp:
            t = msg.header.stamp.to_nsec()
            if t == 0:
                continue
            tr, truth = msg.transform.translation, arm_state("PSM1", t)
            self.assertEqual((tr.x, tr.y, tr.z), truth.position_m)
            self.assertEqual(msg.header.frame_id, "PSM1_base")
            self.assertEqual(msg.child_frame_id, "PSM1")

    def test_pause_silences_only_the_paused_arm(self):
        _, k2 = self._samples("/PSM2/measured_js")
        _, k1 = self._samples("/PSM1/measured_js")
        start_k, length_k = self.pause[0] // MS, self.pause[1] // MS
        self.assertFalse(np.any((k2 >= start_k) & (k2 < start_k + length_k)))
        self.assertTrue(np.any(k2 >= start_k + length_k), "PSM2 resumes after the pause")
        self.assertEqual(int(np.sum((k1 >= start_k) & (k1 < start_k + length_k))), length_k)

    def test_zero_stamp_once_per_period_and_received(self):
        rec, k = self._samples("/PSM1/measured_js")
        zero_k = k[rec["stamp_ns"] == 0]
        period_k = self.zero_period_ns // MS
        self.assertGreaterEqual(len(zero_k), 2)
        self.assertTrue(np.all(zero_k % period_k == 0))
        self.assertTrue(any(m.header.stamp.to_nsec() == 0 for m in self.js),
                        "a zero-stamped sample reaches subscribers")
        rec2, _ = self._samples("/PSM2/measured_js")
        self.assertFalse(np.any(rec2["stamp_ns"] == 0), "only the configured arm")

    def test_bursts_hold_samples_and_deliver_them_together(self):
        rec, k = self._samples("/PSM1/measured_js")
        period_k = self.burst_period_ns // MS
        bursts = 0
        for first in range(period_k, int(k.max()) - self.burst_samples, period_k):
            burst = rec[(k >= first) & (k < first + self.burst_samples)]
            if len(burst) < self.burst_samples:
                continue
            # none published before the last one's sample time, then all at once: faster than
            # the samples' own span
            self.assertTrue(np.all(burst["publish_wall_ns"] >= burst["sample_ns"].max()))
            spread = burst["publish_wall_ns"].max() - burst["publish_wall_ns"].min()
            self.assertLess(spread, (self.burst_samples - 1) * MS)
            bursts += 1
        self.assertGreaterEqual(bursts, 2)


if __name__ == "__main__":
    rostest.rosrun("surgsync", "sim_faults", SimFaults)
