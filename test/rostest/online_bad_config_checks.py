#!/usr/bin/env python3
"""online_recorder refuses a bad configuration: one FATAL line naming the parameter, a non-zero
exit, and nothing created under data_root (run by rostest, which provides the master)."""
import pathlib
import subprocess
import sys
import tempfile
import unittest

import rostest
from catkin.find_in_workspaces import find_in_workspaces

CASES = {
    "unknown_arm": (["_arms:=PSM1 PSM7"], "unknown arm 'PSM7'"),
    "zero_tolerance": (["_tolerance_ms:=0"], "~tolerance_ms must be > 0"),
    "negative_tolerance": (["_tolerance_ms:=-5"], "~tolerance_ms must be > 0"),
    "bad_png_level": (["_png_compression:=12"], "~png_compression must be in 0..9"),
    "bad_skill_level": (["_skill_level:=novice"], "~skill_level 'novice' is not one of"),
    "bad_dataset": (["_dataset:=offline_data"], "~dataset 'offline_data' must be a folder name"),
    "bad_image_transport": (["_image_transport:=theora"], "~image_transport 'theora' is unknown"),
    "bad_side_image_transport": (["_side_image_transport:=png"], "~side_image_transport 'png' is unknown"),
}


def recorder_executable():
    # The devel space of the workspace under test (rosrun would also see other workspaces).
    found = find_in_workspaces(project="surgsync", path="online_recorder", search_dirs=["libexec"])
    if not found:
        raise AssertionError("online_recorder is not built in this workspace")
    return found[0]


def run_recorder(args, data_root, case):
    # A node name per case: private parameters set by one case stay on the master.
    command = [recorder_executable(), f"_data_root:={data_root}", *args,
               f"__name:=online_recorder_{case}"]
    return subprocess.run(command, capture_output=True, text=True, timeout=60)


class BadConfiguration(unittest.TestCase):
    def check(self, name):
        args, message = CASES[name]
        with tempfile.TemporaryDirectory() as tmp:
            data_root = pathlib.Path(tmp) / "clips"
            result = run_recorder(args, data_root, name)
            output = result.stdout + result.stderr
            self.assertNotEqual(result.returncode, 0, output)
            fatal_lines = [line for line in output.splitlines() if "FATAL" in line]
            self.assertEqual(len(fatal_lines), 1, output)
            self.assertIn(message, fatal_lines[0])
            self.assertNotIn("Traceback", output)
            self.assertFalse(data_root.exists(), "a refused configuration created the data root")

    def test_unwritable_data_root(self):
        with tempfile.TemporaryDirectory() as tmp:
            blocker = pathlib.Path(tmp) / "a_file"
            blocker.write_text("not a folder")
            result = run_recorder([], blocker / "clips", "unwritable")
            output = result.stdout + result.stderr
            self.assertNotEqual(result.returncode, 0, output)
            self.assertIn("~data_root", output)
            self.assertIn("is not a directory", output)


for _name in CASES:
    setattr(BadConfiguration, f"test_{_name}", lambda self, n=_name: self.check(n))

if __name__ == "__main__":
    rostest.rosrun("surgsync", "online_bad_config", BadConfiguration, sys.argv)
