#!/usr/bin/env python3
"""Checks of reliability_faults.test: both recorders under stream faults (see the .test file).

The script publishes the ECM itself (100 Hz, stamps on a 10 ms grid, values a known function of
the stamp) with three faults: a re-sent sample (duplicated stamp), two samples sent in swapped
order, and one sample stamped 1.505 s ahead (a clock jump). It starts online_recorder and
raw_logger at once, stops the side camera process for 1.5 s, then runs detached_match.py, and
asserts on what is on disk against what was published (the simulators' publish logs and its own
list of ECM stamps).
"""
import argparse
import json
import math
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import threading
import time
import unittest
import xmlrpc.client

import numpy as np
import rosgraph
import rospy
import rostest
from geometry_msgs.msg import PoseStamped, TwistStamped
from sensor_msgs.msg import Image, JointState

from surgsync import rawlog
from surgsync.clip import RawClip, errors, validate_clip
from surgsync.clip.schema import KINEMATIC_TOPICS
from surgsync.sim.publish_log import read_publish_log
from reliability_common import REPO, executable

ARGS = None
RECORD_S = 10.0
SIDE_STOP_AT_S, SIDE_STOP_S = 2.5, 1.5
ECM_PERIOD_NS = 10_000_000
ECM_FAULTS_AT_S = {"duplicate": 1.0, "swap": 1.5, "jump": 7.0}  # after the recorders start
JUMP_NS = 1_505_000_000  # lands inside the recording, after the other faults
TOLERANCE_MS, SIDE_TOLERANCE_MS = 10.0, 40.0
TOPIC_SUFFIX = {key: key.replace("local_", "local/").replace("jaw_", "jaw/") for key in KINEMATIC_TOPICS}
ECM_TOPICS = {"measured_js": JointState, "setpoint_js": JointState, "measured_cp": PoseStamped,
              "setpoint_cp": PoseStamped, "local/measured_cp": PoseStamped, "measured_cv": TwistStamped}


def ecm_joints(stamp_ns):
    """ECM joint positions as a function of the stamp: a frame's values tell which sample it used."""
    t_s = stamp_ns * 1e-9
    return [math.sin(0.5 * t_s + j) for j in range(4)]


class FaultyEcm:
    """Publishes the ECM topics at 100 Hz; injects the faults once the recorders run.

    The swapped pair is placed around a coming left image stamp L (predicted from the last one
    received, 30 Hz): grid stamps g <= L < g + 3.5 ms, so g is L's true nearest ECM sample but
    arrives after g + 10 ms."""

    def __init__(self):
        self.publishers = {topic: rospy.Publisher(f"/ECM/{topic}", kind, queue_size=100)
                           for topic, kind in ECM_TOPICS.items()}
        self.regular_ns = []  # every grid stamp published
        self.jumped_ns = []
        self.last_left_ns = None
        self.swap_ns = None  # g, the swapped grid stamp
        self.swap_left_ns = None  # the predicted left stamp it is nearest to
        self.left_sub = rospy.Subscriber("/endoscope/left/image_raw", Image, self.on_left, queue_size=1)
        self.fault_wall_s = {}
        self.faults_from_wall_s = None
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.run, daemon=True)

    def publish(self, stamp_ns):
        stamp = rospy.Time(nsecs=int(stamp_ns))
        for topic, publisher in self.publishers.items():
            message = ECM_TOPICS[topic]()
            message.header.stamp = stamp
            if message.__class__ is JointState:
                message.name = [f"joint_{j}" for j in range(4)]
                message.position = ecm_joints(stamp_ns)
                message.velocity = [0.0] * 4
                message.effort = [0.0] * 4
            elif message.__class__ is PoseStamped:
                message.pose.position.x = ecm_joints(stamp_ns)[0]
                message.pose.orientation.w = 1.0
            publisher.publish(message)

    def on_left(self, image):
        self.last_left_ns = image.header.stamp.to_nsec()

    def pick_swap(self, now_ns):
        period_ns = 1e9 / 30.0
        for k in range(1, 60):
            left_ns = int(self.last_left_ns + k * period_ns)
            grid_ns = left_ns // ECM_PERIOD_NS * ECM_PERIOD_NS
            if grid_ns > now_ns + 50_000_000 and left_ns - grid_ns < 3_500_000:
                return grid_ns, left_ns
        raise AssertionError("no left stamp to place the swapped ECM pair around")

    def due(self, fault):
        if self.faults_from_wall_s is None or fault in self.fault_wall_s:
            return False
        if time.time() - self.faults_from_wall_s >= ECM_FAULTS_AT_S[fault]:
            self.fault_wall_s[fault] = time.time()
            return True
        return False

    def run(self):
        next_ns = (rospy.Time.now().to_nsec() // ECM_PERIOD_NS + 1) * ECM_PERIOD_NS
        while not self.stop.is_set() and not rospy.is_shutdown():
            delay_s = (next_ns - rospy.Time.now().to_nsec()) / 1e9
            if delay_s > 0:
                time.sleep(delay_s)
            if self.swap_ns is None and self.last_left_ns is not None and self.due("swap"):
                self.swap_ns, self.swap_left_ns = self.pick_swap(next_ns)
            if next_ns == self.swap_ns:
                time.sleep(ECM_PERIOD_NS / 1e9)
                self.publish(next_ns + ECM_PERIOD_NS)
                self.publish(next_ns)
                self.regular_ns += [next_ns, next_ns + ECM_PERIOD_NS]
                next_ns += 2 * ECM_PERIOD_NS
                continue
            self.publish(next_ns)
            self.regular_ns.append(next_ns)
            if self.due("duplicate"):
                self.publish(next_ns)  # the same message sent twice
            if self.due("jump"):
                self.publish(next_ns + JUMP_NS)
                self.jumped_ns.append(next_ns + JUMP_NS)
            next_ns += ECM_PERIOD_NS


def node_pid(name):
    master = rosgraph.Master("/reliability_faults_checks")
    api = master.lookupNode(name)
    return xmlrpc.client.ServerProxy(api).getPid("/reliability_faults_checks")[2]


def stamp_ns(stamp):
    return stamp["sec"] * 1_000_000_000 + stamp["nsec"]


def largest_gap(stamps_ns, within=None):
    """(start, end) of the longest interval between consecutive stamps (inside `within` if given)."""
    stamps = np.sort(np.asarray(stamps_ns, dtype=np.int64))
    stamps = stamps[stamps > 0]
    if within is not None:
        stamps = stamps[(stamps >= within[0]) & (stamps <= within[1])]
    gaps = np.diff(stamps)
    i = int(np.argmax(gaps))
    return int(stamps[i]), int(stamps[i + 1])


def nearest(stamps_ns, t_ns):
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    return int(stamps[np.argmin(np.abs(stamps - t_ns))])


class Recording:
    """Everything recorded once, shared by the test cases."""

    @classmethod
    def run(cls):
        rospy.init_node("reliability_faults_checks")
        work = pathlib.Path(ARGS.work)
        shutil.rmtree(work, ignore_errors=True)
        work.mkdir(parents=True)
        cls.work = work
        cls.ecm = FaultyEcm()
        cls.ecm.thread.start()
        for topic in ("/endoscope/left/image_raw", "/side/image_raw"):
            rospy.wait_for_message(topic, Image, timeout=60)
        rospy.wait_for_message("/PSM2/measured_js", JointState, timeout=60)
        common = ["_arms:=PSM1 PSM2 ECM", "_side_camera:=true", "_contact:=false", f"_duration:={RECORD_S}"]
        cls.logs = {name: open(work / f"{name}.log", "w") for name in ("online", "offline")}
        online = subprocess.Popen(
            [executable("online_recorder"), "__name:=online_recorder", f"_data_root:={work / 'online_root'}",
             *common, f"_tolerance_ms:={TOLERANCE_MS}", f"_side_tolerance_ms:={SIDE_TOLERANCE_MS}",
             "_writer_threads:=1", "_arrival_wait_ms:=1500", "_buffer_span:=3.0", "_status_period:=5"],
            stdout=cls.logs["online"], stderr=subprocess.STDOUT)
        offline = subprocess.Popen(
            [executable("raw_logger"), "__name:=raw_logger", f"_data_root:={work / 'offline_root'}", *common,
             "_status_period:=0", "_queue_size:=60"], stdout=cls.logs["offline"], stderr=subprocess.STDOUT)
        cls.recorders_started_wall_s = time.time()
        cls.ecm.faults_from_wall_s = cls.recorders_started_wall_s
        time.sleep(SIDE_STOP_AT_S)
        side_pid = node_pid("/camera_sim_side")
        os.kill(side_pid, signal.SIGSTOP)
        cls.side_stopped_ns = time.time_ns()
        time.sleep(SIDE_STOP_S)
        os.kill(side_pid, signal.SIGCONT)
        cls.side_resumed_ns = time.time_ns()
        cls.online_rc = online.wait(timeout=RECORD_S + 60)
        cls.offline_rc = offline.wait(timeout=RECORD_S + 60)
        cls.ecm.stop.set()
        time.sleep(1.0)  # the simulators flush their publish logs every 0.5 s
        cls.kin_log = read_publish_log(f"{ARGS.work}_dvrk.publog")
        cls.stereo_log = read_publish_log(f"{ARGS.work}_stereo.publog")
        cls.side_log = read_publish_log(f"{ARGS.work}_side.publog")
        cls.online_clip_path = work / "online_root" / "online" / "0"
        cls.online_report = json.loads((cls.online_clip_path / "recording_report.json").read_text())
        cls.raw_dir = work / "offline_root" / "offline_raw" / "0"
        cls.raw_report = json.loads((cls.raw_dir / "meta" / "recording_report.json").read_text())
        cls.match = cls.detached_match(cls.raw_dir, work / "matched")
        cls.cleaned_raw_dir = cls.without_bad_ecm_samples(cls.raw_dir, work / "cleaned")
        cls.cleaned_match = cls.detached_match(cls.cleaned_raw_dir, work / "cleaned_matched")

    @staticmethod
    def detached_match(raw_dir, out):
        return subprocess.run([sys.executable, str(REPO / "nodes" / "detached_match.py"), str(raw_dir), "--out",
                               str(out), "--fps", "10", "--workers", "1", "--no-progress"],
                              capture_output=True, text=True, timeout=120)

    @classmethod
    def without_bad_ecm_samples(cls, raw_dir, out):
        """A copy of the raw log whose ECM logs hold only in-order grid samples: what detached_match
        could match if it skipped the bad samples itself (see the expected failure below)."""
        copy = out / "offline_raw" / "0"
        shutil.copytree(raw_dir, copy)
        regular = set(cls.ecm.regular_ns)
        for path in (copy / "kin").glob("ECM_*.bin"):
            log = rawlog.read_kin_log(path)
            stamps = np.asarray(log.stamps_ns)
            keep = np.array([s in regular for s in stamps.tolist()], dtype=bool)
            keep &= np.concatenate([[True], np.diff(stamps) > 0])  # drop re-sent and swapped-back samples
            running_max = np.maximum.accumulate(np.where(keep, stamps, np.iinfo(np.int64).min))
            keep &= stamps >= running_max
            path.write_bytes(rawlog.encode_kin_log(log.topic, log.message_type, log.group_counts, stamps[keep],
                                                   np.asarray(log.receive_ns)[keep], np.asarray(log.values)[keep]))
        return copy


class OnlineChecks:
    """The online clip (mixed into RecordersUnderFaults)."""

    def frames_between(self, start_ns, end_ns):
        return int(np.count_nonzero((self.left_ns > start_ns) & (self.left_ns < end_ns)))

    def test_recorder_exits_cleanly_with_a_valid_clip(self):
        self.assertEqual(self.r.online_rc, 0, (self.r.work / "online.log").read_text()[-3000:])
        self.assertEqual(errors(validate_clip(self.clip.path)), [])
        self.assertGreater(len(self.clip), 50)

    def test_side_camera_stop_gives_no_stale_frame_and_recording_resumes(self):
        side_ns = self.r.side_log.topic_records("/side/image_raw")["stamp_ns"]
        gap = largest_gap(side_ns)
        self.assertGreater(gap[1] - gap[0], 1_000_000_000, f"no side camera gap in the publish log: {gap}")
        tolerance_ns = int(SIDE_TOLERANCE_MS * 1e6)
        for frame in self.frames:
            left, side = frame["images"]["left"], frame["images"]["side"]
            self.assertEqual(abs(side - left), abs(nearest(side_ns, left) - left), "side image is not the nearest")
            self.assertLessEqual(abs(side - left), tolerance_ns)
        self.assertEqual(self.frames_between(gap[0] + tolerance_ns, gap[1] - tolerance_ns), 0)
        self.assertGreater(self.frames_between(gap[1], gap[1] + 2_000_000_000), 10, "recording did not resume")
        drops = self.r.online_report["drops"]["match_by_stream"]
        absent = self.r.online_report["optional_absent"]
        self.assertTrue("side" in drops or "side" in absent, "the side camera gap is not in the report")

    def test_arm_pause_gives_no_stale_sample_and_is_counted(self):
        psm2_ns = self.r.kin_log.topic_records("/PSM2/measured_js")["stamp_ns"]
        gap = largest_gap(psm2_ns, within=(self.left_ns[0], self.left_ns[-1]))
        self.assertGreater(gap[1] - gap[0], 800_000_000, "the PSM2 pause is not inside the recording")
        tolerance_ns = int(TOLERANCE_MS * 1e6)
        self.assertEqual(self.frames_between(gap[0] + tolerance_ns, gap[1] - tolerance_ns), 0)
        self.assertGreater(self.frames_between(gap[1], gap[1] + 2_000_000_000), 10, "recording did not resume")
        drops = self.r.online_report["drops"]["match_by_stream"]
        self.assertTrue(any(stream.startswith("PSM2/") for stream in drops), drops)

    def test_zero_stamps_are_counted_and_never_used(self):
        zero = self.r.online_report["drops"]["zero_stamps"]
        self.assertTrue(any(stream.startswith("PSM1/") and count > 0 for stream, count in zero.items()), zero)
        for frame in self.frames:
            for topics in frame["kinematics"].values():
                self.assertNotIn(0, topics.values())

    def test_bursts_still_give_the_true_nearest_sample(self):
        mismatches = []
        for frame in self.frames:
            left = frame["images"]["left"]
            for arm in ("PSM1", "PSM2"):
                for key, stamp in frame["kinematics"][arm].items():
                    true_nearest = self.r.kin_log.nearest_stamp_ns(f"/{arm}/{TOPIC_SUFFIX[key]}", left)
                    if abs(stamp - left) != abs(true_nearest - left):
                        mismatches.append(f"{left} {arm} {key}: {stamp} vs true nearest {true_nearest}")
        self.assertEqual(mismatches, [], "\n".join(mismatches[:10]))

    def swapped_frame(self):
        """Index of the frame whose left stamp the swapped ECM pair was placed around, or None."""
        for index, frame in zip(self.clip.indices, self.frames):
            if 0 <= frame["images"]["left"] - self.r.ecm.swap_ns < 5_000_000:
                return index
        return None

    def test_bad_ecm_stamps_are_never_matched(self):
        """Every ECM stamp used is a grid stamp (never the jumped one), its values are that sample's,
        and it is the nearest grid stamp, also for the frame the swapped pair was placed around (g
        arrives after g + 10 ms, which is inside the window: the recorder waits for a sample past
        reference + tolerance)."""
        regular = np.array(self.r.ecm.regular_ns, dtype=np.int64)
        regular_set = set(regular.tolist())
        self.assertEqual(len(self.r.ecm.fault_wall_s), 3, f"faults injected: {self.r.ecm.fault_wall_s}")
        swapped = self.swapped_frame()
        for index, frame in zip(self.clip.indices, self.frames):
            left = frame["images"]["left"]
            for key, stamp in frame["kinematics"]["ECM"].items():
                self.assertIn(stamp, regular_set, f"frame {index} ECM {key} uses a sample that was never on the grid")
                self.assertEqual(abs(stamp - left), abs(nearest(regular, left) - left), f"frame {index} ECM {key}")
                if index == swapped:
                    self.assertEqual(stamp, self.r.ecm.swap_ns, f"swapped frame {index} ECM {key}")
            values = self.clip.kinematics("ECM", index)["arm"]["measured_data"]["measured_js"]["position"]
            np.testing.assert_allclose(values, ecm_joints(frame["kinematics"]["ECM"]["measured_js"]), atol=1e-12)

    def test_recording_goes_on_after_an_ecm_clock_jump(self):
        jump_ns = self.r.ecm.jumped_ns[0] - JUMP_NS
        self.assertGreater(self.frames_between(jump_ns + 500_000_000, jump_ns + 2_000_000_000), 10,
                           "one sample stamped ahead stopped the recording of every packet")

    def test_duplicated_out_of_order_and_jumped_samples_are_counted(self):
        """Counted per stream: the re-sent sample (duplicate_stamps), the sample of the swapped pair
        sent second (out_of_order) and the one stamped 1.5 s ahead (stamp_jumps, more than
        max_stamp_lead_ms ahead of its arrival); each exactly once on every ECM topic, and only there."""
        report = self.r.online_report
        for topic in ECM_TOPICS:
            stream_id = f"ECM/{topic}"
            stream = next(s for s in report["streams"] if s["id"] == stream_id)
            self.assertEqual(stream["duplicate_stamps"], 1, stream)
            self.assertEqual(stream["out_of_order"], 1, stream)
            self.assertEqual(stream["stamp_jumps"], 1, stream)
            self.assertEqual(report["drops"]["duplicate_stamps"][stream_id], 1)
            self.assertEqual(report["drops"]["stamp_jumps"][stream_id], 1)
            self.assertEqual(report["out_of_order_samples"][stream_id], 1)
        self.assertEqual(set(report["drops"]["stamp_jumps"]), {f"ECM/{topic}" for topic in ECM_TOPICS})


class OfflineChecks:
    """The raw log and the clips detached_match makes of it (mixed into RecordersUnderFaults)."""

    def test_logger_exits_cleanly_and_the_side_timetable_shows_the_gap(self):
        self.assertEqual(self.r.offline_rc, 0, (self.r.work / "offline.log").read_text()[-3000:])
        table = rawlog.read_timetable(self.r.raw_dir / "meta" / "side1_timetable.json")
        self.assertTrue(table.finalized)
        gap = largest_gap(table.stamps_ns)
        self.assertGreater(gap[1] - gap[0], 1_000_000_000, "the side timetable does not show the stop")
        self.assertGreater(self.r.raw_report["cameras"]["side1"]["frames_missing_upstream"], 10)
        self.assertGreater(len(table.stamps_ns[table.stamps_ns > gap[1]]), 10, "side recording did not resume")

    def test_every_sample_is_logged_including_the_bad_ones(self):
        """The raw log keeps what arrived (the pause as a gap, stamp-0 and bad ECM samples as sent);
        deciding what to use is detached_match's job."""
        psm2 = rawlog.read_kin_log(self.r.raw_dir / "kin" / "PSM2_measured_js.bin")
        gap = largest_gap(psm2.stamps_ns)
        self.assertGreater(gap[1] - gap[0], 800_000_000)
        psm1 = rawlog.read_kin_log(self.r.raw_dir / "kin" / "PSM1_measured_js.bin")
        self.assertGreater(int(np.count_nonzero(psm1.stamps_ns == 0)), 0)
        ecm = rawlog.read_kin_log(self.r.raw_dir / "kin" / "ECM_measured_js.bin")
        self.assertIn(self.r.ecm.jumped_ns[0], set(ecm.stamps_ns.tolist()))

    def test_detached_match_skips_bad_samples_with_a_note(self):
        """One out-of-order or duplicated dVRK stamp, or one clock jump, must not make the raw log
        unmatchable: such samples are dropped with a note (surgsync.raw_recording)."""
        self.assertEqual(self.r.match.returncode, 0, self.r.match.stderr)
        self.assertIn("ECM_measured_js.bin: ", self.r.match.stderr)
        self.assertIn("stamped more than 500 ms ahead of their arrival", self.r.match.stderr)

    def cleaned_clip(self):
        self.assertEqual(self.r.cleaned_match.returncode, 0, self.r.cleaned_match.stderr)
        return RawClip(self.r.work / "cleaned_matched" / "offline_data" / "0")

    def test_matched_clip_is_valid_and_zero_stamps_are_noted(self):
        clip = self.cleaned_clip()
        self.assertEqual(errors(validate_clip(clip.path)), [])
        self.assertGreater(len(clip), 40)
        self.assertIn("stamped 0", self.r.cleaned_match.stderr)

    def frames_in(self, clip, gap):
        for index in clip.indices:
            time_syn = clip.time_syn(index)
            if gap[0] < time_syn["images"]["left"] < gap[1]:
                yield index, time_syn

    def test_no_stale_side_frame_in_the_camera_gap(self):
        """detached_match takes a side frame only within its tolerance (half the 15 Hz period + 5 ms,
        under SIDE_TOLERANCE_MS); a left frame without one is skipped (a clip's image folder holds
        every frame, as online drops the packet), counted in match_report.json."""
        clip = self.cleaned_clip()
        table = rawlog.read_timetable(self.r.raw_dir / "meta" / "side1_timetable.json")
        gap = largest_gap(table.stamps_ns)
        for index in clip.indices:
            images = clip.time_syn(index)["images"]
            self.assertLessEqual(abs(images["side"] - images["left"]), SIDE_TOLERANCE_MS * 1e6,
                                 f"frame {index}: side image {(images['side'] - images['left']) / 1e6:.0f} ms away")
        inside = list(self.frames_in(clip, (gap[0] + 100_000_000, gap[1] - 100_000_000)))
        self.assertEqual(inside, [], "a frame inside the side gap")
        report = json.loads((clip.path / "match_report.json").read_text())
        self.assertGreater(report["skipped_without_camera_frame"]["side"], 10, report)

    def test_no_interpolation_across_the_arm_pause(self):
        """Kinematics are interpolated only between samples at most kinematic_max_gap_ms (50 ms)
        apart: across the 1 s pause the topic is absent from the frame, counted."""
        clip = self.cleaned_clip()
        psm2 = rawlog.read_kin_log(self.r.raw_dir / "kin" / "PSM2_measured_js.bin")
        gap = largest_gap(psm2.stamps_ns)
        inside = list(self.frames_in(clip, (gap[0] + 50_000_000, gap[1] - 50_000_000)))
        self.assertTrue(inside, "no frame inside the PSM2 pause to check")
        for index, time_syn in inside:
            used = time_syn["raw"]["interpolation"].get("PSM2", {}).get("measured_js")
            if used:
                span_ns = stamp_ns(used["after_stamp"]) - stamp_ns(used["before_stamp"])
                self.assertLess(span_ns, 20_000_000, f"frame {index}: PSM2 interpolated over {span_ns / 1e6:.0f} ms")
        report = json.loads((clip.path / "match_report.json").read_text())
        self.assertGreaterEqual(report["frames_without_stream"].get("PSM2/measured_js", 0), len(inside), report)


class RecordersUnderFaults(OnlineChecks, OfflineChecks, unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        Recording.run()
        cls.r = Recording
        cls.clip = RawClip(Recording.online_clip_path)
        cls.frames = [cls.clip.time_syn(i) for i in cls.clip.indices]
        cls.left_ns = np.array([f["images"]["left"] for f in cls.frames], dtype=np.int64)


def main():
    global ARGS
    parser = argparse.ArgumentParser()
    parser.add_argument("--work", required=True)
    ARGS, _ = parser.parse_known_args(rospy.myargv(sys.argv)[1:])
    rostest.rosrun("surgsync", "reliability_faults", RecordersUnderFaults, sys.argv)


if __name__ == "__main__":
    main()
