#!/usr/bin/env python3
"""rostest checks of contact_bridge.py driven by dVRK-style digital-input events (contact_bridge.test)."""
import unittest

import rospy
import rostest
from sensor_msgs.msg import Joy

from checks_common import WAIT_S, Recorder


def event(value):
    msg = Joy()  # header left empty (stamp 0), as the dVRK may send it
    msg.buttons = [value]
    return msg


def states(messages):
    """Contact states in order with repeats (heartbeats) collapsed."""
    out = []
    for msg, _ in messages:
        if not out or out[-1] != msg.buttons[0]:
            out.append(msg.buttons[0])
    return out


def wait_connected(pub):
    deadline = rospy.Time.now() + rospy.Duration(WAIT_S)
    while pub.get_num_connections() == 0:
        if rospy.Time.now() > deadline:
            raise AssertionError(f"no subscriber on {pub.name}")
        rospy.sleep(0.05)


class ContactBridgeEvents(unittest.TestCase):
    def test_active_high_press_release_and_stamps(self):
        out = Recorder("/PSM1/contact", Joy)
        first = out.wait_for(lambda m: m, "the initial latched state")
        self.assertEqual(first[0][0].buttons[0], 0)
        pub = rospy.Publisher("/IO/IO1/PSM1_contact", Joy, queue_size=10)
        wait_connected(pub)
        sent = rospy.Time.now()
        pub.publish(event(1))
        msgs = out.wait_for(lambda m: m[-1][0].buttons[0] == 1, "contact after a press")
        press, received = next((m, r) for m, r in msgs if m.buttons[0] == 1)
        # Stamped on arrival: after the send, not the event's empty stamp, not after receipt.
        self.assertGreaterEqual(press.header.stamp, sent)
        self.assertLessEqual(press.header.stamp, received)
        self.assertEqual(len(press.buttons), 1)
        self.assertEqual(len(press.axes), 0)
        # Held between events: heartbeats keep saying 1, stamped at publication (increasing).
        held = out.wait_for(lambda m: sum(1 for x, _ in m if x.buttons[0] == 1) >= 4, "heartbeats")
        ones = [m for m, _ in held if m.buttons[0] == 1]
        self.assertTrue(all(a.header.stamp < b.header.stamp for a, b in zip(ones, ones[1:])))
        pub.publish(event(2))  # a click ends at the released level
        out.wait_for(lambda m: m[-1][0].buttons[0] == 0, "no contact after a click")

    def test_burst_keeps_every_change_in_order(self):
        out = Recorder("/PSM2/contact", Joy)
        out.wait_for(lambda m: m, "the initial latched state")
        pub = rospy.Publisher("/IO/IO1/PSM2_contact", Joy, queue_size=100)
        wait_connected(pub)
        burst = [1, 0, 1, 1, 0, 1]
        for value in burst:
            pub.publish(event(value))
        msgs = out.wait_for(lambda m: states(m) == [0, 1, 0, 1, 0, 1], "every change of the burst")
        stamps = [m.header.stamp for m, _ in msgs]
        self.assertEqual(stamps, sorted(stamps), "published stamps went back in time")
        # A bad event is ignored, the state holds.
        pub.publish(event(7))
        rospy.sleep(0.5)
        self.assertEqual(states(out.messages)[-1], 1)

    def test_active_low_polarity(self):
        out = Recorder("/active_low/PSM1/contact", Joy)
        first = out.wait_for(lambda m: m, "the initial latched state")
        self.assertEqual(first[0][0].buttons[0], 1)  # initial_contact: true
        pub = rospy.Publisher("/active_low/IO/PSM1_contact", Joy, queue_size=10)
        wait_connected(pub)
        pub.publish(event(1))  # pressed = output LOW = no contact
        out.wait_for(lambda m: m[-1][0].buttons[0] == 0, "no contact on press")
        pub.publish(event(0))
        out.wait_for(lambda m: m[-1][0].buttons[0] == 1, "contact on release")


if __name__ == "__main__":
    rospy.init_node("contact_bridge_checks")
    rostest.rosrun("surgsync", "contact_bridge_events", ContactBridgeEvents)
