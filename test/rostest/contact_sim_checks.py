#!/usr/bin/env python3
"""rostest checks: simulator contact events -> contact_bridge -> /<PSM>/contact (contact_sim.test).

Truth: surgsync.sim.ground_truth.in_contact(arm, t) on a 1 ms grid (the crossings come every 0.4 s
or more). Each change of the bridge's state must pair with one true crossing to the same state,
stamped after it and before the next crossing could happen.
"""
import time
import unittest

import rospy
import rostest
from sensor_msgs.msg import Joy

from checks_common import Recorder
from surgsync.sim import ground_truth

MS = 1_000_000
#: Recorded at least this long, and on until each PSM's trajectory has crossed the tissue plane
#: MIN_CROSSINGS times (the trajectory is a function of the clock, so a fixed window would hold two
#: crossings on one run and none on another).
RECORD_S = 10.0
MIN_CROSSINGS = 3
#: How far ahead the truth is searched for those crossings; a seed without them fails clearly.
LOOKAHEAD_S = 90.0
#: Time after the last needed crossing for its change to arrive.
ARRIVAL_MARGIN_S = 1.0
#: A change is paired with the true crossing at most this long before its arrival stamp (the true
#: crossings are at least 400 ms apart with the default seed, so pairs cannot be confused).
PAIRING_WINDOW_NS = 300 * MS


def changes(messages):
    """(stamp_ns, state) where the bridge's state changed, in order."""
    out, previous = [], None
    for msg, _ in messages:
        state = msg.buttons[0]
        if previous is not None and state != previous:
            out.append((msg.header.stamp.to_nsec(), state))
        previous = state
    return out


def crossing_times_ns(psm, start_ns, count, depth_m, seed, step_ns=5 * MS):
    """The first `count` true crossings after start_ns (to step_ns), from the ground truth."""
    found, t = [], start_ns
    previous = ground_truth.in_contact(psm, t, tissue_depth_m=depth_m, seed=seed)
    while len(found) < count and t < start_ns + LOOKAHEAD_S * 1e9:
        t += step_ns
        state = ground_truth.in_contact(psm, t, tissue_depth_m=depth_m, seed=seed)
        if state != previous:
            found.append(t)
        previous = state
    return found


class ContactFromSimulator(unittest.TestCase):
    def test_bridge_changes_are_the_true_crossings(self):
        psms = rospy.get_param("/contact_bridge/psms")
        depth_m = rospy.get_param("/dvrk_sim/tissue_depth_m")
        seed = rospy.get_param("/dvrk_sim/seed")
        recorders = {psm: Recorder(f"/{psm}/contact", Joy) for psm in psms}
        for recorder in recorders.values():
            recorder.wait_for(lambda m: m, "the initial latched state", timeout_s=30)
        start_ns = rospy.Time.now().to_nsec()
        end_ns = start_ns + int(RECORD_S * 1e9)
        for psm in psms:
            crossings = crossing_times_ns(psm, start_ns, MIN_CROSSINGS, depth_m, seed)
            self.assertEqual(len(crossings), MIN_CROSSINGS,
                             f"{psm}: the trajectory crosses the tissue plane {len(crossings)} times in "
                             f"{LOOKAHEAD_S} s (seed {seed}): pick a seed with contact")
            end_ns = max(end_ns, crossings[-1] + int(ARRIVAL_MARGIN_S * 1e9))
        while rospy.Time.now().to_nsec() < end_ns and not rospy.is_shutdown():
            time.sleep(0.1)  # the recording window itself: its end comes from the truth above
        for psm, recorder in recorders.items():
            seen = [c for c in changes(list(recorder.messages)) if c[0] <= end_ns]
            self.assertGreaterEqual(len(seen), 2, f"{psm}: {len(seen)} contact changes for "
                                    f"{MIN_CROSSINGS} true crossings in {(end_ns - start_ns) / 1e9:.1f} s")
            # From the first change on the bridge is in step with the simulator (before it, its
            # state is initial_contact, which the dVRK cannot confirm).
            lo = seen[0][0] - PAIRING_WINDOW_NS
            lo -= lo % MS  # the simulator samples on whole milliseconds: same grid as its events
            truth = [ground_truth.in_contact(psm, t, tissue_depth_m=depth_m, seed=seed)
                     for t in range(lo, end_ns, MS)]
            crossings = [(lo + i * MS, int(truth[i])) for i in range(1, len(truth)) if truth[i] != truth[i - 1]]
            # Every change pairs with the latest true crossing before its stamp, to the same state...
            paired = []
            for stamp, state in seen:
                before = [c for c in crossings if stamp - PAIRING_WINDOW_NS <= c[0] <= stamp]
                self.assertTrue(before, f"{psm}: change to {state} at {stamp} with no true crossing before it")
                self.assertEqual(before[-1][1], state, f"{psm}: change at {stamp} to the wrong state")
                paired.append(before[-1][0])
            self.assertEqual(len(set(paired)), len(paired), f"{psm}: two changes for one crossing")
            # ...and every true crossing after the first change (and not too near the end) was seen.
            missed = [c for c in crossings if seen[0][0] < c[0] < end_ns - PAIRING_WINDOW_NS and c[0] not in paired]
            self.assertEqual(missed, [], f"{psm}: true crossings without a bridge change")

if __name__ == "__main__":
    rospy.init_node("contact_sim_checks")
    rostest.rosrun("surgsync", "contact_sim", ContactFromSimulator)
