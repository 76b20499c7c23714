#!/usr/bin/env python3
"""Bad configuration for both recorders (run by reliability_bad_config.test).

Each case runs the recorder executable of this workspace with private parameters on the command
line (or a launch file loading a YAML file that does not parse) and asserts: non-zero exit, one
FATAL line with the expected message, no Python/C++ traceback, and an empty data root afterwards.
"""
import os
import pathlib
import subprocess
import sys
import tempfile
import textwrap
import unittest

import rostest
from catkin.find_in_workspaces import find_in_workspaces

RECORDERS = ("online_recorder", "raw_logger")
# case -> (recorders it applies to, parameters, text the FATAL line must contain)
CASES = {
    "unknown_arm": (RECORDERS, ["_arms:=PSM1 PSM7"], "unknown arm 'PSM7'"),
    "duplicate_arm": (RECORDERS, ["_arms:=PSM1 PSM1"], "PSM1"),
    "contact_arm_not_recorded": (RECORDERS, ["_arms:=PSM1 ECM", "_contact_arms:=PSM2"], "PSM2"),
    "negative_duration": (RECORDERS, ["_duration_s:=-1"], "~duration_s must be >= 0"),
    # the name before the rename still works (deprecated, warned)
    "negative_duration_old_name": (RECORDERS, ["_duration:=-1"], "~duration_s must be >= 0"),
    "calibration_dir_without_files": (RECORDERS, ["_calibration_dir:={empty_dir}"], "has no left.yaml"),
    "missing_hand_eye_dir": (RECORDERS, ["_hand_eye_dir:={empty_dir}/nowhere"], "~hand_eye_dir"),
    "bad_case_type": (RECORDERS, ["_case_type:=Surgery"], "~case_type 'Surgery'"),
    "bad_tools_entry": (RECORDERS, ["_tools:=Large_Needle_Driver"], "~tools entry"),
    "data_root_is_a_file": (RECORDERS, ["_data_root:={blocker}/clips"], "is not a directory"),
    "bad_codec": (("raw_logger",), ["_codec:=h264"], "~codec 'h264' is unknown"),
    "jpeg_quality_zero": (("raw_logger",), ["_jpeg_quality:=0"], "~jpeg_quality must be in 1..100"),
    "flush_period_zero": (("raw_logger",), ["_flush_period_ms:=0"], "~flush_period_ms must be in (0, 100]"),
    "flush_period_too_long": (("raw_logger",), ["_flush_period_ms:=500"], "~flush_period_ms must be in (0, 100]"),
    "queue_size_zero": (("raw_logger",), ["_queue_size:=0"], "~queue_size must be at least 1"),
    "negative_side_tolerance": (("online_recorder",), ["_side_tolerance_ms:=-1"], "~side_tolerance_ms"),
    "zero_writer_threads": (("online_recorder",), ["_writer_threads:=0"], "~writer_threads"),
    "bad_png_encoder": (("online_recorder",), ["_png_encoder:=zlib"], "~png_encoder"),
}
MALFORMED_CALIBRATION = "image_width: [640\nimage_height: 480\n"


def executable(name):
    found = find_in_workspaces(project="surgsync", path=name, search_dirs=["libexec"])
    if not found:
        raise AssertionError(f"{name} is not built in this workspace")
    return found[0]


def assert_refused(test, output, returncode, message, data_root):
    test.assertNotEqual(returncode, 0, output)
    fatal_lines = [line for line in output.splitlines() if "FATAL" in line]
    test.assertEqual(len(fatal_lines), 1, output)
    test.assertIn(message, fatal_lines[0])
    test.assertNotIn("Traceback", output)
    test.assertNotIn("terminate called", output)  # an uncaught C++ exception
    test.assertFalse(data_root.exists(), f"a refused configuration created {data_root}:\n{output}")


class BadConfiguration(unittest.TestCase):
    def setUp(self):
        self.tmp = pathlib.Path(tempfile.mkdtemp(prefix="surgsync_bad_config_"))
        self.data_root = self.tmp / "clips"
        (self.tmp / "empty").mkdir()
        (self.tmp / "a_file").write_text("not a folder")

    def run_recorder(self, recorder, args, case):
        fill = {"empty_dir": self.tmp / "empty", "blocker": self.tmp / "a_file"}
        args = [arg.format(**fill) for arg in args]
        data_root_args = [] if any(a.startswith("_data_root:=") for a in args) else [f"_data_root:={self.data_root}"]
        # One node name per case: private parameters of one case stay on the master.
        command = [executable(recorder), *data_root_args, *args, "_duration_s:=3" if "_duration" not in str(args) else "",
                   f"__name:={recorder}_{case}"]
        result = subprocess.run([c for c in command if c], capture_output=True, text=True, timeout=60)
        return result.returncode, result.stdout + result.stderr

    def check(self, recorder, case):
        _, args, message = CASES[case]
        returncode, output = self.run_recorder(recorder, args, case)
        data_root = self.tmp / "a_file" / "clips" if case == "data_root_is_a_file" else self.data_root
        assert_refused(self, output, returncode, message, data_root)
        if case == "data_root_is_a_file":
            self.assertFalse(self.data_root.exists())

    def check_malformed_calibration(self, recorder):
        calibration = self.tmp / "calibration"
        calibration.mkdir()
        for name in ("left.yaml", "right.yaml"):
            (calibration / name).write_text(MALFORMED_CALIBRATION)
        returncode, output = self.run_recorder(recorder, [f"_calibration_dir:={calibration}"], "bad_calibration")
        assert_refused(self, output, returncode, "left.yaml", self.data_root)

    def check_malformed_parameter_file(self, recorder):
        """A config YAML that does not parse: roslaunch refuses before the recorder starts."""
        bad = self.tmp / "recorder.yaml"
        bad.write_text("arms: [PSM1, PSM2\ntolerance_ms: 10\n")
        launch = self.tmp / "bad.launch"
        launch.write_text(textwrap.dedent(f"""\
            <launch>
              <node pkg="surgsync" type="{recorder}" name="{recorder}_bad_yaml" required="true">
                <rosparam command="load" file="{bad}"/>
                <param name="data_root" value="{self.data_root}"/>
              </node>
            </launch>"""))
        result = subprocess.run(["roslaunch", str(launch)], capture_output=True, text=True, timeout=90,
                                env=dict(os.environ, ROS_LOG_DIR=str(self.tmp / "log")))
        output = result.stdout + result.stderr
        self.assertNotEqual(result.returncode, 0, output)
        self.assertIn(str(bad), output)
        self.assertNotIn("Traceback (most recent call last)", output)
        self.assertFalse(self.data_root.exists())


for _case, (_recorders, _, _) in CASES.items():
    for _recorder in _recorders:
        setattr(BadConfiguration, f"test_{_recorder}_{_case}", lambda self, r=_recorder, c=_case: self.check(r, c))
for _recorder in RECORDERS:
    setattr(BadConfiguration, f"test_{_recorder}_malformed_parameter_file",
            lambda self, r=_recorder: self.check_malformed_parameter_file(r))
    setattr(BadConfiguration, f"test_{_recorder}_malformed_calibration_file",
            lambda self, r=_recorder: self.check_malformed_calibration(r))

if __name__ == "__main__":
    rostest.rosrun("surgsync", "reliability_bad_config", BadConfiguration, sys.argv)
