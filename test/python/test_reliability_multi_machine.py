"""Recording across two machines, emulated with network namespaces (the UBC setup: the robot's
computer runs the master and the dVRK, the camera workstation runs the cameras and the recorder).

Host A (netns, 10.200.N.1): roscore and dvrk_sim. Host B (netns, 10.200.N.2): camera_sim and
online_recorder, with ROS_MASTER_URI pointing at A and ROS_IP set per host. The two are joined by
a veth pair and nothing else (no route anywhere). The recording must give a valid clip whose
kinematics came over the link; then B's link is taken down for 2 s mid-recording: the recorder
must survive, count the frames it could not match, and still leave a valid clip with frames
before and after the outage. Skipped (with the reason) where netns cannot be created; fails when
the workspace is not built (unless SURGSYNC_NO_WORKSPACE is set).
"""
import json
import os
import pathlib
import shutil
import signal
import subprocess
import time

import numpy as np
import pytest
import yaml

from conftest import workspace_binary
from surgsync.clip import RawClip, errors, validate_clip

MASTER_PORT = 12031
RECORD_S = 10.0
OUTAGE_AT_S, OUTAGE_S = 4.0, 2.0
# The online recorder's default, read where it is set (a copy here went stale when it changed).
ARRIVAL_WAIT_MS = float(yaml.safe_load(
    (pathlib.Path(__file__).resolve().parents[2] / "config" / "online_recorder.yaml").read_text())["arrival_wait_ms"])
TOLERANCE_MS = 10.0


def workspace_executable(name):
    """The node built in the workspace under test; fails when it is not (conftest.workspace_binary)."""
    return str(workspace_binary(name))


def run(*command):
    return subprocess.run(list(command), capture_output=True, text=True, timeout=30)


class TwoHosts:
    """Two network namespaces joined by one veth pair: A = 10.200.N.1, B = 10.200.N.2."""

    def __init__(self, tag):
        self.a, self.b = f"ssrel_a_{tag}", f"ssrel_b_{tag}"
        self.veth_a, self.veth_b = f"ssrva{tag}", f"ssrvb{tag}"
        subnet = tag % 250 + 1
        self.ip_a, self.ip_b = f"10.200.{subnet}.1", f"10.200.{subnet}.2"
        self.processes = []

    def create(self):
        steps = [("ip", "netns", "add", self.a), ("ip", "netns", "add", self.b),
                 ("ip", "link", "add", self.veth_a, "type", "veth", "peer", "name", self.veth_b),
                 ("ip", "link", "set", self.veth_a, "netns", self.a),
                 ("ip", "link", "set", self.veth_b, "netns", self.b)]
        for ns, veth, ip in ((self.a, self.veth_a, self.ip_a), (self.b, self.veth_b, self.ip_b)):
            steps += [("ip", "netns", "exec", ns, "ip", "link", "set", "lo", "up"),
                      ("ip", "netns", "exec", ns, "ip", "addr", "add", f"{ip}/24", "dev", veth),
                      ("ip", "netns", "exec", ns, "ip", "link", "set", veth, "up")]
        for step in steps:
            result = run(*step)
            if result.returncode != 0:
                return f"`{' '.join(step)}` failed: {result.stderr.strip()}"
        return None

    def set_link_b(self, up):
        result = run("ip", "netns", "exec", self.b, "ip", "link", "set", self.veth_b, "up" if up else "down")
        assert result.returncode == 0, result.stderr

    def start(self, ns, ip, log_path, *command):
        env = dict(os.environ, ROS_MASTER_URI=f"http://{self.ip_a}:{MASTER_PORT}", ROS_IP=ip,
                   ROS_LOG_DIR=str(log_path.parent / "ros_log"))
        env.pop("ROS_HOSTNAME", None)
        log = open(log_path, "w")
        process = subprocess.Popen(["ip", "netns", "exec", ns, *command], stdout=log, stderr=subprocess.STDOUT, env=env)
        process.log_path = log_path
        self.processes.append(process)
        return process

    def destroy(self):
        for process in reversed(self.processes):
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
                try:
                    process.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait()
        for ns in (self.a, self.b):
            run("ip", "netns", "del", ns)  # removes the veth pair with it


def wait_for_master(hosts, timeout_s=30):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        result = run("ip", "netns", "exec", hosts.b, "env", f"ROS_MASTER_URI=http://{hosts.ip_a}:{MASTER_PORT}",
                     f"ROS_IP={hosts.ip_b}", "rostopic", "list")
        if result.returncode == 0 and "/PSM1/measured_js" in result.stdout:
            return
        time.sleep(0.5)
    raise AssertionError(f"the master on host A and dvrk_sim were not reachable from host B in {timeout_s} s")


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    if os.geteuid() != 0:
        pytest.skip("multi-machine test skipped: network namespaces need root")
    if shutil.which("ip") is None or shutil.which("roscore") is None:
        pytest.skip("multi-machine test skipped: needs iproute2 (ip) and roscore")
    executables = {name: workspace_executable(name) for name in ("dvrk_sim", "camera_sim", "online_recorder")}
    work = tmp_path_factory.mktemp("multi_machine")
    hosts = TwoHosts(os.getpid() % 1000)
    refused = hosts.create()
    if refused:
        hosts.destroy()
        pytest.skip(f"multi-machine test skipped: this machine refuses network namespaces ({refused})")
    try:
        hosts.start(hosts.a, hosts.ip_a, work / "roscore.log", "roscore", "-p", str(MASTER_PORT))
        hosts.start(hosts.a, hosts.ip_a, work / "dvrk_sim.log", executables["dvrk_sim"], "__name:=dvrk_sim",
                    "_arms:=PSM1 PSM2 ECM", f"_publish_log:={work / 'dvrk.publog'}", "_rate_log_period_s:=0.5")
        wait_for_master(hosts)
        hosts.start(hosts.b, hosts.ip_b, work / "camera_sim.log", executables["camera_sim"], "__name:=camera_sim",
                    "_arms:=PSM1 PSM2", "_enable_side:=false", "_stereo_width:=640", "_stereo_height:=480",
                    "_stereo_rate_hz:=30")
        time.sleep(2.0)
        recorder = hosts.start(hosts.b, hosts.ip_b, work / "online_recorder.log", executables["online_recorder"],
                               "__name:=online_recorder", f"_data_root:={work / 'clips'}", f"_duration:={RECORD_S}",
                               "_contact:=false", f"_tolerance_ms:={TOLERANCE_MS}", "_writer_threads:=2")
        time.sleep(OUTAGE_AT_S)
        hosts.set_link_b(False)
        outage_ns = (time.time_ns(), None)
        time.sleep(OUTAGE_S)
        hosts.set_link_b(True)
        outage_ns = (outage_ns[0], time.time_ns())
        recorder_rc = recorder.wait(timeout=RECORD_S + 60)
        yield {"work": work, "rc": recorder_rc, "log": recorder.log_path.read_text(), "outage_ns": outage_ns,
               "clip": work / "clips" / "online" / "0"}
    finally:
        hosts.destroy()


def test_recorder_on_host_b_survives_and_leaves_a_valid_clip(recording):
    assert recording["rc"] == 0, recording["log"][-3000:]
    assert errors(validate_clip(recording["clip"])) == []
    clip = RawClip(recording["clip"])
    assert len(clip) > 60, "hardly anything was recorded across the link"
    tolerance_ns = int(TOLERANCE_MS * 1e6)
    for index in clip.indices:
        time_syn = clip.time_syn(index)
        left = time_syn["images"]["left"]
        for arm, topics in time_syn["kinematics"].items():
            for topic, stamp in topics.items():
                assert abs(stamp - left) <= tolerance_ns, f"frame {index} {arm} {topic}"


def test_the_link_outage_is_a_counted_gap_and_recording_resumes(recording):
    clip = RawClip(recording["clip"])
    left_ns = np.array([clip.time_syn(i)["images"]["left"] for i in clip.indices], dtype=np.int64)
    down_ns, up_ns = recording["outage_ns"]
    # Kinematics from host A cannot arrive while B's link is down; TCP delivers them late once it is
    # up again, so a frame held for its samples (arrival_wait_ms past stamp + tolerance, default
    # 900 ms) may still be matched, with its true samples, from the end of the outage. Earlier in the
    # outage no frame can be (a margin for the link's own switching time); frames on both sides of it.
    held_ns = int((ARRIVAL_WAIT_MS + TOLERANCE_MS) * 1e6)
    inside = (left_ns > down_ns + 300_000_000) & (left_ns < up_ns - held_ns - 300_000_000)
    assert not inside.any(), f"{int(inside.sum())} frames inside the outage"
    assert np.count_nonzero(left_ns < down_ns) > 30
    assert np.count_nonzero(left_ns > up_ns + 1_000_000_000) > 30, "recording did not resume after the outage"
    report = json.loads((recording["clip"] / "recording_report.json").read_text())
    dropped = report["drops"]["match_by_stream"]
    assert any(stream.startswith(("PSM1/", "PSM2/", "ECM/")) for stream in dropped), report["drops"]
    assert report["drops"]["match_total"] >= OUTAGE_S * 30 * 0.5, report["drops"]
