#!/usr/bin/env python3
"""Checks of reliability_stop.test: every way of stopping both recorders, at random moments.

One round per stop method; in each, online_recorder and raw_logger record side by side and get the
same stop after a seeded random delay. Output folders start with a clip at index 7 (and the
detached_match output with offline_data/0) holding a sentinel file, which must come out untouched
while the new recordings take the next indices. SIGKILL goes first, so that by the last round its
online clip has long been idle: a copy of it is then finalized with nodes/repair_clip.py, which must
give a clip that validates and whose every frame shows the capture time camera_sim published with
its stamp (the ground truth of the camera publish log).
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

from reliability_common import REPO, output_dirs, start_recorder, wait_for_frames, wait_until
from surgsync.clip import RawClip, errors, schema, validate_clip
from surgsync.clip.reader import frame_indices
from surgsync.clip.repair import IDLE_S
from surgsync.sim.ground_truth import decode_capture_time_ns
from surgsync.sim.publish_log import read_publish_log

ARGS = None
LEFT_TOPIC, RIGHT_TOPIC = "/endoscope/left/image_raw", "/endoscope/right/image_raw"
STOPS = ("SIGKILL", "SIGINT", "SIGTERM", "service", "q")  # q: the key, typed into a pty as stdin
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


def repair_copy(clip_dir, root):
    """A copy of a killed online clip, finalized by nodes/repair_clip.py once the original has been
    idle for the tool's IDLE_S (it refuses a clip that may still be recorded): (copy, result)."""
    def newest_write_s():
        return max(p.stat().st_mtime for p in [clip_dir, *clip_dir.rglob("*")])
    wait_until(lambda: time.time() - newest_write_s() > IDLE_S + 0.5, IDLE_S + 30, f"{clip_dir} idle for {IDLE_S} s")
    copy = root / "online" / clip_dir.name
    shutil.copytree(clip_dir, copy)
    result = subprocess.run([sys.executable, str(REPO / "nodes" / "repair_clip.py"), str(copy)],
                            capture_output=True, text=True, timeout=120)
    return copy, result


class Rounds:
    results = {}
    started = []  # every recorder started, stopped on the way out if a round failed half-way

    @classmethod
    def stop_leftovers(cls):
        for process in cls.started:
            if process.poll() is None:
                process.kill()
                process.wait()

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
            cls.started += processes.values()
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
        killed = cls.results["SIGKILL"]
        killed["repaired_dir"], killed["repair"] = repair_copy(killed["online_dir"], cls.work / "repaired_root")
        stamps = [RawClip(killed["repaired_dir"]).time_syn(i)["images"]["left"]
                  for i in RawClip(killed["repaired_dir"]).indices]

        def publish_log_covers_the_clip():  # camera_sim flushes it every rate_log_period_s
            log = read_publish_log(ARGS.camera_publish_log)
            return log if stamps and log.topic_records(LEFT_TOPIC)["stamp_ns"].max() >= max(stamps) else None
        cls.camera_log = wait_until(publish_log_covers_the_clip, 30, "the camera publish log covers the killed clip")


class StopChecks(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        try:
            Rounds.run()
        finally:
            Rounds.stop_leftovers()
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

    def test_repair_clip_finalizes_the_killed_clip_keeping_every_complete_frame(self):
        """repair_clip.py on the killed online clip: exit 0, a clip that validates, no in-progress
        marker, every complete frame kept (in left-stamp order, renumbered from 0) and nothing else."""
        outcome = self.results["SIGKILL"]
        repair = outcome["repair"]
        self.assertEqual(repair.returncode, 0, repair.stdout + repair.stderr)
        repaired = outcome["repaired_dir"]
        self.assertEqual(errors(validate_clip(repaired)), [], repair.stdout)
        self.assertFalse((repaired / schema.IN_PROGRESS_MARKER).exists())
        killed = RawClip(outcome["online_dir"])
        complete = sorted(killed.time_syn(i)["images"]["left"] for i in complete_frames(outcome["online_dir"]))
        clip = RawClip(repaired)
        self.assertEqual(clip.indices, list(range(len(clip))))
        self.assertEqual([clip.time_syn(i)["images"]["left"] for i in clip.indices], complete)
        report = json.loads((repaired / "recording_report.json").read_text())
        self.assertTrue(report["cut_short"], report)

    def test_every_frame_of_the_repaired_clip_shows_its_stamps_true_capture_time(self):
        """Ground truth: each kept frame's left and right images decode to the time code camera_sim
        drew into the frame it published with that stamp (publish log), so no frame kept another
        frame's pixels or stamp through the kill and the renumbering."""
        clip = RawClip(self.results["SIGKILL"]["repaired_dir"])
        self.assertGreater(len(clip), 5)
        # header.stamp = capture time + stereo_latency_ms + a jitter up to stereo_jitter_ms
        latest_ns = (rospy.get_param("/camera_sim/stereo_latency_ms") + rospy.get_param("/camera_sim/stereo_jitter_ms")) * 1e6
        for index in clip.indices:
            images = clip.time_syn(index)["images"]
            for camera, topic in (("left", LEFT_TOPIC), ("right", RIGHT_TOPIC)):
                pixel_ns = decode_capture_time_ns(clip.read_image(camera, index))
                # FrameTruthError names the frame when the time code is not the one published with the stamp
                truth_ns = Rounds.camera_log.true_capture_ns(topic, images[camera], pixel_ns=pixel_ns)
                self.assertTrue(0 <= images[camera] - truth_ns <= latest_ns + 1000,
                                f"frame {index} {camera}: stamped {(images[camera] - truth_ns) / 1e6:.3f} ms after capture")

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
    parser.add_argument("--camera-publish-log", required=True)
    ARGS, _ = parser.parse_known_args(rospy.myargv(sys.argv)[1:])
    rostest.rosrun("surgsync", "reliability_stop", StopChecks, sys.argv)


if __name__ == "__main__":
    main()
