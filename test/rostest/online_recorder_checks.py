#!/usr/bin/env python3
"""Checks of a clip recorded by online_recorder from the simulator (run by rostest).

--mode record: the recorder stops itself (~duration); the clip must follow the raw clip format,
    every frame's kinematic and image stamps must be the true nearest published samples (the
    simulators' publish logs), each kinematic sample within the tolerance of the frame's true
    capture time (decoded from the time code in the written left PNG), and the report's latency
    summary must equal the one recomputed from the files.
--mode sigint: the test stops the recorder with SIGINT while its writer queue is loaded; every
    admitted packet must be written (or counted as a queue-overflow drop) and no partial frame
    may remain.
"""
import argparse
import json
import os
import pathlib
import signal
import sys
import tempfile
import time
import unittest
import xmlrpc.client

import h5py
import numpy as np
import rosgraph
import rospy
import rostest

from surgsync.clip import hdf5 as clip_hdf5
from surgsync.clip import validate as clip_validate
from surgsync.clip.reader import RawClip
from surgsync.clip.schema import KINEMATIC_TOPICS, stamp_from_dict
from surgsync.sim import ground_truth
from surgsync.sim.publish_log import read_publish_log

ARGS = None
# KINEMATIC_TOPICS key -> dVRK topic suffix (from the topic table, clip/topics.py)
TOPIC_SUFFIX = {key: row.suffix for key, row in KINEMATIC_TOPICS.items()}


def wait_for_finished_clip(data_root: pathlib.Path, started_wall_s: float, timeout_s: float) -> pathlib.Path:
    """The newest clip under data_root/online whose report was written after started_wall_s."""
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        for clip in sorted((data_root / "online").glob("*"), key=lambda p: -int(p.name) if p.name.isdigit() else 0):
            report = clip / "recording_report.json"
            if report.exists() and report.stat().st_mtime >= started_wall_s \
                    and not (clip / ".recording_in_progress").exists():
                return clip
        time.sleep(0.5)
    raise AssertionError(f"no finished clip under {data_root}/online within {timeout_s} s")


def partial_files(clip: pathlib.Path):
    return [p for p in clip.rglob("*") if p.name.endswith(".tmp")]


def frame_latencies_ms(clip: RawClip):
    """topic id -> list of |stamp - left stamp| in ms, recomputed from time_syn (as the report does)."""
    out = {}
    for index in clip.indices:
        ts = clip.time_syn(index)
        left = ts["images"]["left"]
        for stream, stamp in ts["images"].items():
            if stream != "left":
                out.setdefault(stream, []).append(abs(stamp - left) / 1e6)
        for arm, topics in ts["kinematics"].items():
            for key, stamp in topics.items():
                out.setdefault(f"{arm}/{TOPIC_SUFFIX[key]}", []).append(abs(stamp - left) / 1e6)
    return out


class OnlineRecorderClip(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("online_recorder_checks", anonymous=True)
        cls.started_wall_s = time.time() - 1.0
        cls.data_root = pathlib.Path(ARGS.data_root)
        cls.before_waiting()
        cls.clip_path = wait_for_finished_clip(cls.data_root, cls.started_wall_s, ARGS.timeout)
        cls.clip = RawClip(cls.clip_path)
        cls.report = json.loads((cls.clip_path / "recording_report.json").read_text())

    @classmethod
    def before_waiting(cls):
        """What the test does to the running recorder before its clip is finished."""

    @classmethod
    def stop_with_sigint(cls):
        master = rosgraph.Master("/online_recorder_checks")
        deadline = time.time() + ARGS.timeout
        while True:
            try:
                api = master.lookupNode("/online_recorder")
                break
            except (rosgraph.MasterError, OSError):
                if time.time() > deadline:
                    raise AssertionError("online_recorder never registered with the master")
                time.sleep(0.2)
        _, _, pid = xmlrpc.client.ServerProxy(api).getPid("/online_recorder_checks")
        # Record under load until the writer queue is deep, then interrupt.
        time.sleep(ARGS.stop_after)
        os.kill(pid, signal.SIGINT)

    def test_clip_is_valid_raw_clip(self):
        issues = clip_validate.errors(clip_validate.validate_clip(self.clip_path))
        self.assertEqual(issues, [], "\n".join(map(str, issues)))
        self.assertGreater(len(self.clip), 0)
        self.assertEqual(self.clip.indices, list(range(len(self.clip))))
        self.assertEqual(partial_files(self.clip_path), [])

    def test_report_counts_match_the_files(self):
        r = self.report
        self.assertEqual(r["frames"], len(self.clip))
        self.assertEqual(r["packets_written"], len(self.clip))
        # Nothing admitted is lost silently: written + counted queue drops + failed writes.
        self.assertEqual(r["packets_admitted"],
                         r["packets_written"] + r["drops"]["queue_overflow"] + r["drops"]["write_failed"])
        self.assertEqual(r["drops"]["write_failed"], 0)
        # Nothing after the cut-off stamp taken at the stop request.
        last_left = self.clip.time_syn(self.clip.indices[-1])["images"]["left"]
        self.assertLessEqual(last_left, r["cutoff_ns"])

    def test_report_latency_matches_the_files(self):
        latencies = frame_latencies_ms(self.clip)
        per_topic = self.report["latency_ms"]["per_topic"]
        self.assertEqual(set(per_topic), set(latencies))
        for topic, values in latencies.items():
            got = per_topic[topic]
            self.assertEqual(got["count"], len(values), topic)
            for key, expected in (("mean_ms", np.mean(values)), ("std_ms", np.std(values)),
                                  ("median_ms", np.median(values)), ("p99_ms", np.percentile(values, 99)),
                                  ("max_ms", np.max(values))):
                self.assertAlmostEqual(got[key], expected, places=6, msg=f"{topic} {key}")
        every = np.concatenate([np.asarray(v) for v in latencies.values()])
        self.assertAlmostEqual(self.report["latency_ms"]["all_topics"]["mean_ms"], float(np.mean(every)), places=6)
        tolerance_ms = self.report["settings"]["tolerance_ms"]
        for topic, values in latencies.items():
            limit = self.report["settings"]["side_tolerance_ms"] if topic == "side" else tolerance_ms
            self.assertLessEqual(max(values), limit, topic)

    def test_json_fields(self):
        arms = self.report["settings"]["arms"]
        for index in (0, len(self.clip) - 1):
            for arm in arms:
                record = json.loads((self.clip_path / "kinematic" / arm / f"{index}.json").read_text())
                element = record[0]
                measured = element["arm"]["measured_data"]
                self.assertEqual(set(measured), {"measured_js", "measured_cp", "measured_cv", "local_measured_cp"})
                self.assertEqual(len(measured["measured_cp"]["orientation"]), 4)
                self.assertEqual(len(measured["measured_cp"]["velocity"]), 6)
                self.assertEqual(set(element["arm"]["setpoint_data"]), {"setpoint_js", "setpoint_cp"})
                if arm.startswith("PSM"):
                    self.assertEqual(len(element["jaw"]["measured_data"]["position"]), 1)
                    self.assertGreater(element["measured_frequency"], 0.0)
                else:
                    self.assertNotIn("jaw", element)
            contact = self.clip.contact(index)
            self.assertIn(contact["PSM1"], (0, 1))
            self.assertIn(contact["PSM2"], (0, 1))
            self.assertIsNone(self.clip.phase(index))
            self.assertIsNone(self.clip.step(index))
        meta = self.clip.meta()
        self.assertEqual(meta["user_id"], "7")
        self.assertEqual(meta["operator_skill_level"], "Novice")
        self.assertEqual(meta["tool"]["PSM1"], "Large_Needle_Driver")
        self.assertEqual(meta["failure"], [])
        self.assertEqual(len(self.clip.hand_eye_files()), 6)
        left = self.clip.camera_calibration("left")
        image = self.clip.read_image("left", 0)
        self.assertEqual((left.width, left.height), (image.shape[1], image.shape[0]))
        self.assertGreater(self.clip.camera_calibration("right").baseline_m, 0.0)



class OnlineRecorderStoppedBySigint(OnlineRecorderClip):
    """SIGINT while the writers are behind (--mode sigint)."""

    @classmethod
    def before_waiting(cls):
        cls.stop_with_sigint()

    def test_sigint_drained_every_admitted_packet(self):
        r = self.report
        self.assertEqual(r["stop_reason"], "SIGINT")
        # The stop happened under load: packets were still queued and got written afterwards.
        self.assertGreater(r["queued_at_stop"], 0, "the queue was empty at SIGINT: no load")
        self.assertEqual(r["packets_admitted"], len(self.clip) + r["drops"]["queue_overflow"])


class OnlineRecorderGroundTruth(OnlineRecorderClip):
    """Frame content against what the simulators really published (--mode record only)."""

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        time.sleep(1.5)  # the simulators flush their publish logs every rate_log_period_s
        cls.kin_log = read_publish_log(ARGS.dvrk_log)
        cls.cam_log = read_publish_log(ARGS.camera_log)

    def test_kinematics_are_the_true_nearest_samples(self):
        camera_ns = self.report["settings"]["camera_ns"]
        mismatches = []
        for index in self.clip.indices:
            ts = self.clip.time_syn(index)
            left = ts["images"]["left"]
            for arm, topics in ts["kinematics"].items():
                for key, stamp in topics.items():
                    topic = f"/{arm}/{TOPIC_SUFFIX[key]}"
                    nearest = self.kin_log.nearest_stamp_ns(topic, left)
                    if abs(stamp - left) != abs(nearest - left):
                        mismatches.append(f"frame {index} {topic}: {stamp} vs true nearest {nearest}")
            right = self.cam_log.nearest_stamp_ns(f"{camera_ns}/right/image_raw", left)
            if abs(ts["images"]["right"] - left) != abs(right - left):
                mismatches.append(f"frame {index} right image: {ts['images']['right']} vs {right}")
        self.assertEqual(mismatches, [], "\n".join(mismatches[:20]))

    def test_hdf5_export_of_the_recorded_clip_matches_it(self):
        """The toolbox's HDF5 exporter (surgsync.clip.hdf5) on a clip the recorder wrote."""
        out = pathlib.Path(tempfile.mkdtemp()) / "clip.h5"
        clip_hdf5.export_clip(self.clip_path, out)
        with h5py.File(out, "r") as h5:
            self.assertEqual(h5.attrs["format"], b"surgsync-clip-hdf5" if isinstance(h5.attrs["format"], bytes)
                             else "surgsync-clip-hdf5")
            self.assertEqual(h5["image/left"].shape[0], len(self.clip))
            for index in (0, len(self.clip) - 1):
                for camera in ("left", "right", "side"):
                    np.testing.assert_array_equal(h5[f"image/{camera}"][index], self.clip.read_image(camera, index))
                ts = self.clip.time_syn(index)
                self.assertEqual(int(h5["time_syn/left"][index]), ts["images"]["left"])
                self.assertEqual(int(h5["time_syn/PSM1_measured_cp"][index]), ts["kinematics"]["PSM1"]["measured_cp"])
                record = json.loads((self.clip_path / "kinematic" / "PSM2" / f"{index}.json").read_text())[0]
                np.testing.assert_array_equal(h5["kinematic/PSM2/measured_js/position"][index],
                                              record["arm"]["measured_data"]["measured_js"]["position"])
                self.assertEqual(int(h5["annotation/contact_detection/PSM1"][index]), self.clip.contact(index)["PSM1"])

    def test_kinematics_within_tolerance_of_true_capture_time(self):
        tolerance_ns = int(self.report["settings"]["tolerance_ms"] * 1e6)
        for index in self.clip.indices:
            t_c = ground_truth.decode_capture_time_ns(self.clip.read_image("left", index))
            ts = self.clip.time_syn(index)
            # The launch file sets zero capture latency and jitter: the stamp is the capture time,
            # so the written PNG must be the very frame that carried the stamp.
            self.assertEqual(t_c, ts["images"]["left"], f"frame {index}")
            for arm, topics in ts["kinematics"].items():
                for key, stamp in topics.items():
                    self.assertLessEqual(abs(stamp - t_c), tolerance_ns, f"frame {index} {arm} {key}")


def main():
    global ARGS
    parser = argparse.ArgumentParser()
    parser.add_argument("--mode", choices=("record", "sigint"), required=True)
    parser.add_argument("--data-root", required=True)
    parser.add_argument("--dvrk-log", default="")
    parser.add_argument("--camera-log", default="")
    parser.add_argument("--stop-after", type=float, default=4.0)
    parser.add_argument("--timeout", type=float, default=60.0)
    ARGS, _ = parser.parse_known_args(rospy.myargv(sys.argv)[1:])
    case = OnlineRecorderGroundTruth if ARGS.mode == "record" else OnlineRecorderStoppedBySigint
    rostest.rosrun("surgsync", f"online_recorder_{ARGS.mode}", case)


if __name__ == "__main__":
    main()
