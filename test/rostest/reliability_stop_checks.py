#!/usr/bin/env python3
"""Checks of reliability_stop.test: every way of stopping both recorders, at random moments.

One round per stop method; in each, online_recorder and raw_logger record side by side and get the
same stop after a seeded random delay. Output folders start with a clip at index 7 (and the
detached_match output with offline_data/0) holding a sentinel file, which must come out untouched
while the new recordings take the next indices.
"""
import argparse
import json
import os
import pathlib
import pty
import random
import shutil
import signal
import subprocess
import sys
import time
import unittest

import cv2
import rospy
import rostest
from sensor_msgs.msg import Image
from std_srvs.srv import Trigger

from reliability_common import REPO, output_dirs, start_recorder, wait_for_frames
from surgsync.clip import RawClip, errors, schema, validate_clip
from surgsync.clip.reader import frame_indices

ARGS = None
STOPS = ("SIGINT", "SIGTERM", "service", "q", "SIGKILL")  # q: the key, typed into a pty as stdin
SENTINEL = "do_not_touch.txt"
PRE_EXISTING_INDEX = 7
# After SIGKILL an online clip is unfinished: these findings are expected, nothing else.
KILLED_CLIP_FINDINGS = {"E_IN_PROGRESS", "E_INDEX_GAP", "E_INDEX_MISMATCH", "E_PARTIAL_FILE"}
PER_FRAME_FOLDERS = ("time_syn", "image/left", "image/right", "kinematic/PSM1", "kinematic/PSM2",
                     "kinematic/ECM", "annotation/contact_detection")


def plant_sentinel(folder):
    folder.mkdir(parents=True)
    (folder / SENTINEL).write_text(str(folder))


def complete_frames(clip_dir):
    """Indices present in every per-frame folder of a (possibly unfinished) online clip."""
    sets = [set(frame_indices(clip_dir / folder)) for folder in PER_FRAME_FOLDERS]
    return sorted(set.intersection(*sets))


def deliver(stop, process, name, terminal):
    if stop == "q":
        os.write(terminal, b"q")
    elif stop == "service":
        rospy.wait_for_service(f"/{name}/stop", timeout=30)
        response = rospy.ServiceProxy(f"/{name}/stop", Trigger)()
        assert response.success, response.message
    else:
        os.kill(process.pid, getattr(signal, stop))


def detached_match(raw_dir, out):
    return subprocess.run([sys.executable, str(REPO / "nodes" / "detached_match.py"), str(raw_dir), "--out", str(out),
                           "--fps", "10", "--workers", "1", "--no-progress"], capture_output=True, text=True,
                          timeout=120)


class Rounds:
    results = {}

    @classmethod
    def run(cls):
        rospy.init_node("reliability_stop_checks")
        rospy.wait_for_message("/endoscope/left/image_raw", Image, timeout=60)
        cls.work = pathlib.Path(ARGS.work)
        shutil.rmtree(cls.work, ignore_errors=True)
        cls.roots = {"online": cls.work / "online_root", "offline": cls.work / "offline_root"}
        plant_sentinel(cls.roots["online"] / "online" / str(PRE_EXISTING_INDEX))
        plant_sentinel(cls.roots["offline"] / "offline_raw" / str(PRE_EXISTING_INDEX))
        cls.matched_root = cls.work / "matched"
        plant_sentinel(cls.matched_root / "offline_data" / "0")
        rng = random.Random(ARGS.seed)
        for number, stop in enumerate(STOPS):
            delay_s = rng.uniform(0.3, 2.5)
            common = ["_contact:=false", "_status_period:=5"]
            names = {kind: f"{kind}_{stop.lower()}" for kind in cls.roots}
            existing = {kind: output_dirs(kind, root) for kind, root in cls.roots.items()}
            terminals = {kind: pty.openpty() for kind in cls.roots}  # (controller, recorder's stdin)
            processes = {kind: start_recorder(kind, names[kind], cls.roots[kind], *common, log_dir=cls.work,
                                              stdin=terminals[kind][1])
                         for kind in cls.roots}
            for kind, process in processes.items():
                wait_for_frames(kind, cls.roots[kind], 30, process=process, existing=existing[kind])
            time.sleep(delay_s)
            for kind, process in processes.items():
                deliver(stop, process, names[kind], terminals[kind][0])
            outcome = {"delay_s": delay_s}
            for kind, process in processes.items():
                outcome[f"{kind}_rc"] = process.wait(timeout=60)
                outcome[f"{kind}_dir"] = output_dirs(kind, cls.roots[kind])[-1]
                outcome[f"{kind}_log"] = process.log_path.read_text()
            for controller, recorder_side in terminals.values():
                os.close(controller)
                os.close(recorder_side)
            outcome["match"] = detached_match(outcome["offline_dir"], cls.matched_root)
            cls.results[stop] = outcome
            print(f"reliability_stop: {stop} after {delay_s:.2f} s: online rc {outcome['online_rc']}, "
                  f"logger rc {outcome['offline_rc']}, detached_match rc {outcome['match'].returncode}")


class StopChecks(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        Rounds.run()
        cls.results = Rounds.results

    def test_clean_stops_leave_a_valid_online_clip(self):
        for stop in ("SIGINT", "SIGTERM", "service", "q"):
            outcome = self.results[stop]
            clip = outcome["online_dir"]
            self.assertEqual(outcome["online_rc"], 0, f"{stop}: {outcome['online_log'][-2000:]}")
            self.assertEqual(errors(validate_clip(clip)), [], stop)
            self.assertGreater(len(RawClip(clip)), 5, stop)
            report = json.loads((clip / "recording_report.json").read_text())
            self.assertIn({"service": "stop", "q": "q key"}.get(stop, stop), report["stop_reason"])
            self.assertEqual(report["packets_written"], len(RawClip(clip)))

    def test_sigkill_leaves_an_online_clip_marked_unfinished_whose_complete_frames_read_back(self):
        outcome = self.results["SIGKILL"]
        clip_dir = outcome["online_dir"]
        self.assertEqual(outcome["online_rc"], -signal.SIGKILL)
        self.assertTrue((clip_dir / schema.IN_PROGRESS_MARKER).exists(), "a killed clip looks finished")
        frames = complete_frames(clip_dir)
        self.assertGreater(len(frames), 5)
        clip = RawClip(clip_dir)
        for index in frames:
            clip.time_syn(index)
            for arm in ("PSM1", "PSM2", "ECM"):
                clip.kinematics(arm, index)
            for camera in ("left", "right"):
                image = cv2.imread(str(clip.image_path(camera, index)))
                self.assertIsNotNone(image, f"frame {index} {camera}: not a whole PNG")
        codes = {issue.code for issue in errors(validate_clip(clip_dir))}
        self.assertLessEqual(codes, KILLED_CLIP_FINDINGS)

    def test_sigkill_leaves_the_calibration_in_the_online_clip(self):
        """camera_calibration/ is written as soon as both camera_info messages have arrived, so a
        killed clip has it (the validator finds no E_CALIBRATION)."""
        clip_dir = self.results["SIGKILL"]["online_dir"]
        for name in ("left.yaml", "right.yaml", "stereo_calib_params.json"):
            self.assertTrue((clip_dir / "camera_calibration" / name).is_file(), name)
        self.assertNotIn("E_CALIBRATION", {issue.code for issue in errors(validate_clip(clip_dir))})

    def test_detached_match_recovers_every_raw_log(self):
        for stop, outcome in self.results.items():
            match = outcome["match"]
            output = match.stdout + match.stderr
            expected_rc = -signal.SIGKILL if stop == "SIGKILL" else 0
            self.assertEqual(outcome["offline_rc"], expected_rc, f"{stop}: {outcome['offline_log'][-2000:]}")
            self.assertEqual(match.returncode, 0, f"{stop}: {output}")
            self.assertNotIn("Traceback", output)
            clip = pathlib.Path(output.split(" -> ")[1].split(" ")[0])
            self.assertEqual(errors(validate_clip(clip)), [], stop)
            report = json.loads((clip / "match_report.json").read_text())
            self.assertEqual(report["clean_stop"], stop != "SIGKILL", stop)
            if stop == "SIGKILL":
                self.assertIn("did not stop cleanly", output)
            else:
                self.assertTrue((outcome["offline_dir"] / "meta" / "end_times.json").is_file(), stop)

    def test_existing_clips_are_never_overwritten(self):
        for kind, folder in (("online", "online"), ("offline", "offline_raw")):
            taken = [int(p.name) for p in output_dirs(kind, Rounds.roots[kind])]
            self.assertEqual(taken, list(range(PRE_EXISTING_INDEX, PRE_EXISTING_INDEX + len(STOPS) + 1)), kind)
            sentinel = Rounds.roots[kind] / folder / str(PRE_EXISTING_INDEX)
            self.assertEqual(sorted(p.name for p in sentinel.iterdir()), [SENTINEL], kind)
        matched = Rounds.matched_root / "offline_data"
        self.assertEqual(sorted(p.name for p in (matched / "0").iterdir()), [SENTINEL])
        self.assertEqual(sorted(int(p.name) for p in matched.iterdir()), list(range(len(STOPS) + 1)))


def main():
    global ARGS
    parser = argparse.ArgumentParser()
    parser.add_argument("--work", required=True)
    parser.add_argument("--seed", type=int, default=20261213)
    ARGS, _ = parser.parse_known_args(rospy.myargv(sys.argv)[1:])
    rostest.rosrun("surgsync", "reliability_stop", StopChecks, sys.argv)


if __name__ == "__main__":
    main()
