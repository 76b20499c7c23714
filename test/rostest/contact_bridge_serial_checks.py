#!/usr/bin/env python3
"""rostest checks of contact_bridge.py's serial source (contact_bridge_serial.test): a pty plays the
Arduino; the bridge runs as a subprocess so that its exit code can be checked too."""
import os
import unittest

import rospy
import rostest
from sensor_msgs.msg import Joy

from checks_common import Recorder, finish, start_node, stop
from contact_bridge_checks import states

class ContactBridgeSerial(unittest.TestCase):
    def test_threshold_applied_in_the_node(self):
        master_fd, slave_fd = os.openpty()
        port = os.ttyname(slave_fd)
        contact = Recorder("/PSM1/contact", Joy)
        raw = Recorder("/PSM1/contact_raw", Joy)
        proc = start_node("contact_bridge.py", "serial_bridge", "_source:=serial", f"_serial_port:={port}",
                          "_psms:=[PSM1, PSM2]", "_threshold:=200", "_hysteresis:=30")
        try:
            contact.wait_for(lambda m: m, "the initial latched state")
            # Warm-up lines until a raw reading comes through: a rospy publisher drops what it
            # sends before its side of a new connection is up.
            deadline = rospy.Time.now() + rospy.Duration(20)
            while not raw.messages:
                self.assertLess(rospy.Time.now(), deadline, "no raw reading from the bridge")
                os.write(master_fd, b"0,0,0,0,0\n")
                rospy.sleep(0.1)
            with raw.cond:
                raw.messages.clear()
            # channel 1 readings; the firmware's own states (last two columns) are deliberately
            # different: the node's threshold 200 / hysteresis 30 decides.
            lines = ["# surgsync contact_sensor channels=2", "100,150,0,1,0", "200,210,0,0,0",
                     "300,175,0,0,0", "not a line", "400,169,0,1,0", "500,-2,0,0,0"]
            os.write(master_fd, ("\n".join(lines) + "\n").encode())
            raws = raw.wait_for(lambda m: len(m) >= 5, "five raw readings")
            self.assertEqual([m.axes[0] for m, _ in raws], [150.0, 210.0, 175.0, 169.0, -2.0])
            self.assertEqual([m.buttons[0] for m, _ in raws], [1, 0, 0, 1, 0])
            msgs = contact.wait_for(lambda m: states(m) == [0, 1, 0], "contact on, held, then off")
            on = next(m for m, _ in msgs if m.buttons[0] == 1)
            self.assertEqual(on.header.stamp, raws[1][0].header.stamp)  # the 210 line's arrival
            self.assertIsNone(proc.poll(), "bridge exited on a bad line")
        except AssertionError as err:
            raise AssertionError(f"{err}\nbridge output:\n{stop(proc)[1]}") from err
        finally:
            stop(proc)
            os.close(master_fd)
            os.close(slave_fd)

    def test_missing_port_exits_non_zero_with_one_clear_line(self):
        code, output = finish(start_node("contact_bridge.py", "bad_port_bridge", "_source:=serial",
                                         "_serial_port:=/dev/surgsync_no_such_port"))
        self.assertEqual(code, 1, output)
        self.assertIn("cannot open serial port /dev/surgsync_no_such_port", output)
        self.assertNotIn("Traceback", output)

    def test_bad_parameter_exits_non_zero(self):
        code, output = finish(start_node("contact_bridge.py", "bad_param_bridge", "_source:=usb"))
        self.assertEqual(code, 1, output)
        self.assertIn("~source must be 'dvrk' or 'serial'", output)
        self.assertNotIn("Traceback", output)


if __name__ == "__main__":
    rospy.init_node("contact_bridge_serial_checks")
    rostest.rosrun("surgsync", "contact_bridge_serial", ContactBridgeSerial)
