#!/usr/bin/env python3
"""Sum the JUnit XML files of every suite (gtest, rostest, pytest) into one closing line.

Exit status 1 when a test failed or errored, or when no test ran at all.
"""
import pathlib
import sys
import xml.etree.ElementTree as ET


def count(path):
    """(tests, failures, errors, skipped) of one JUnit file; an unreadable file counts as an error."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError:
        return 1, 0, 1, 0
    suites = [root] if root.tag == "testsuite" else root.findall("testsuite")
    totals = [0, 0, 0, 0]
    for suite in suites:
        case_failures = case_errors = 0
        for case in suite.iter("testcase"):
            totals[0] += 1
            if case.find("failure") is not None:
                case_failures += 1
            elif case.find("error") is not None:
                case_errors += 1
            elif case.find("skipped") is not None:
                totals[3] += 1
        # Errors with no test case of their own (unittest's setUpClass, a module that does not
        # import: rosunit writes errors="1" and no <testcase>) count too, one test each.
        extra = max(0, _int(suite.get("errors")) - case_errors) + max(0, _int(suite.get("failures")) - case_failures)
        totals[0] += extra
        totals[1] += case_failures
        totals[2] += case_errors + extra
    return tuple(totals)


def _int(text):
    try:
        return int(text or 0)
    except ValueError:
        return 0


def main(results_dir):
    files = sorted(pathlib.Path(results_dir).rglob("*.xml"))
    tests = failed = skipped = 0
    for path in files:
        t, f, e, s = count(path)
        tests += t
        failed += f + e
        skipped += s
        if f + e:
            print(f"FAILED in {path.relative_to(results_dir)}: {f} failures, {e} errors")
        if path.name.startswith("MISSING"):
            print(f"MISSING result: {path.name}")
    passed = tests - failed - skipped
    print(f"summary: {passed} passed, {failed} failed, {skipped} skipped")
    return 0 if tests and not failed else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
