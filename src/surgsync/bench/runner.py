"""Process orchestration of a benchmark scenario: roscore, the simulator, one recorder at a time,
detached_match. Only subprocesses and files; no rospy (the master is asked over plain XML-RPC).

Every process is started in its own session so that it and its children can be stopped by its own
process-group id, and is always stopped (SIGINT, then SIGTERM, then SIGKILL) when the scenario ends.
"""
from __future__ import annotations

import contextlib
import dataclasses
import os
import pathlib
import signal
import subprocess
import time
import xmlrpc.client
from typing import Dict, Iterator, List, Optional, Sequence

import numpy as np

from .errors import BenchError
from .procstat import TreeMonitor, TreeUsage, bytes_on_disk
from .scenarios import BenchConfig, Scenario

ROSBAG_RECORD = "rosbag"
RECORDER_LAUNCH = {"online": "record_online.launch", "offline": "record_offline.launch"}
#: where each recorder puts its output under its data root
RECORDER_DATASET = {"online": "online", "offline": "offline_raw"}
STOP_GRACE_S = 15.0
#: Processes a launcher runs for itself (roslaunch evaluates $(find ...) with them); not the recorder.
LAUNCHER_HELPERS = ("rosversion", "rospack")


@dataclasses.dataclass
class ProcessRun:
    """A finished recorder (or matcher) process: its tree's usage, wall time, exit code, log."""

    name: str
    returncode: int
    wall_s: float
    cpu_s: float
    peak_rss_bytes: int
    processes: Dict[int, str]
    log_path: pathlib.Path
    started_wall_ns: int
    output: Optional[pathlib.Path] = None
    disk: Optional[Dict[str, int]] = None


class Ros:
    """Environment of one master on its own port (ROS_MASTER_URI, ROS_LOG_DIR)."""

    def __init__(self, port: int, log_dir: pathlib.Path):
        self.port = port
        self.log_dir = log_dir
        # ROS_IP on loopback: the master and the nodes listen on 127.0.0.1 only, not on every network.
        self.env = {k: v for k, v in os.environ.items() if k != "ROS_HOSTNAME"}
        self.env.update(ROS_MASTER_URI=f"http://localhost:{port}", ROS_IP="127.0.0.1", ROS_LOG_DIR=str(log_dir),
                        PYTHONUNBUFFERED="1")

    def start(self, name: str, command: Sequence[str]) -> subprocess.Popen:
        log = open(self.log_dir / f"{name}.log", "wb")
        try:
            return subprocess.Popen(list(command), stdout=log, stderr=subprocess.STDOUT, env=self.env,
                                    start_new_session=True)
        except OSError as err:
            raise BenchError(f"cannot start {command[0]}: {err.strerror}") from err
        finally:
            log.close()

    def master_up(self) -> bool:
        try:
            code, _, _ = xmlrpc.client.ServerProxy(self.env["ROS_MASTER_URI"]).getPid("/surgsync_bench")
            return code == 1
        except (OSError, xmlrpc.client.Error):
            return False


def stop_process(process: subprocess.Popen, grace_s: float = STOP_GRACE_S) -> None:
    """SIGINT to the process group (what Ctrl-C does), then SIGTERM, then SIGKILL."""
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        if process.poll() is not None:
            return
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, sig)
        try:
            process.wait(timeout=grace_s)
            return
        except subprocess.TimeoutExpired:
            continue


def _wait_for_exit(process: subprocess.Popen, timeout_s: float) -> Optional[int]:
    """The exit code, or None when the process still runs after timeout_s."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if process.poll() is not None:
            return process.returncode
        time.sleep(0.05)
    return None


@contextlib.contextmanager
def running(ros: Ros, name: str, command: Sequence[str]) -> Iterator[subprocess.Popen]:
    process = ros.start(name, command)
    try:
        yield process
    finally:
        stop_process(process)


def measured_run(ros: Ros, name: str, command: Sequence[str], timeout_s: float,
                 launcher: bool = True, poll_period_s: float = 0.1) -> ProcessRun:
    """Run a command to its end while polling its process tree. With launcher, the top process
    (roslaunch, the rosbag CLI wrapper) only starts and waits for the recorder and is left out of
    CPU and memory."""
    started_wall_ns = time.time_ns()
    started = time.monotonic()
    process = ros.start(name, command)
    try:
        with TreeMonitor(process.pid, period_s=poll_period_s) as monitor:
            code = _wait_for_exit(process, timeout_s)
    finally:
        if process.poll() is None:
            stop_process(process)
    wall_s = time.monotonic() - started
    if code is None:
        raise BenchError(f"{name} did not finish within {timeout_s:.0f} s (log: {ros.log_dir / name}.log)")
    usage: TreeUsage = monitor.usage
    exclude = [pid for pid, cmd in usage.commands.items() if cmd in LAUNCHER_HELPERS]
    exclude += [process.pid] if launcher else []
    return ProcessRun(name=name, returncode=code, wall_s=wall_s, cpu_s=usage.cpu_s(exclude),
                      peak_rss_bytes=usage.peak_rss_sum_bytes(exclude), processes=usage.processes(exclude),
                      log_path=ros.log_dir / f"{name}.log", started_wall_ns=started_wall_ns)


def exact_run(ros: Ros, name: str, command: Sequence[str], timeout_s: float) -> ProcessRun:
    """Run a command to its end; CPU and peak RSS from wait4 (exact, includes waited-for children;
    the peak is the largest single process's)."""
    started_wall_ns = time.time_ns()
    started = time.monotonic()
    process = ros.start(name, command)
    deadline = started + timeout_s
    while True:
        pid, status, rusage = os.wait4(process.pid, os.WNOHANG)
        if pid:
            break
        if time.monotonic() > deadline:
            stop_process(process)
            raise BenchError(f"{name} did not finish within {timeout_s:.0f} s (log: {ros.log_dir / name}.log)")
        time.sleep(0.05)
    process.returncode = os.waitstatus_to_exitcode(status)
    return ProcessRun(name=name, returncode=process.returncode, wall_s=time.monotonic() - started,
                      cpu_s=rusage.ru_utime + rusage.ru_stime, peak_rss_bytes=rusage.ru_maxrss * 1024,
                      processes={process.pid: command[0]}, log_path=ros.log_dir / f"{name}.log",
                      started_wall_ns=started_wall_ns)


def single_child(folder: pathlib.Path, what: str) -> pathlib.Path:
    entries = sorted(p for p in folder.iterdir() if p.is_dir()) if folder.is_dir() else []
    if len(entries) != 1:
        raise BenchError(f"expected one {what} under {folder}, found {len(entries)}")
    return entries[0]


@dataclasses.dataclass
class ScenarioRuns:
    """What one scenario produced, before analysis."""

    scenario: Scenario
    work_dir: pathlib.Path
    kin_publish_log: pathlib.Path
    camera_publish_log: pathlib.Path
    runs: Dict[str, ProcessRun]
    sim: Optional[ProcessRun] = None
    errors: Dict[str, str] = dataclasses.field(default_factory=dict)


def rosbag_topics(publish_logs: Sequence[pathlib.Path], scenario: Scenario) -> List[str]:
    """The topics the recorders subscribe to: what the simulator publishes (less the raw contact
    events) plus each PSM's latched contact state and each camera's camera_info."""
    from ..sim.publish_log import read_publish_log
    topics: List[str] = []
    for path in publish_logs:
        topics.extend(read_publish_log(path).topics)
    cameras = [t[:-len("image_raw")] for t in topics if t.endswith("/image_raw")]
    contacts = [f"/{arm}/contact" for arm in scenario.arms if arm.startswith("PSM")]
    return [t for t in topics if not t.startswith("/IO/")] + contacts + [f"{c}camera_info" for c in cameras]


def _wait_for_file(path: pathlib.Path, timeout_s: float, process: subprocess.Popen, log: pathlib.Path) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if path.exists() and path.stat().st_size > 16:
            return
        if process.poll() is not None:
            raise BenchError(f"the simulator exited (code {process.returncode}); log: {log}")
        time.sleep(0.1)
    raise BenchError(f"the simulator wrote no publish log {path} within {timeout_s:.0f} s; log: {log}")


def run_scenario(config: BenchConfig, scenario: Scenario, recorders: Sequence[str], work_dir: pathlib.Path,
                 port: int, launch_dir: pathlib.Path, log=print) -> ScenarioRuns:
    """Start a master and the simulator, record with each recorder in turn, stop everything.
    Launch files are given by path: `roslaunch surgsync <file>` refuses to choose when a workspace
    link inside the package makes the same file appear twice."""
    work_dir.mkdir(parents=True, exist_ok=True)
    log_dir = work_dir / "logs"
    log_dir.mkdir(exist_ok=True)
    ros = Ros(port, log_dir)
    kin_log, camera_log = work_dir / "dvrk_sim.publog", work_dir / "camera_sim.publog"
    duration = config.duration_s
    result = ScenarioRuns(scenario, work_dir, kin_log, camera_log, {})
    with running(ros, "roscore", ["roscore", "-p", str(port)]) as roscore:
        deadline = time.monotonic() + 30
        while not ros.master_up():
            if roscore.poll() is not None or time.monotonic() > deadline:
                raise BenchError(f"roscore on port {port} did not come up (port in use?); log: {log_dir}/roscore.log")
            time.sleep(0.2)
        sim_command = ["roslaunch", str(launch_dir / "sim.launch"), "output:=log", f"publish_log:={kin_log}",
                       f"camera_publish_log:={camera_log}"] + scenario.sim_launch_args()
        with running(ros, "sim", sim_command) as sim, \
                running(ros, "contact_bridge", ["roslaunch", str(launch_dir / "contact_bridge.launch")]):
            _wait_for_file(kin_log, 30, sim, log_dir / "sim.log")
            _wait_for_file(camera_log, 30, sim, log_dir / "sim.log")
            sim_monitor = TreeMonitor(sim.pid, period_s=0.5)
            with sim_monitor:
                time.sleep(config.warmup_s)
                for recorder in recorders:
                    log(f"bench: {scenario.name}: {recorder} records {duration:g} s")
                    data_root = work_dir / recorder
                    try:
                        result.runs[recorder] = _record(ros, config, scenario, recorder, data_root,
                                                        [kin_log, camera_log], launch_dir)
                    except BenchError as err:
                        result.errors[recorder] = str(err)
                        log(f"bench: {scenario.name}: {recorder} failed: {err}")
            usage = sim_monitor.usage
            result.sim = ProcessRun("sim", 0, 0.0, usage.cpu_s([sim.pid]), usage.peak_rss_sum_bytes([sim.pid]),
                                    usage.processes([sim.pid]), log_dir / "sim.log", 0)
    return result


def _record(ros: Ros, config: BenchConfig, scenario: Scenario, recorder: str, data_root: pathlib.Path,
            publish_logs: Sequence[pathlib.Path], launch_dir: pathlib.Path) -> ProcessRun:
    duration = config.duration_s
    timeout_s = duration + 90  # start-up, and the writers' backlog at the stop
    data_root.mkdir(parents=True, exist_ok=True)
    if recorder == ROSBAG_RECORD:
        bag = data_root / "recording.bag"
        command = (["rosbag", "record", "--quiet", f"--duration={duration:g}", "-O", str(bag)]
                   + config.rosbag.record_options() + rosbag_topics(publish_logs, scenario))
        run = measured_run(ros, recorder, command, timeout_s)
        if not bag.is_file():
            active = bag.with_suffix(".bag.active")
            raise BenchError(f"rosbag wrote no {bag.name}" + (" (left .bag.active: not closed)" if active.exists() else "")
                             + f"; log: {run.log_path}")
        run.output = bag
    else:
        command = (["roslaunch", str(launch_dir / RECORDER_LAUNCH[recorder]), f"data_root:={data_root}",
                    f"duration:={duration:g}", "output:=screen"] + scenario.recorder_launch_args())
        run = measured_run(ros, recorder, command, timeout_s)
        run.output = single_child(data_root / RECORDER_DATASET[recorder], f"{recorder} recording")
    if run.returncode != 0:
        raise BenchError(f"{recorder} exited with code {run.returncode}; log: {run.log_path}")
    run.disk = bytes_on_disk(run.output)
    return run


def run_detached_match(script: pathlib.Path, raw_dir: pathlib.Path, data_root: pathlib.Path, fps: Optional[float],
                       log_dir: pathlib.Path, timeout_s: float) -> ProcessRun:
    """nodes/detached_match.py on a raw log (after the simulator stopped, as it runs after a recording)."""
    ros = Ros(0, log_dir)
    command = ["python3", str(script), str(raw_dir), "--out", str(data_root), "--no-progress"]
    if fps is not None:
        command += ["--fps", f"{fps:g}"]
    run = exact_run(ros, "detached_match", command, timeout_s)
    if run.returncode != 0:
        raise BenchError(f"detached_match exited with code {run.returncode}; log: {run.log_path}")
    run.output = single_child(data_root / "offline_data", "detached_match clip")
    run.disk = bytes_on_disk(run.output)
    return run


def read_bag_stamps(bag: pathlib.Path, out: pathlib.Path, log_dir: pathlib.Path, script: pathlib.Path,
                    timeout_s: float = 900) -> Dict[str, Dict[str, np.ndarray]]:
    """{"stamps": {topic: ns}, "true": {image topic: true capture ns}} of a bag, via bench/bag_stamps.py."""
    run = exact_run(Ros(0, log_dir), "bag_stamps", ["python3", str(script), str(bag), str(out)], timeout_s)
    if run.returncode != 0:
        raise BenchError(f"reading {bag} failed; log: {run.log_path}")
    with np.load(out) as data:
        result: Dict[str, Dict[str, np.ndarray]] = {"stamps": {}, "true": {}}
        for key in data.files:
            kind = "stamps" if key.startswith("stamps/") else "true"
            result[kind][key[len(kind):]] = data[key]
    return result
