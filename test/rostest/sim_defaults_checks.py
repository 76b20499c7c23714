#!/usr/bin/env python3
"""rostest node for sim_defaults.test: the simulator nodes' C++ defaults equal config/sim.yaml,
key for key (the recorders' are checked without a master by the gtest test_config_defaults)."""
import pathlib
import time
import unittest

import rospy
import rostest
import yaml

SIM_YAML = pathlib.Path(__file__).resolve().parents[2] / "config" / "sim.yaml"
WAIT_S = 40.0  # both nodes read every parameter in configure(), within a second or two of start


def _private_params(node):
    names = [n for n in rospy.get_param_names() if n.startswith(f"/{node}/")]
    return {n[len(node) + 2:]: rospy.get_param(n) for n in names}


class SimDefaults(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("sim_defaults_checks")
        cls.expected = yaml.safe_load(SIM_YAML.read_text())
        deadline = time.monotonic() + WAIT_S
        while time.monotonic() < deadline:
            if all(set(cls.expected[node]) <= set(_private_params(node)) for node in ("dvrk_sim", "camera_sim")):
                break
            time.sleep(0.5)
        time.sleep(1.0)  # anything read after the last key of the file
        cls.read = {node: _private_params(node) for node in ("dvrk_sim", "camera_sim")}

    def _check(self, node):
        expected, read = self.expected[node], self.read[node]
        self.assertEqual(sorted(set(expected) - set(read)), [], f"{node}: keys of sim.yaml the node does not read")
        self.assertEqual(sorted(set(read) - set(expected)), [], f"{node}: parameters missing from sim.yaml")
        for key, value in expected.items():
            self.assertEqual(read[key], value, f"{node}: sim.yaml has {key}: {value!r}, the C++ default is {read[key]!r}")
            self.assertIs(type(read[key]), type(value), f"{node}: {key} has another type in sim.yaml")

    def test_dvrk_sim_defaults_equal_sim_yaml(self):
        self._check("dvrk_sim")

    def test_camera_sim_defaults_equal_sim_yaml(self):
        self._check("camera_sim")


if __name__ == "__main__":
    rostest.rosrun("surgsync", "sim_defaults", SimDefaults)
