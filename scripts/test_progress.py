#!/usr/bin/env python3
"""One line per test suite while `make test` runs (the full output goes to a log file).

    catkin_make run_tests ... | tee LOG | test_progress.py suites RESULTS_DIR
        one line per gtest/rostest suite as catkin's run_tests.py verifies its result file:
        "test: rostest reliability_faults: passed, 18 checks (1 skipped) in 24.3 s"; for a suite that
        failed, the last TAIL lines of its own output follow.
    pytest -q ... | tee LOG | test_progress.py pytest
        "test: pytest NN%" at most every 10 %, then pytest's closing line; the last TAIL lines
        of the output when a test failed.
Exit status 0 (the verdict is scripts/test_summary.py's, from the result files).
"""
import pathlib
import re
import sys
import time

from test_summary import count

TAIL = 40
EXECUTE = "-- run_tests.py: execute commands"
VERIFY = re.compile(r'^-- run_tests\.py: verify result "(.+)"$')
ROSTEST_LOG = re.compile(r"^\.\.\. logging to (\S+/rostest-\S+\.log)$")
ROSTEST_FILE = re.compile(r"(/\S+\.test)\s*$")
TEST_NAME = re.compile(r'test-name="([^"]+)"')
FAILURE_MARKERS = ("][FAILURE]", "][ERROR]", "... FAILURE!", "... ERROR!", "[  FAILED  ]", "did not generate test results")
PYTEST_PROGRESS = re.compile(r"\[ *(\d+)%\]$")
PYTEST_END = re.compile(r"^=* ?(\d+ (passed|failed|error|errors|skipped|xfailed|xpassed|deselected).* in [\d.]+s.*?) ?=*$")


def say(line):
    print(line, flush=True)


def suite_name(path):
    """rostest-test_rostest_reliability_faults.xml -> ('rostest', 'reliability_faults')."""
    stem = path.stem
    for kind, prefix in (("rostest", "rostest-test_rostest_"), ("gtest", "gtest-"), ("missing", "MISSING-")):
        if stem.startswith(prefix):
            return kind, stem[len(prefix):]
    return "suite", stem


def suite_time_s(path):
    import xml.etree.ElementTree as ET
    try:
        return float(ET.parse(path).getroot().get("time", "nan"))
    except (ET.ParseError, OSError, ValueError):
        return float("nan")


def report_suite(path, started_wall_s, output):
    """The one line for a verified result file (+ the rostest checks' own files written meanwhile)."""
    kind, name = suite_name(path)
    if kind == "missing" or not path.is_file():
        say(f"test: {name}: FAILED: no result file ({path.name})")
        return False
    files = [path]
    if kind == "rostest":  # the checks' own results: rosunit-<test-name>.xml of the .test file run
        files += checks_results(path.parent, output, started_wall_s)
    tests = failed = skipped = 0
    for result in files:
        t, f, e, s = count(result)
        tests, failed, skipped = tests + t, failed + f + e, skipped + s
    checks = tests - (1 if kind == "rostest" else 0)  # the rostest file itself is one case
    skipped_text = f" ({skipped} skipped)" if skipped else ""
    seconds = suite_time_s(path)
    verdict = f"FAILED ({failed} failed)" if failed else "passed"
    say(f"test: {kind} {name}: {verdict}, {checks} check{'s' if checks != 1 else ''}{skipped_text} "
        f"in {seconds:.1f} s")
    if failed:
        excerpt = failure_excerpt(output)
        if not any(marker in line for line in excerpt for marker in FAILURE_MARKERS):
            excerpt += checks_output_tail(output, started_wall_s)  # e.g. a setUpClass error
        for line in excerpt:
            say(f"    {line}")
    return not failed


def checks_output_tail(output, started_wall_s):
    """The end of the checks node's own stdout log (where a setUpClass traceback goes; rostest only
    says 'ERRORS: 1'): <ROS_LOG_DIR>/<run id>/<test-name>-*-stdout.log."""
    log_dir = next((pathlib.Path(m.group(1)).parent for m in map(ROSTEST_LOG.search, output) if m), None)
    launch = next((pathlib.Path(m.group(1)) for m in map(ROSTEST_FILE.search, output) if m), None)
    if log_dir is None or launch is None or not launch.is_file():
        return []
    tails = []
    for name in TEST_NAME.findall(launch.read_text()):
        logs = [p for p in log_dir.glob(f"*/{name}-*-stdout.log") if p.stat().st_mtime >= started_wall_s]
        if logs:
            newest = max(logs, key=lambda p: p.stat().st_mtime)
            tails += [f"--- {newest} (end):"] + newest.read_text(errors="replace").splitlines()[-TAIL:]
    return tails


def checks_results(results_dir, output, started_wall_s):
    """rosunit-<test-name>.xml for each <test test-name=...> of the .test file on the rostest command
    line (else the rosunit files written since the suite started)."""
    for line in output:
        launch = ROSTEST_FILE.search(line) if "rostest" in line else None
        if launch and pathlib.Path(launch.group(1)).is_file():
            names = TEST_NAME.findall(pathlib.Path(launch.group(1)).read_text())
            return [results_dir / f"rosunit-{name}.xml" for name in names
                    if (results_dir / f"rosunit-{name}.xml").is_file()]
    return [p for p in results_dir.glob("rosunit-*.xml") if p.stat().st_mtime >= started_wall_s]


def failure_excerpt(output):
    """From the first failure marker on (rostest and gtest print each failure, then a summary), at
    most 1.5 TAIL lines; the last TAIL lines when there is no marker (a crash)."""
    first = next((i for i, line in enumerate(output) if any(m in line for m in FAILURE_MARKERS)), None)
    return output[-TAIL:] if first is None else output[first:first + TAIL * 3 // 2]


def follow_suites(results_dir):
    output, started = [], time.time()
    for raw in sys.stdin:
        line = raw.rstrip("\n")
        if line.startswith(EXECUTE):
            output, started = [], time.time()
            continue
        match = VERIFY.match(line)
        if match:
            report_suite(pathlib.Path(match.group(1)), started, output)
            output = []
            continue
        output.append(line)
    return 0


def follow_pytest():
    output, next_percent, closing = [], 10, None
    for raw in sys.stdin:
        line = raw.rstrip("\n")
        output.append(line)
        del output[:-TAIL]
        progress = PYTEST_PROGRESS.search(line)
        if progress and int(progress.group(1)) >= next_percent:
            percent = int(progress.group(1))
            say(f"test: pytest {percent}%")
            next_percent = (percent // 10 + 1) * 10
        end = PYTEST_END.match(line.strip())
        if end:
            closing = end.group(1)
    failed = closing is None or re.search(r"\d+ (failed|error)", closing) is not None
    say(f"test: pytest: {closing or 'no closing line (see the log)'}")
    if failed:
        for line in output:
            say(f"    {line}")
    return 0


def main(argv):
    if argv[:1] == ["suites"] and len(argv) == 2:
        return follow_suites(argv[1])
    if argv == ["pytest"]:
        return follow_pytest()
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
