#!/usr/bin/env python3
"""Checks of reliability_faults.test: both recorders under stream faults (see the .test file).

The script publishes the ECM itself (100 Hz, stamps on a 10 ms grid, values a known function of
the stamp) with four faults: a re-sent sample (duplicated stamp), two samples sent in swapped
order, one sample stamped 1.5 s ahead of its sending (a clock jump) and one stamped 400 ms ahead
(under ~max_stamp_lead_ms); every sample goes out 150 ms after its stamp. It starts online_recorder and
raw_logger, then dvrk_sim (so that the simulator's PSM2 pause comes a known time after it), stops
the side camera process for 1.5 s, stops both recorders, runs detached_match.py, and asserts on
what is on disk against what was published (the simulators' publish logs and its own list of ECM
stamps).

Every fault goes in relative to what the script has seen, never to a wall-clock offset from a
process start: the schedule's zero t0 is the moment both recorders are subscribed to every ECM
topic and each has recorded FRAMES_BEFORE_FAULTS frames. FaultPlan places the faults after t0 so
that no fault that removes frames (the side camera stop, the PSM2 pause) falls into the window a
check counts frames in. The ECM publisher measures its own lateness (send time against its
schedule); a check whose case the publisher itself spoiled (a sample sent later than
ECM_LATE_BOUND_MS, which the recorder may rightly give up on) is skipped as 'injection late' with
the figures (counted as a skip in the results), never failed as a product defect.
"""
import argparse
import json
import math
import os
import pathlib
import collections
import queue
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
from geometry_msgs.msg import PoseStamped, TwistStamped
from sensor_msgs.msg import CameraInfo, JointState

from surgsync.rawlog import reader as rawlog
from surgsync.clip import RawClip, errors, validate_clip
from surgsync.clip.schema import KINEMATIC_TOPICS
from surgsync.sim.publish_log import read_publish_log
from reliability_common import (INJECTION_LATE, REPO, executable, frames_so_far, output_dirs,
                                rosrun_counting_skips, wait_until)

ARGS = None
S = 1_000_000_000
MS = 1_000_000
ECM_PERIOD_NS = 10 * MS
JUMP_LEAD_NS = 1_500 * MS  # stamped this far ahead of its real sending: over max_stamp_lead_ms (500)
# Under max_stamp_lead_ms: kept, counted as stamped_ahead. Sent on every ECM topic, as a stamp
# jump of the dVRK would be: with one topic only, the other five (waiting for their own samples)
# would hide a recorder that decided frames on it.
AHEAD_LEAD_NS = 400 * MS
# Every ECM sample is sent this long after its stamp (an ECM lagging as it did on the slow machine of
# issue #14), longer than the other streams make a frame wait (the side camera: 40 ms tolerance at
# 15 Hz): a recorder that took a sample stamped ahead as the sign that ECM windows had closed would
# then decide those frames before their ECM samples came, and drop them.
ECM_DELAY_NS = 150 * MS
TOLERANCE_MS, SIDE_TOLERANCE_MS, ARRIVAL_WAIT_MS = 10.0, 40.0, 1500.0
SIDE_STOP_S = 1.5
FRAMES_BEFORE_FAULTS = 15  # t0: both recorders have this many frames on disk
# An ECM sample sent this much after its stamp may have come after the recorder decided the frames
# around it (arrival_wait_ms 1500, minus a margin): checks that depend on it are 'injection late'.
ECM_LATE_BOUND_MS = 500.0
SETUP_TIMEOUT_S = 60.0
TOPIC_SUFFIX = {key: key.replace("local_", "local/").replace("jaw_", "jaw/") for key in KINEMATIC_TOPICS}
ECM_TOPICS = {"measured_js": JointState, "setpoint_js": JointState, "measured_cp": PoseStamped,
              "setpoint_cp": PoseStamped, "local/measured_cp": PoseStamped, "measured_cv": TwistStamped}


def ecm_joints(stamp_ns):
    """ECM joint positions as a function of the stamp: a frame's values tell which sample it used."""
    t_s = stamp_ns * 1e-9
    return [math.sin(0.5 * t_s + j) for j in range(4)]


def overlaps(a, b):
    return a[0] < b[1] and b[0] < a[1]


class FaultPlan:
    """When each fault goes in, in seconds after t0. A fault may open gaps (intervals without frames:
    the side camera stop, the PSM2 pause) and need frames (the windows its checks count frames in);
    each is placed at the earliest time from which none of its gaps meets a gap or a window already
    reserved, and none of its windows meets a gap already reserved (windows may share time)."""

    STEP_S = 0.05

    def __init__(self):
        self.gaps, self.needs, self.at_s = [], [], {}

    def reserve(self, name, earliest_s, gaps=(), needs=(), fixed=False):
        t = earliest_s
        while True:
            new_gaps = [(t + a, t + b) for a, b in gaps]
            new_needs = [(t + a, t + b) for a, b in needs]
            clash = any(overlaps(g, other) for g in new_gaps for other in self.needs + self.gaps) or \
                any(overlaps(n, g) for n in new_needs for g in self.gaps)
            if not clash or fixed:
                break
            t += self.STEP_S
        self.gaps += new_gaps
        self.needs += new_needs
        self.at_s[name] = t
        return t

    def end_s(self):
        return max(b for _, b in self.gaps + self.needs)


class FaultyEcm:
    """Publishes the ECM topics at 100 Hz from its own thread and injects the faults it is asked
    for at its next tick, recording for every sample and fault when it was really sent.

    Sample stamp t is due at t + ECM_DELAY_NS; its lateness is how much later it was sent. The
    swapped pair is placed around a coming left image stamp L (predicted from the recent left
    camera_info stamps without their jitter, which only adds up to stereo_jitter_ms): grid stamps
    g with L - g in 0.3..4.7 ms, so g is L's true nearest ECM sample but is sent after g + 10 ms
    (when g + 10 ms is due)."""

    def __init__(self, stereo_rate_hz, stereo_jitter_ms):
        if stereo_jitter_ms > 1.0:
            raise AssertionError(f"stereo_jitter_ms {stereo_jitter_ms} > 1: the swapped pair cannot be placed")
        self.publishers = {topic: rospy.Publisher(f"/ECM/{topic}", kind, queue_size=100)
                           for topic, kind in ECM_TOPICS.items()}
        self.messages = {topic: kind() for topic, kind in ECM_TOPICS.items()}
        for message in self.messages.values():
            if isinstance(message, JointState):
                message.name = [f"joint_{j}" for j in range(4)]
                message.velocity = [0.0] * 4
                message.effort = [0.0] * 4
            elif isinstance(message, PoseStamped):
                message.pose.orientation.w = 1.0
        self.stereo_period_ns = 1e9 / stereo_rate_hz
        self.grid_stamp_ns, self.grid_send_ns = [], []  # every grid sample, as sent
        self.faults = {}    # name -> {"requested_ns", "sent_ns", "stamp_ns", "late_ns", ...}
        self.errors = []    # faults that could not be set up
        self.requests = queue.SimpleQueue()
        self.left_ns = collections.deque(maxlen=60)
        self.left_sub = rospy.Subscriber("/endoscope/left/camera_info", CameraInfo, self.on_left, queue_size=1)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.run, daemon=True)

    def on_left(self, info):
        self.left_ns.append(info.header.stamp.to_nsec())

    def left_base_ns(self):
        """The newest left stamp less its jitter: stamps are capture times on the camera's period
        plus latency plus a jitter in [0, stereo_jitter_ms]; the smallest jitter seen is ~0."""
        stamps = list(self.left_ns)
        ref = stamps[-1]
        return ref + min((s - ref) - round((s - ref) / self.stereo_period_ns) * self.stereo_period_ns
                         for s in stamps)

    def connections(self):
        return {topic: publisher.get_num_connections() for topic, publisher in self.publishers.items()}

    def request(self, name):
        self.requests.put((name, time.time_ns()))

    def publish(self, stamp_ns, topics=ECM_TOPICS):
        stamp = rospy.Time(nsecs=int(stamp_ns))
        joints = ecm_joints(stamp_ns)
        for topic in topics:
            message = self.messages[topic]
            message.header.stamp = stamp
            if isinstance(message, JointState):
                message.position = joints
            elif isinstance(message, PoseStamped):
                message.pose.position.x = joints[0]
            self.publishers[topic].publish(message)  # serialized here: the message can be reused

    def send_grid(self, stamp_ns):
        self.grid_send_ns.append(time.time_ns() - ECM_DELAY_NS)  # as if sent at its stamp
        self.grid_stamp_ns.append(stamp_ns)
        self.publish(stamp_ns)

    def pick_swap(self, after_ns):
        if len(self.left_ns) < 10:
            raise AssertionError(f"{len(self.left_ns)} left camera_info received: too few to place the swapped pair")
        base_ns = self.left_base_ns()
        for k in range(1, 90):
            left_ns = int(base_ns + k * self.stereo_period_ns)
            grid_ns = left_ns // ECM_PERIOD_NS * ECM_PERIOD_NS
            # 3.4 ms wide: one of any three frames (3.33 ms apart modulo the 10 ms grid) falls in it.
            if grid_ns > after_ns + 50 * MS and 0.3 * MS <= left_ns - grid_ns < 3.7 * MS:
                return grid_ns, left_ns
        raise AssertionError("no coming left stamp 0.3-3.7 ms after an ECM grid stamp in 3 s")

    def sleep_until(self, stamp_ns):
        delay_s = (stamp_ns - time.time_ns()) / 1e9
        if delay_s > 0:
            self.stop.wait(delay_s)

    def run(self):
        next_ns = (time.time_ns() // ECM_PERIOD_NS + 1) * ECM_PERIOD_NS
        swap_ns = None
        while not self.stop.is_set() and not rospy.is_shutdown():
            self.sleep_until(next_ns + ECM_DELAY_NS)
            duplicate = None
            while not self.requests.empty():
                name, requested_ns = self.requests.get()
                fault = {"requested_ns": requested_ns}
                if name == "duplicate":
                    duplicate = fault
                    continue
                if name == "swap":
                    try:
                        swap_ns, fault["left_ns"] = self.pick_swap(max(next_ns, time.time_ns() - ECM_DELAY_NS))
                    except AssertionError as err:
                        self.errors.append(f"swap: {err}")
                        continue
                    fault["stamp_ns"] = swap_ns
                    self.faults["swap_planned"] = fault
                    continue
                # Stamped relative to the real sending: the lead is what it says whatever the lag.
                lead_ns = {"jump": JUMP_LEAD_NS, "ahead": AHEAD_LEAD_NS}[name]
                fault["sent_ns"] = time.time_ns()
                fault["stamp_ns"] = fault["sent_ns"] + lead_ns
                if fault["stamp_ns"] % ECM_PERIOD_NS == 0:
                    fault["stamp_ns"] += 1  # never a grid stamp
                fault["late_ns"] = fault["sent_ns"] - requested_ns
                self.publish(fault["stamp_ns"])
                self.faults[name] = fault
            if next_ns == swap_ns:
                # g is held back and sent right after g + 10 ms, when g + 10 ms is due.
                self.sleep_until(next_ns + ECM_PERIOD_NS + ECM_DELAY_NS)
                fault = self.faults.pop("swap_planned")
                fault["sent_ns"] = time.time_ns()
                fault["late_ns"] = fault["sent_ns"] - (next_ns + ECM_PERIOD_NS + ECM_DELAY_NS)
                self.send_grid(next_ns + ECM_PERIOD_NS)
                self.send_grid(next_ns)
                self.faults["swap"] = fault
                next_ns += 2 * ECM_PERIOD_NS
                swap_ns = None
                continue
            self.send_grid(next_ns)
            if duplicate is not None:
                duplicate.update(sent_ns=time.time_ns(), stamp_ns=next_ns)
                duplicate["late_ns"] = duplicate["sent_ns"] - next_ns - ECM_DELAY_NS
                self.publish(next_ns)  # the same sample sent twice
                self.faults["duplicate"] = duplicate
            next_ns += ECM_PERIOD_NS

    def max_late_ns(self, start_ns, end_ns):
        """The most any grid sample stamped in [start, end] was sent after it was due."""
        stamps = np.asarray(self.grid_stamp_ns, dtype=np.int64)
        late = np.asarray(self.grid_send_ns, dtype=np.int64) - stamps
        inside = (stamps >= start_ns) & (stamps <= end_ns)
        return int(late[inside].max()) if inside.any() else 0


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


CHILDREN = []  # every process the checks start, stopped on the way out whatever happens


def start_process(name, work, *args):
    log_path = work / f"{name}.log"
    process = subprocess.Popen([executable(name), *args], stdout=open(log_path, "w"),
                               stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    process.log_path = log_path
    CHILDREN.append(process)
    return process


def stop_children():
    for process in CHILDREN:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
    for process in CHILDREN:
        try:
            process.wait(timeout=15)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def stop_processes(*processes, timeout_s=60):
    """SIGINT to each (a clean stop), then their exit codes."""
    for process in processes:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
    return [process.wait(timeout=timeout_s) for process in processes]


class Recording:
    """Everything recorded once, shared by the test cases."""

    @classmethod
    def run(cls):
        rospy.init_node("reliability_faults_checks")
        work = pathlib.Path(ARGS.work)
        shutil.rmtree(work, ignore_errors=True)
        work.mkdir(parents=True)
        cls.work = work
        pause_start_s = rospy.get_param("/dvrk_sim/pause_start_s")
        pause_s = rospy.get_param("/dvrk_sim/pause_duration_s")
        cls.ecm = FaultyEcm(rospy.get_param("/camera_sim/stereo_rate_hz"), rospy.get_param("/camera_sim/stereo_jitter_ms"))
        cls.ecm.thread.start()
        for topic in ("/endoscope/left/camera_info", "/side/camera_info"):
            rospy.wait_for_message(topic, CameraInfo, timeout=SETUP_TIMEOUT_S)
        # Recorders first, the arms after them: dvrk_sim's pause then comes a known time after its
        # first sample, which the recorders (already subscribed) receive.
        common = ["_arms:=PSM1 PSM2 ECM", "_side_camera:=true", "_contact:=false", "_duration:=150"]
        online = start_process("online_recorder", work, "__name:=online_recorder",
                               f"_data_root:={work / 'online_root'}", *common, f"_tolerance_ms:={TOLERANCE_MS}",
                               f"_side_tolerance_ms:={SIDE_TOLERANCE_MS}", "_writer_threads:=1",
                               f"_arrival_wait_ms:={ARRIVAL_WAIT_MS}", "_buffer_span:=3.0", "_status_period:=5")
        offline = start_process("raw_logger", work, "__name:=raw_logger", f"_data_root:={work / 'offline_root'}",
                                *common, "_status_period:=0", "_queue_size:=60")
        cls.logs = {"online": online.log_path, "offline": offline.log_path}
        recorders = [online, offline]
        wait_until(lambda: min(cls.ecm.connections().values()) >= 2, SETUP_TIMEOUT_S,
                   "both recorders subscribed to every ECM topic", alive=recorders)
        dvrk = start_process("dvrk_sim", work, "__name:=dvrk_sim")

        def recording():
            dirs = {kind: output_dirs(kind, work / f"{kind}_root") for kind in ("online", "offline")}
            return all(d and frames_so_far(kind, d[-1]) >= FRAMES_BEFORE_FAULTS for kind, d in dirs.items())
        wait_until(recording, SETUP_TIMEOUT_S, f"{FRAMES_BEFORE_FAULTS} frames recorded by both recorders",
                   alive=recorders + [dvrk])
        cls.t0_ns, t0_mono = time.time_ns(), time.monotonic()

        # The PSM2 pause is the simulator's: [first sample + pause_start_s, + pause_duration_s).
        dvrk_log = f"{ARGS.work}_dvrk.publog"

        def first_psm2_stamp():
            if not os.path.exists(dvrk_log):
                return None
            records = read_publish_log(dvrk_log).topic_records("/PSM2/measured_js")
            return int(records["stamp_ns"][0]) if len(records) else None
        first_ns = wait_until(first_psm2_stamp, 10, "dvrk_sim's publish log has its first PSM2 sample")
        pause_at_s = (first_ns + pause_start_s * S - cls.t0_ns) / S
        plan = FaultPlan()
        plan.reserve("pause", pause_at_s, gaps=[(-0.15, pause_s + 0.15)], needs=[(pause_s + 0.15, pause_s + 2.3)],
                     fixed=True)
        plan.reserve("duplicate", 0.2)
        plan.reserve("swap", 0.3, needs=[(0.0, 0.5)])
        plan.reserve("side", 0.6, gaps=[(-0.1, SIDE_STOP_S + 0.2)], needs=[(SIDE_STOP_S + 0.2, SIDE_STOP_S + 2.3)])
        plan.reserve("ahead", 0.6, needs=[(-0.7, AHEAD_LEAD_NS / S + 1.1)])
        plan.reserve("jump", 0.6, needs=[(0.4, 2.1)])
        cls.plan = plan
        events = sorted([(t, name) for name, t in plan.at_s.items() if name not in ("pause", "side")]
                        + [(plan.at_s["side"], "side_stop"), (plan.at_s["side"] + SIDE_STOP_S, "side_resume")])
        side_pid = node_pid("/camera_sim_side")
        for at_s, name in events:
            wait_until(lambda: time.monotonic() >= t0_mono + at_s, at_s + 5, f"t0 + {at_s:.2f} s",
                       alive=recorders + [dvrk], poll_s=0.01)
            if name == "side_stop":
                os.kill(side_pid, signal.SIGSTOP)
                cls.side_stopped_ns = time.time_ns()
            elif name == "side_resume":
                os.kill(side_pid, signal.SIGCONT)
                cls.side_resumed_ns = time.time_ns()
            else:
                cls.ecm.request(name)
        end_s = plan.end_s() + 0.3
        wait_until(lambda: time.monotonic() >= t0_mono + end_s, end_s + 5, "the end of the fault plan",
                   alive=recorders + [dvrk])
        cls.stopped_ns = time.time_ns()
        cls.online_rc, cls.offline_rc = stop_processes(online, offline)
        cls.ecm.stop.set()
        cls.ecm.thread.join(timeout=5)
        stop_processes(dvrk)
        print(cls.describe(first_ns, pause_at_s))

        def logs_cover_the_recording():  # the camera simulators flush their publish logs every 0.5 s
            logs = [read_publish_log(f"{ARGS.work}_{name}.publog") for name in ("stereo", "side")]
            return all(len(log.records) and log.records["publish_wall_ns"][-1] > cls.stopped_ns for log in logs)
        wait_until(logs_cover_the_recording, 10, "the camera publish logs cover the recording")
        cls.kin_log = read_publish_log(dvrk_log)
        cls.stereo_log = read_publish_log(f"{ARGS.work}_stereo.publog")
        cls.side_log = read_publish_log(f"{ARGS.work}_side.publog")
        cls.online_clip_path = work / "online_root" / "online" / "0"
        cls.online_report = json.loads((cls.online_clip_path / "recording_report.json").read_text())
        cls.raw_dir = work / "offline_root" / "offline_raw" / "0"
        cls.raw_report = json.loads((cls.raw_dir / "meta" / "recording_report.json").read_text())
        cls.match = cls.detached_match(cls.raw_dir, work / "matched")
        cls.cleaned_raw_dir = cls.without_bad_ecm_samples(cls.raw_dir, work / "cleaned")
        cls.cleaned_match = cls.detached_match(cls.cleaned_raw_dir, work / "cleaned_matched")

    @classmethod
    def describe(cls, first_ns, pause_at_s):
        lines = [f"reliability_faults: t0 {(cls.t0_ns - first_ns) / S:.2f} s after dvrk_sim's first sample; "
                 f"plan (s after t0): " + ", ".join(f"{n} {t:.2f}" for n, t in cls.plan.at_s.items())
                 + f"; recorders stopped at {(cls.stopped_ns - cls.t0_ns) / S:.2f}"]
        for name, fault in cls.ecm.faults.items():
            if "sent_ns" not in fault:
                continue
            lines.append(f"  ECM {name}: sent {(fault['sent_ns'] - cls.t0_ns) / S:.3f} s after t0, "
                         f"{fault['late_ns'] / MS:.1f} ms after its time")
        late = np.asarray(cls.ecm.grid_send_ns) - np.asarray(cls.ecm.grid_stamp_ns)
        lines.append(f"  ECM grid samples: {len(late)} sent, lateness median {np.median(late) / MS:.2f} ms, "
                     f"max {late.max() / MS:.1f} ms; setup errors: {cls.ecm.errors or 'none'}")
        return "\n".join(lines)

    @staticmethod
    def detached_match(raw_dir, out):
        return subprocess.run([sys.executable, str(REPO / "nodes" / "detached_match.py"), str(raw_dir), "--out",
                               str(out), "--fps", "10", "--workers", "1", "--no-progress"],
                              capture_output=True, text=True, timeout=120)

    @classmethod
    def without_bad_ecm_samples(cls, raw_dir, out):
        """A copy of the raw log whose ECM logs hold only in-order grid samples: what detached_match
        matches once it has skipped the bad samples itself."""
        copy = out / "offline_raw" / "0"
        shutil.copytree(raw_dir, copy)
        regular = set(cls.ecm.grid_stamp_ns)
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


class CaseChecks:
    """Preconditions of the cases: a fault that was not set up fails; one the test's own publisher
    sent too late is skipped as 'injection late' (counted), never blamed on the recorders."""

    def fault(self, name):
        fault = self.r.ecm.faults.get(name)
        self.assertIsNotNone(fault, f"the ECM {name} fault was not injected (setup errors: {self.r.ecm.errors})")
        return fault

    def skip_if_ecm_late(self, start_ns, end_ns, what):
        late_ns = self.r.ecm.max_late_ns(start_ns - int(TOLERANCE_MS * MS), end_ns + int(TOLERANCE_MS * MS))
        if late_ns > ECM_LATE_BOUND_MS * MS:
            self.skipTest(f"{INJECTION_LATE}: {what}: the test's ECM publisher sent a sample {late_ns / MS:.0f} ms "
                          f"after its stamp in that window (bound {ECM_LATE_BOUND_MS:.0f} ms, arrival_wait_ms "
                          f"{ARRIVAL_WAIT_MS:.0f}): the recorder may rightly have given up on it")

    def skip_if_before_t0(self, event_ns, what):
        if event_ns < self.r.t0_ns:
            self.skipTest(f"{INJECTION_LATE}: {what} began {(self.r.t0_ns - event_ns) / MS:.0f} ms before both "
                          f"recorders had {FRAMES_BEFORE_FAULTS} frames (raise dvrk_sim pause_start_s)")

    def psm2_pause(self):
        psm2_ns = self.r.kin_log.topic_records("/PSM2/measured_js")["stamp_ns"]
        return largest_gap(psm2_ns)


class OnlineChecks(CaseChecks):
    """The online clip (mixed into RecordersUnderFaults)."""

    def frames_between(self, start_ns, end_ns):
        return int(np.count_nonzero((self.left_ns > start_ns) & (self.left_ns < end_ns)))

    def test_recorder_exits_cleanly_with_a_valid_clip(self):
        self.assertEqual(self.r.online_rc, 0, self.r.logs["online"].read_text()[-3000:])
        self.assertEqual(errors(validate_clip(self.clip.path)), [])
        self.assertGreater(len(self.clip), 50)

    def test_side_camera_stop_gives_no_stale_frame_and_recording_resumes(self):
        side_ns = self.r.side_log.topic_records("/side/image_raw")["stamp_ns"]
        gap = largest_gap(side_ns)
        self.assertGreater(gap[1] - gap[0], 1_000_000_000, f"no side camera gap in the publish log: {gap}")
        tolerance_ns = int(SIDE_TOLERANCE_MS * MS)
        for frame in self.frames:
            left, side = frame["images"]["left"], frame["images"]["side"]
            self.assertEqual(abs(side - left), abs(nearest(side_ns, left) - left), "side image is not the nearest")
            self.assertLessEqual(abs(side - left), tolerance_ns)
        self.assertEqual(self.frames_between(gap[0] + tolerance_ns, gap[1] - tolerance_ns), 0)
        drops = self.r.online_report["drops"]["match_by_stream"]
        absent = self.r.online_report["optional_absent"]
        self.assertTrue("side" in drops or "side" in absent, "the side camera gap is not in the report")
        self.skip_if_ecm_late(gap[1], gap[1] + 2 * S, "frames after the side camera stop")
        self.assertGreater(self.frames_between(gap[1], gap[1] + 2 * S), 10, "recording did not resume")

    def test_arm_pause_gives_no_stale_sample_and_is_counted(self):
        gap = self.psm2_pause()
        self.skip_if_before_t0(gap[0], "the PSM2 pause")
        self.assertGreater(gap[1] - gap[0], 800_000_000, "no PSM2 pause in dvrk_sim's publish log")
        self.assertGreater(self.left_ns[-1], gap[1], "the recording ended inside the PSM2 pause")
        tolerance_ns = int(TOLERANCE_MS * MS)
        self.assertEqual(self.frames_between(gap[0] + tolerance_ns, gap[1] - tolerance_ns), 0)
        drops = self.r.online_report["drops"]["match_by_stream"]
        self.assertTrue(any(stream.startswith("PSM2/") for stream in drops), drops)
        self.skip_if_ecm_late(gap[1], gap[1] + 2 * S, "frames after the PSM2 pause")
        self.assertGreater(self.frames_between(gap[1], gap[1] + 2 * S), 10, "recording did not resume")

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

    def real_ecm_samples(self):
        """Stamps of the ECM samples really published: the grid, and the one stamped 400 ms ahead (a
        real sample, only early: it may be the nearest to a frame)."""
        stamps = list(self.r.ecm.grid_stamp_ns)
        if "ahead" in self.r.ecm.faults:
            stamps.append(self.r.ecm.faults["ahead"]["stamp_ns"])
        return np.array(sorted(set(stamps)), dtype=np.int64)

    def test_bad_ecm_stamps_are_never_used(self):
        """Every ECM stamp used is a real sample's (never the jumped one), with that sample's values."""
        jumped = self.fault("jump")["stamp_ns"]
        real = set(self.real_ecm_samples().tolist())
        for index, frame in zip(self.clip.indices, self.frames):
            for key, stamp in frame["kinematics"]["ECM"].items():
                self.assertNotEqual(stamp, jumped, f"frame {index} ECM {key} uses the sample stamped 1.5 s ahead")
                self.assertIn(stamp, real,
                              f"frame {index} ECM {key} uses a sample that was never published")
            values = self.clip.kinematics("ECM", index)["arm"]["measured_data"]["measured_js"]["position"]
            np.testing.assert_allclose(values, ecm_joints(frame["kinematics"]["ECM"]["measured_js"]), atol=1e-12)

    def test_every_frame_takes_the_nearest_ecm_sample(self):
        """The recorder waits for a sample past reference + tolerance (or the arrival deadline), so
        each frame has the nearest real ECM sample, whatever the faults around it."""
        late_frames = []
        real = self.real_ecm_samples()
        for index, frame in zip(self.clip.indices, self.frames):
            left = frame["images"]["left"]
            if self.r.ecm.max_late_ns(left - int(TOLERANCE_MS * MS), left + int(TOLERANCE_MS * MS)) \
                    > ECM_LATE_BOUND_MS * MS:
                late_frames.append(index)
                continue
            for key, stamp in frame["kinematics"]["ECM"].items():
                self.assertEqual(abs(stamp - left), abs(nearest(real, left) - left), f"frame {index} ECM {key}")
        if late_frames:
            self.skipTest(f"{INJECTION_LATE}: {len(late_frames)} of {len(self.frames)} frames not checked: the "
                          f"test's ECM publisher sent their samples over {ECM_LATE_BOUND_MS:.0f} ms late "
                          f"(frames {late_frames[:10]})")

    def test_the_frame_the_swapped_pair_straddles_takes_its_nearest_sample(self):
        """g (L's nearest) is sent after g + 10 ms, which is inside L's window: the recorder must not
        decide L on g + 10 ms but wait for a sample past L + tolerance, and take g."""
        swap = self.fault("swap")
        if swap["late_ns"] > ECM_LATE_BOUND_MS * MS:
            self.skipTest(f"{INJECTION_LATE}: the swapped pair was sent {swap['late_ns'] / MS:.0f} ms after its "
                          f"time (bound {ECM_LATE_BOUND_MS:.0f} ms): it may have come after the frame was decided")
        g = swap["stamp_ns"]
        straddled = [(index, frame) for index, frame in zip(self.clip.indices, self.frames)
                     if 0 < frame["images"]["left"] - g < 5 * MS]
        self.assertEqual(len(straddled), 1,
                         f"the frame stamped {(swap['left_ns'] - g) / MS:.1f} ms after the swapped sample g = {g} is "
                         f"not in the clip (frames near it: "
                         f"{[int(s - g) // MS for s in self.left_ns if abs(s - g) < 100 * MS]} ms from g)")
        index, frame = straddled[0]
        for key, stamp in frame["kinematics"]["ECM"].items():
            self.assertEqual(stamp, g, f"frame {index} ECM {key}: took {(stamp - g) / MS:+.0f} ms from g")

    def test_recording_goes_on_after_an_ecm_clock_jump(self):
        sent_ns = self.fault("jump")["sent_ns"]
        self.skip_if_ecm_late(sent_ns, sent_ns + 2 * S, "frames after the clock jump")
        self.assertGreater(self.frames_between(sent_ns + S // 2, sent_ns + 2 * S), 10,
                           "one sample stamped ahead stopped the recording of every packet")

    def frames_lost(self, published_ns, window):
        inside = published_ns[(published_ns >= window[0]) & (published_ns <= window[1])]
        return int(np.count_nonzero(~np.isin(inside, self.left_ns)))

    def test_one_sample_stamped_400_ms_ahead_costs_no_frame_around_it(self):
        """A sample stamped 400 ms ahead (under max_stamp_lead_ms) is kept but is no evidence that a
        window closed: the clip has every frame in the +-1 s around it that it would have elsewhere.
        At most the frames within its own tolerance window may go (it may be their nearest); frames
        lost for other reasons (the writer's queue) are allowed as often as in any other fault-free
        2 s. The recorder that decided ECM windows on it dropped 17 frames here (too_early)."""
        ahead_ns = self.fault("ahead")["stamp_ns"]
        window = (ahead_ns - S, ahead_ns + S)
        self.skip_if_ecm_late(*window, "frames around the sample stamped ahead")
        self.assertTrue(self.left_ns[0] < window[0] and window[1] < self.left_ns[-1], "the window is not recorded")
        published = self.r.stereo_log.topic_records("/endoscope/left/image_raw")["stamp_ns"]
        published = published[published != 0]
        tolerance_ns = int(TOLERANCE_MS * MS)
        own = int(np.count_nonzero(np.abs(published - ahead_ns) <= tolerance_ns))
        side_gap = largest_gap(self.r.side_log.topic_records("/side/image_raw")["stamp_ns"])
        pause = self.psm2_pause()
        excluded = [(side_gap[0] - S // 5, side_gap[1] + S // 5), (pause[0] - S // 5, pause[1] + S // 5), window]
        elsewhere = []
        for start in range(int(self.left_ns[0]) + S // 2, int(self.left_ns[-1]) - 5 * S // 2, S // 4):
            other = (start, start + 2 * S)
            if not any(overlaps(other, e) for e in excluded) and \
                    self.r.ecm.max_late_ns(*other) <= ECM_LATE_BOUND_MS * MS:
                elsewhere.append(self.frames_lost(published, other))
        # Without a fault-free 2 s to compare with, the frames the writer dropped (anywhere) are allowed.
        otherwise = max(elsewhere) if elsewhere else self.r.online_report["drops"]["queue_overflow"]
        lost = self.frames_lost(published, window)
        self.assertLessEqual(lost, own + otherwise,
                             f"{lost} frames lost in the +-1 s around the sample stamped 400 ms ahead ({own} within "
                             f"its tolerance); allowed otherwise {otherwise} (the most lost in {len(elsewhere)} other "
                             f"fault-free 2 s, or the writer's queue overflows); drops: "
                             f"{self.r.online_report['drops']['match_by_stream']}")

    def test_the_sample_stamped_ahead_is_counted_on_every_ecm_topic(self):
        """Counted in streams[].stamped_ahead and stamped_ahead_samples. At least once: a real sample
        that arrives on time after a stretch of late ones (a stalled subscriber) also counts as ahead
        of the usual lead, so the exact number is not the test's to fix."""
        self.fault("ahead")
        streams = {s["id"]: s for s in self.r.online_report["streams"]}
        summary = self.r.online_report["stamped_ahead_samples"]
        for topic in ECM_TOPICS:
            self.assertGreaterEqual(streams[f"ECM/{topic}"]["stamped_ahead"], 1, streams[f"ECM/{topic}"])
            self.assertEqual(summary.get(f"ECM/{topic}"), streams[f"ECM/{topic}"]["stamped_ahead"], summary)

    def test_duplicated_out_of_order_and_jumped_samples_are_counted(self):
        """Counted per stream: the re-sent sample (duplicate_stamps), the sample of the swapped pair
        sent second (out_of_order) and the one stamped 1.5 s ahead (stamp_jumps, more than
        max_stamp_lead_ms ahead of its arrival); each exactly once on every ECM topic, and only there.
        The samples after the one stamped 400 ms ahead are not out of order."""
        for name in ("duplicate", "swap", "jump"):
            self.fault(name)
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


class OfflineChecks(CaseChecks):
    """The raw log and the clips detached_match makes of it (mixed into RecordersUnderFaults)."""

    def test_logger_exits_cleanly_and_the_side_timetable_shows_the_gap(self):
        self.assertEqual(self.r.offline_rc, 0, self.r.logs["offline"].read_text()[-3000:])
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
        stamps = ecm.stamps_ns.tolist()
        self.assertIn(self.fault("jump")["stamp_ns"], set(stamps))
        self.assertEqual(stamps.count(self.fault("duplicate")["stamp_ns"]), 2)
        g = self.fault("swap")["stamp_ns"]
        self.assertEqual(stamps.index(g), stamps.index(g + ECM_PERIOD_NS) + 1, "the swapped pair is not as sent")
        self.assertIn(self.fault("ahead")["stamp_ns"], set(stamps))

    def test_detached_match_skips_bad_samples_with_a_note(self):
        """One out-of-order or duplicated dVRK stamp, or one clock jump, must not make the raw log
        unmatchable: such samples are dropped with a note (surgsync.rawlog.recording)."""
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
            self.assertLessEqual(abs(images["side"] - images["left"]), SIDE_TOLERANCE_MS * MS,
                                 f"frame {index}: side image {(images['side'] - images['left']) / MS:.0f} ms away")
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
        self.skip_if_before_t0(gap[0], "the PSM2 pause")
        inside = list(self.frames_in(clip, (gap[0] + 50_000_000, gap[1] - 50_000_000)))
        self.assertTrue(inside, "no frame inside the PSM2 pause to check")
        for index, time_syn in inside:
            used = time_syn["raw"]["interpolation"].get("PSM2", {}).get("measured_js")
            if used:
                span_ns = stamp_ns(used["after_stamp"]) - stamp_ns(used["before_stamp"])
                self.assertLess(span_ns, 20_000_000, f"frame {index}: PSM2 interpolated over {span_ns / MS:.0f} ms")
        report = json.loads((clip.path / "match_report.json").read_text())
        self.assertGreaterEqual(report["frames_without_stream"].get("PSM2/measured_js", 0), len(inside), report)


class RecordersUnderFaults(OnlineChecks, OfflineChecks, unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        try:
            Recording.run()
        finally:
            stop_children()  # already stopped unless the setup failed half-way
        cls.r = Recording
        cls.clip = RawClip(Recording.online_clip_path)
        cls.frames = [cls.clip.time_syn(i) for i in cls.clip.indices]
        cls.left_ns = np.array([f["images"]["left"] for f in cls.frames], dtype=np.int64)


def main():
    global ARGS
    parser = argparse.ArgumentParser()
    parser.add_argument("--work", required=True)
    ARGS, _ = parser.parse_known_args(rospy.myargv(sys.argv)[1:])
    rosrun_counting_skips("surgsync", "reliability_faults", RecordersUnderFaults, sys.argv)


if __name__ == "__main__":
    main()
