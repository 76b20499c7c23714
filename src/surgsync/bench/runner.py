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
from typing import Any, Dict, Iterator, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from .errors import BenchError
from .procstat import (PROC, ProcStat, TreeMonitor, TreeUsage, bytes_on_disk, descendants, parse_proc_stat,
                       read_process_table, ticks_to_s)
from .scenarios import BenchConfig, Scenario, is_image_topic

ROSBAG_RECORD = "rosbag"
RECORDER_LAUNCH = {"online": "record_online.launch", "offline": "record_offline.launch"}
#: where each recorder puts its output under its data root
RECORDER_DATASET = {"online": "online", "offline": "offline_raw"}
STOP_GRACE_S = 15.0
#: Processes a launcher runs for itself (roslaunch evaluates $(find ...) with them); not the recorder.
LAUNCHER_HELPERS = ("rosversion", "rospack")
#: the manager a nodelet scenario starts per run (camera_sim and the recorder are loaded into it)
NODELET_MANAGER = "surgsync_bench_manager"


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
    system_cpu_s: Optional[float] = None  # the kernel's share of cpu_s (socket copies, file writes)
    #: the simulator's publish logs of this run (each recorder has a simulator run of its own)
    kin_publish_log: Optional[pathlib.Path] = None
    camera_publish_log: Optional[pathlib.Path] = None
    #: what ran beside the recorder: sim, manager (nodelet), subscriber, load averages, machine_busy_cores
    context: Dict[str, Any] = dataclasses.field(default_factory=dict)


#: the src/ folder that holds this library (scripts/bench.sh puts it first on PYTHONPATH)
LIBRARY_SRC = pathlib.Path(__file__).resolve().parents[2]


def node_pythonpath(pythonpath: str, library_src: pathlib.Path = LIBRARY_SRC) -> str:
    """PYTHONPATH for the nodes the benchmark starts: without this source tree's src/, which in
    front of the workspace would hide its generated messages (surgsync.msg: synced_echo.py); the
    workspace's surgsync package extends itself to the same sources."""
    kept = [e for e in pythonpath.split(os.pathsep) if e and pathlib.Path(e).resolve() != library_src.resolve()]
    return os.pathsep.join(kept)


class Ros:
    """Environment of one master on its own port (ROS_MASTER_URI, ROS_LOG_DIR)."""

    def __init__(self, port: int, log_dir: pathlib.Path):
        self.port = port
        self.log_dir = log_dir
        # ROS_IP on loopback: the master and the nodes listen on 127.0.0.1 only, not on every network.
        self.env = {k: v for k, v in os.environ.items() if k != "ROS_HOSTNAME"}
        self.env.update(ROS_MASTER_URI=f"http://localhost:{port}", ROS_IP="127.0.0.1", ROS_LOG_DIR=str(log_dir),
                        PYTHONUNBUFFERED="1", PYTHONPATH=node_pythonpath(self.env.get("PYTHONPATH", "")))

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
                      log_path=ros.log_dir / f"{name}.log", started_wall_ns=started_wall_ns,
                      system_cpu_s=usage.system_s(exclude))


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
                      started_wall_ns=started_wall_ns, system_cpu_s=rusage.ru_stime)


def single_child(folder: pathlib.Path, what: str) -> pathlib.Path:
    entries = sorted(p for p in folder.iterdir() if p.is_dir()) if folder.is_dir() else []
    if len(entries) != 1:
        raise BenchError(f"expected one {what} under {folder}, found {len(entries)}")
    return entries[0]


@dataclasses.dataclass
class ScenarioRuns:
    """What one scenario produced, before analysis: per recorder its run (each with its own
    simulator run and publish logs)."""

    scenario: Scenario
    work_dir: pathlib.Path
    runs: Dict[str, ProcessRun]
    errors: Dict[str, str] = dataclasses.field(default_factory=dict)


def rosbag_topics(publish_logs: Sequence[pathlib.Path], scenario: Scenario) -> List[str]:
    """The topics the recorders subscribe to: what the simulator publishes (less the raw contact
    events) plus each PSM's latched contact state and each camera's camera_info."""
    from ..sim.publish_log import read_publish_log
    topics: List[str] = []
    for path in publish_logs:
        topics.extend(read_publish_log(path).topics)
    cameras = [camera_base(t) for t in topics if is_image_topic(t)]
    contacts = [f"/{arm}/contact" for arm in scenario.arms if arm.startswith("PSM")]
    return [t for t in topics if not t.startswith("/IO/")] + contacts + [f"{c}/camera_info" for c in cameras]


def camera_base(image_topic: str) -> str:
    """The camera namespace of an image topic (/endoscope/left of .../image_raw[/compressed])."""
    base = image_topic[:-len("/compressed")] if image_topic.endswith("/compressed") else image_topic
    return base[:-len("/image_raw")]


def _wait_for_file(path: pathlib.Path, timeout_s: float, process: subprocess.Popen, log: pathlib.Path) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if path.exists() and path.stat().st_size > 16:
            return
        if process.poll() is not None:
            raise BenchError(f"the simulator exited (code {process.returncode}); log: {log}")
        time.sleep(0.1)
    raise BenchError(f"the simulator wrote no publish log {path} within {timeout_s:.0f} s; log: {log}")


def _wait_for_every_camera(camera_log: pathlib.Path, timeout_s: float, process: subprocess.Popen,
                           log: pathlib.Path) -> None:
    """Until every image topic of camera_sim's publish log has published a frame: in compressed
    replay mode each camera first renders and encodes its loop, which is start-up, not its cost."""
    from ..sim.publish_log import PublishLogError, read_publish_log
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            published = read_publish_log(camera_log)
            images = [t for t in published.topics if is_image_topic(t)]
            counts = published.counts()
            if images and all(counts.get(t, 0) > 0 for t in images):
                return
        except (OSError, PublishLogError):
            pass
        if process.poll() is not None:
            raise BenchError(f"the simulator exited (code {process.returncode}); log: {log}")
        time.sleep(0.2)
    raise BenchError(f"not every camera of {camera_log} published a frame within {timeout_s:.0f} s; log: {log}")


def process_cpu_s(pid: int, system: bool = False) -> Optional[float]:
    """utime + stime (system: stime alone) of one process now; None once it is gone."""
    try:
        stat = parse_proc_stat((PROC / str(pid) / "stat").read_text())
    except (FileNotFoundError, ProcessLookupError, PermissionError):
        return None
    return ticks_to_s(stat.system_ticks if system else stat.cpu_ticks)


def machine_busy_ticks() -> Optional[Tuple[int, int]]:
    """(busy, total) jiffies of every CPU together, from the first line of /proc/stat."""
    try:
        fields = [int(v) for v in (PROC / "stat").read_text().splitlines()[0].split()[1:]]
    except (OSError, ValueError, IndexError):
        return None
    idle = fields[3] + (fields[4] if len(fields) > 4 else 0)  # idle + iowait
    return sum(fields[:8]) - idle, sum(fields[:8])


def foreign_cpu_ticks(own_root: int, table: Optional[Mapping[int, ProcStat]] = None) -> Dict[int, Tuple[str, int]]:
    """{pid: (command, CPU ticks)} of every process outside own_root's tree (other users of the
    machine, kernel threads), for foreign_cpu_s."""
    table = read_process_table() if table is None else table
    ours = descendants(own_root, {pid: stat.ppid for pid, stat in table.items()})
    return {pid: (stat.command, stat.cpu_ticks) for pid, stat in table.items() if pid not in ours}


def foreign_cpu_s(before: Mapping[int, Tuple[str, int]], after: Mapping[int, Tuple[str, int]]) -> float:
    """CPU seconds the other processes used between two foreign_cpu_ticks scans: a process seen in
    both, its increase; one that started in between, all of it. One that started and ended in
    between is not seen: a lower bound."""
    ticks = 0
    for pid, (command, now) in after.items():
        previous = before.get(pid)
        if previous is None:
            ticks += now
        elif previous[0] == command and now >= previous[1]:
            ticks += now - previous[1]
    return ticks_to_s(ticks)


def load_average() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def run_scenario(config: BenchConfig, scenario: Scenario, recorders: Sequence[str], work_dir: pathlib.Path,
                 port: int, launch_dir: pathlib.Path, log=print) -> ScenarioRuns:
    """Start a master; for each recorder in turn start the simulator (in nodelet scenarios into a
    nodelet manager started for that run), let it warm up, record, stop everything but the master.
    Each recorder gets a simulator of its own, so that no run inherits another's backlog, and in
    nodelet scenarios the recorder's end (which shuts its manager down) ends the camera with it.
    Launch files are given by path: `roslaunch surgsync <file>` refuses to choose when a workspace
    link inside the package makes the same file appear twice."""
    work_dir.mkdir(parents=True, exist_ok=True)
    log_dir = work_dir / "logs"
    log_dir.mkdir(exist_ok=True)
    ros = Ros(port, log_dir)
    result = ScenarioRuns(scenario, work_dir, {})
    with running(ros, "roscore", ["roscore", "-p", str(port)]) as roscore:
        deadline = time.monotonic() + 30
        while not ros.master_up():
            if roscore.poll() is not None or time.monotonic() > deadline:
                raise BenchError(f"roscore on port {port} did not come up (port in use?); log: {log_dir}/roscore.log")
            time.sleep(0.2)
        for recorder in recorders:
            log(f"bench: {scenario.name}: {recorder} records {config.duration_s:g} s"
                + (" (nodelet: camera_sim and the recorder in one manager)" if scenario.nodelet else ""))
            try:
                result.runs[recorder] = _simulated_run(ros, config, scenario, recorder, work_dir, launch_dir)
            except BenchError as err:
                result.errors[recorder] = str(err)
                log(f"bench: {scenario.name}: {recorder} failed: {err}")
    return result


def _simulated_run(ros: Ros, config: BenchConfig, scenario: Scenario, recorder: str, work_dir: pathlib.Path,
                   launch_dir: pathlib.Path) -> ProcessRun:
    """One recorder against a simulator started for it. In a nodelet scenario: a manager, camera_sim
    loaded into it (sim.launch manager:=...), dvrk_sim as a node, and after the warm-up the recorder
    loaded into the same manager (record_*.launch nodelet:=true start_manager:=false); the recorder
    shuts the manager down when its recording ends. The manager's CPU during the warm-up is
    camera_sim's alone: that rate is taken off its CPU during the recording to give the recorder's."""
    kin_log, camera_log = work_dir / f"{recorder}.dvrk_sim.publog", work_dir / f"{recorder}.camera_sim.publog"
    sim_command = (["roslaunch", str(launch_dir / "sim.launch"), "output:=log", f"publish_log:={kin_log}",
                    f"camera_publish_log:={camera_log}"] + scenario.sim_launch_args()
                   + ([f"manager:={NODELET_MANAGER}"] if scenario.nodelet else []))
    # The previous run's recording (gigabytes at 1080p) reaches the disk first: its writeback would
    # otherwise stall this run's writers.
    synced_from = time.monotonic()
    os.sync()
    context: Dict[str, Any] = {"sync_before_s": time.monotonic() - synced_from, "load_start": load_average()}
    with contextlib.ExitStack() as stack:
        manager = None
        if scenario.nodelet:
            manager = stack.enter_context(running(ros, f"{recorder}.manager",
                                                  ["rosrun", "nodelet", "nodelet", "manager", f"__name:={NODELET_MANAGER}"]))
            manager_monitor = stack.enter_context(TreeMonitor(manager.pid, period_s=0.1))
        sim = stack.enter_context(running(ros, f"{recorder}.sim", sim_command))
        stack.enter_context(running(ros, f"{recorder}.contact_bridge", ["roslaunch", str(launch_dir / "contact_bridge.launch")]))
        sim_log = ros.log_dir / f"{recorder}.sim.log"
        _wait_for_file(kin_log, 60, sim, sim_log)
        _wait_for_file(camera_log, 60, sim, sim_log)
        _wait_for_every_camera(camera_log, 60, sim, sim_log)  # compressed replay: every loop encoded
        sim_monitor = stack.enter_context(TreeMonitor(sim.pid, period_s=0.5))
        sim_monitored_from = time.monotonic()
        # camera_sim's own CPU rate, before any recorder takes its frames: the manager holds only it.
        settle_s = min(1.0, config.warmup_s / 3)
        time.sleep(settle_s)
        warm_from = (time.monotonic(), process_cpu_s(manager.pid) if manager else None)
        time.sleep(config.warmup_s - settle_s)
        warm_to = (time.monotonic(), process_cpu_s(manager.pid) if manager else None)
        system_at_start = process_cpu_s(manager.pid, system=True) if manager else None
        subscriber = None
        if recorder == "online" and scenario.synced_subscriber:
            echo = stack.enter_context(running(ros, "synced_echo", ["rosrun", "surgsync", "synced_echo.py"]))
            subscriber = stack.enter_context(TreeMonitor(echo.pid, period_s=0.5))
        busy_from, foreign_from, recording_from = machine_busy_ticks(), foreign_cpu_ticks(os.getpid()), time.monotonic()
        run = _record(ros, config, scenario, recorder, work_dir / recorder, [kin_log, camera_log], launch_dir)
        busy_to, foreign_to = machine_busy_ticks(), foreign_cpu_ticks(os.getpid())
        context["other_processes_cores"] = foreign_cpu_s(foreign_from, foreign_to) / (time.monotonic() - recording_from)
        context["load_end"] = load_average()
        sim_monitored_s = time.monotonic() - sim_monitored_from
        if manager is not None:
            if _wait_for_exit(manager, 20.0) is None:
                raise BenchError(f"the nodelet manager still runs 20 s after the {recorder} ended (it should shut "
                                 f"down with the recording); log: {ros.log_dir / recorder}.manager.log")
    if busy_from and busy_to and busy_to[1] > busy_from[1]:
        cores = os.cpu_count() or 1
        context["machine_busy_cores"] = cores * (busy_to[0] - busy_from[0]) / (busy_to[1] - busy_from[1])
    usage = sim_monitor.usage
    helpers = [pid for pid, command in usage.commands.items() if command in LAUNCHER_HELPERS]
    context["sim"] = {"cpu_s": usage.cpu_s([sim.pid]), "peak_rss_bytes": usage.peak_rss_sum_bytes([sim.pid]),
                      "cpu_s_by_process": usage.cpu_s_by_command([sim.pid] + helpers),
                      "monitored_s": sim_monitored_s, "cores": usage.cpu_s([sim.pid]) / sim_monitored_s}
    if subscriber is not None:
        context["subscriber"] = {"command": "synced_echo.py", "cpu_s": subscriber.usage.cpu_s(),
                                 "cores": subscriber.usage.cpu_s() / run.wall_s,
                                 "peak_rss_bytes": subscriber.usage.peak_rss_sum_bytes()}
    if manager is not None:
        run = _with_manager_share(run, manager_monitor.usage, manager.pid, warm_from, warm_to, system_at_start or 0.0,
                                  context)
    run.kin_publish_log, run.camera_publish_log, run.context = kin_log, camera_log, context
    return run


def _with_manager_share(run: ProcessRun, usage: TreeUsage, manager_pid: int, warm_from, warm_to,
                        system_at_start_s: float, context: Dict[str, Any]) -> ProcessRun:
    """The recorder's CPU in a nodelet scenario: its load client (what measured_run saw) plus the
    manager's CPU from the recorder's start to the manager's exit, less camera_sim's rate measured
    in the warm-up (the manager held only camera_sim then) over the same time. Its kernel share is
    the manager's during the recording (camera_sim's included: the two cannot be told apart)."""
    total_s = usage.cpu_s([p for p in usage.cpu_ticks if p != manager_pid])
    system_s = max(0.0, usage.system_s([p for p in usage.cpu_ticks if p != manager_pid]) - system_at_start_s)
    at_start_s = warm_to[1] if warm_to[1] is not None else 0.0
    rate = None
    if warm_from[1] is not None and warm_to[1] is not None and warm_to[0] > warm_from[0]:
        rate = (warm_to[1] - warm_from[1]) / (warm_to[0] - warm_from[0])
    during_s = max(0.0, total_s - at_start_s)
    camera_sim_s = (rate or 0.0) * run.wall_s
    context["manager"] = {"cpu_s_during_recording": during_s, "system_cpu_s_during_recording": system_s,
                          "camera_sim_cpu_s_per_s": rate, "camera_sim_cpu_s": camera_sim_s,
                          "peak_rss_bytes": usage.peak_rss_sum_bytes([p for p in usage.cpu_ticks if p != manager_pid])}
    return dataclasses.replace(run, cpu_s=run.cpu_s + max(0.0, during_s - camera_sim_s),
                               system_cpu_s=(run.system_cpu_s or 0.0) + system_s,
                               peak_rss_bytes=max(run.peak_rss_bytes, context["manager"]["peak_rss_bytes"]),
                               processes={**run.processes, manager_pid: "nodelet manager"})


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
                    f"duration:={duration:g}", "output:=screen"] + scenario.recorder_launch_args()
                   + (["start_manager:=false", f"manager:={NODELET_MANAGER}"] if scenario.nodelet else []))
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
    os.sync()  # as before a recording: earlier runs' writeback must not stall this one
    load_start, busy_from, foreign_from, started = load_average(), machine_busy_ticks(), foreign_cpu_ticks(os.getpid()), \
        time.monotonic()
    run = exact_run(ros, "detached_match", command, timeout_s)
    busy_to, foreign_to = machine_busy_ticks(), foreign_cpu_ticks(os.getpid())
    run.context = {"load_start": load_start, "load_end": load_average(),
                   "other_processes_cores": foreign_cpu_s(foreign_from, foreign_to) / (time.monotonic() - started)}
    if busy_from and busy_to and busy_to[1] > busy_from[1]:
        run.context["machine_busy_cores"] = (os.cpu_count() or 1) * (busy_to[0] - busy_from[0]) / (busy_to[1] - busy_from[1])
    if run.returncode != 0:
        raise BenchError(f"detached_match exited with code {run.returncode}; log: {run.log_path}")
    run.output = single_child(data_root / "offline_data", "detached_match clip")
    run.disk = bytes_on_disk(run.output)
    return run


def read_bag_stamps(bag: pathlib.Path, out: pathlib.Path, log_dir: pathlib.Path, script: pathlib.Path,
                    timeout_s: float = 900) -> Dict[str, Dict[str, np.ndarray]]:
    """{"stamps": {topic: ns}, "pixel": {image topic: (n, 2) array of (stamp, decoded pixel time)}}
    of a bag, via bench/bag_stamps.py."""
    run = exact_run(Ros(0, log_dir), "bag_stamps", ["python3", str(script), str(bag), str(out)], timeout_s)
    if run.returncode != 0:
        raise BenchError(f"reading {bag} failed; log: {run.log_path}")
    with np.load(out) as data:
        result: Dict[str, Dict[str, np.ndarray]] = {"stamps": {}, "pixel": {}}
        for key in data.files:
            kind = next(k for k in result if key.startswith(k + "/"))
            result[kind][key[len(kind):]] = data[key]
    return result
