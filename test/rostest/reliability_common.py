"""Helpers shared by the reliability rostest checks (imported, not a test itself)."""
import pathlib
import subprocess
import time

from catkin.find_in_workspaces import find_in_workspaces

REPO = pathlib.Path(__file__).resolve().parents[2]
RECORDER_EXECUTABLES = {"online": "online_recorder", "offline": "raw_logger"}
# Where each recorder puts its output under data_root, and the file that shows frames arriving.
OUTPUT_FOLDER = {"online": "online", "offline": "offline_raw"}


def executable(name):
    """The node built in this workspace (rosrun would also see the other workspaces in the repo)."""
    found = find_in_workspaces(project="surgsync", path=name, search_dirs=["libexec"])
    if not found:
        raise AssertionError(f"{name} is not built in this workspace")
    return found[0]


def start_recorder(kind, name, data_root, *params, log_dir=None, stdin=None):
    """online_recorder or raw_logger as a child process, output to <log_dir>/<name>.log; `stdin` a
    file descriptor (a pty's, for the `q` key) or None."""
    log_path = pathlib.Path(log_dir or data_root) / f"{name}.log"
    log_path.parent.mkdir(parents=True, exist_ok=True)
    log = open(log_path, "w")
    process = subprocess.Popen([executable(RECORDER_EXECUTABLES[kind]), f"__name:={name}",
                                f"_data_root:={data_root}", *params], stdout=log, stderr=subprocess.STDOUT,
                               stdin=stdin if stdin is not None else subprocess.DEVNULL)
    process.log_path = log_path
    return process


def output_dirs(kind, data_root):
    folder = pathlib.Path(data_root) / OUTPUT_FOLDER[kind]
    return sorted((p for p in folder.iterdir() if p.name.isdigit()), key=lambda p: int(p.name)) \
        if folder.is_dir() else []


def frames_so_far(kind, output_dir):
    """Frames on disk so far: online time_syn files, offline left timetable lines."""
    if kind == "online":
        return sum(1 for _ in (output_dir / "time_syn").glob("*.json")) if (output_dir / "time_syn").is_dir() else 0
    table = output_dir / "meta" / "left_timetable.json"
    return table.read_text().count("\n") if table.exists() else 0


def wait_for_frames(kind, data_root, count, timeout_s=60, process=None, existing=()):
    """The newest output folder, not one of `existing` (those there before the recorder started),
    once it holds `count` frames."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        dirs = [d for d in output_dirs(kind, data_root) if d not in existing]
        if dirs and frames_so_far(kind, dirs[-1]) >= count:
            return dirs[-1]
        if process is not None and process.poll() is not None:
            raise AssertionError(f"{kind} recorder exited ({process.returncode}) before {count} frames: "
                                 f"{process.log_path.read_text()[-2000:]}")
        time.sleep(0.1)
    raise AssertionError(f"no {count} {kind} frames under {data_root} within {timeout_s} s")


def peak_rss_mb(pid):
    """VmHWM of a running process (MB)."""
    for line in pathlib.Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024.0
    raise AssertionError(f"no VmHWM for pid {pid}")
