"""Helpers shared by the reliability rostest checks (imported, not a test itself)."""
import pathlib
import subprocess
import sys
import time
import unittest
import xml.etree.ElementTree as ET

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


def wait_until(condition, timeout_s, what, alive=(), poll_s=0.05):
    """Poll condition() until it returns something truthy (returned) or raise AssertionError saying
    `what` did not happen within timeout_s. `alive`: child processes (with a log_path, as
    start_recorder makes them) that must keep running meanwhile: one that exits fails at once, with
    the end of its log."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = condition()
        if value:
            return value
        for process in alive:
            if process.poll() is not None:
                log = pathlib.Path(process.log_path).read_text()[-2000:] if hasattr(process, "log_path") else ""
                raise AssertionError(f"{process.args[0]} exited ({process.returncode}) before {what}: {log}")
        if time.monotonic() > deadline:
            raise AssertionError(f"{what}: not within {timeout_s} s")
        time.sleep(poll_s)


def wait_for_frames(kind, data_root, count, timeout_s=60, process=None, existing=()):
    """The newest output folder, not one of `existing` (those there before the recorder started),
    once it holds `count` frames."""
    def ready():
        dirs = [d for d in output_dirs(kind, data_root) if d not in existing]
        return dirs[-1] if dirs and frames_so_far(kind, dirs[-1]) >= count else None
    return wait_until(ready, timeout_s, f"{count} {kind} frames under {data_root}",
                      alive=[process] if process is not None else ())


def peak_rss_mb(pid):
    """VmHWM of a running process (MB)."""
    for line in pathlib.Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024.0
    raise AssertionError(f"no VmHWM for pid {pid}")


INJECTION_LATE = "injection late"


def rosrun_counting_skips(package, test_name, case, argv):
    """rostest.rosrun, with skips and unexpected successes in the result file.

    rosunit's XML runner writes a skipped case as passed and drops unexpected successes, so an
    'injection late' skip would go uncounted and a known defect marked expectedFailure would stay
    silent once fixed. Here every skip becomes <skipped message=reason/> (scripts/test_summary.py
    counts it) and every unexpected success a <failure> saying to remove the marker."""
    import rostest
    import rosunit.xmlrunner as xmlrunner

    outcomes = {}

    def add_skip(result, test, reason):
        unittest.TestResult.addSkip(result, test, reason)
        outcomes[test.id()] = ("skipped", reason)

    def add_unexpected_success(result, test):
        unittest.TestResult.addUnexpectedSuccess(result, test)
        outcomes[test.id()] = ("failure", "unexpected success: the known defect this expected failure "
                                          "documents is fixed; remove the expectedFailure marker and "
                                          "update docs/reliability.md")

    xmlrunner._XMLTestResult.addSkip = add_skip
    xmlrunner._XMLTestResult.addUnexpectedSuccess = add_unexpected_success
    result_file = next((arg.split(":", 1)[1] for arg in argv if arg.startswith("--gtest_output=xml:")), None)
    try:
        rostest.rosrun(package, test_name, case, argv)
    finally:
        for test_id, (kind, message) in outcomes.items():
            print(f"{test_name}: {test_id.rsplit('.', 1)[-1]}: {kind}: {message}", file=sys.stderr)
        if result_file and outcomes and pathlib.Path(result_file).is_file():
            _mark_outcomes(pathlib.Path(result_file), outcomes)
    if any(kind == "failure" for kind, _ in outcomes.values()):
        sys.exit(1)


def _mark_outcomes(path, outcomes):
    tree = ET.parse(path)
    suite = tree.getroot()
    failures = 0
    for case in suite.iter("testcase"):
        outcome = outcomes.get(f"{case.get('classname')}.{case.get('name')}")
        if outcome is None:
            continue
        kind, message = outcome
        ET.SubElement(case, kind, {"message": message, "type": ""}).text = message
        failures += kind == "failure"
    suite.set("failures", str(int(suite.get("failures", "0")) + failures))
    suite.set("skipped", str(sum(1 for kind, _ in outcomes.values() if kind == "skipped")))
    tree.write(path, encoding="utf-8", xml_declaration=True)
