"""Ground truth of the surgsync simulator (pure Python, no rospy).

trajectory    bit-exact mirror of the C++ arm trajectories: ``arm_state(arm, t_ns)``
ground_truth  ``decode_capture_time_ns(image)``, ``true_tip_pixel(arm, t_ns, camera)``, ``in_contact``
calibration   the calibration / hand-eye files the simulator ships and reads
publish_log   reader of the nodes' ``~publish_log`` files
"""
from surgsync.sim.ground_truth import (GroundTruthError, TimeCodeError, decode_capture_time_ns,
                                       in_contact, true_tip_pixel)
from surgsync.sim.trajectory import DEFAULT_SEED, ArmState, arm_state

__all__ = ["ArmState", "DEFAULT_SEED", "GroundTruthError", "TimeCodeError", "arm_state",
           "decode_capture_time_ns", "in_contact", "true_tip_pixel"]
