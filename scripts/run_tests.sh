#!/usr/bin/env bash
# Run every test suite (gtest, rostest through catkin; pytest) and print one summary.
# Exits non-zero if any test failed or any suite produced no result.
set -uo pipefail
source "$(dirname "$0")/common.sh"
surgsync_source_ws || exit 1
# rostest's masters and the nodes of every test listen on loopback only.
export ROS_IP=127.0.0.1
# The Python tests of native code (the PNG encoder library) fail rather than skip when it is missing.
export SURGSYNC_REQUIRE_NATIVE=1
results="${SURGSYNC_WS}/build/test_results/surgsync"
rm -rf "${results}"
mkdir -p "${results}"
cd "${SURGSYNC_WS}"
jobs="${SURGSYNC_JOBS:-$(nproc)}"
# gtest and rostest: build the test targets, then run them one after another (-j1: integration
# tests start real nodes and measure rates; running two at once on 2 cores skews them).
catkin_make tests -j"${jobs}" >"${SURGSYNC_WS}/log/build_tests.log" 2>&1 \
  || { tail -40 "${SURGSYNC_WS}/log/build_tests.log"; echo "surgsync: building the tests failed"; exit 1; }
catkin_make run_tests -j1 2>&1 | grep -E '^(\[ROSTEST\]|\[ROSUNIT\]|\[ RUN|\[  FAILED|\[  PASSED|SUMMARY|FAILURE|ERROR|-- run_tests)' || true
cd "${SURGSYNC_ROOT}"
python3 -m pytest -q -p no:cacheprovider test/python --junitxml="${results}/pytest-python.xml" "$@"
python3 "${SURGSYNC_ROOT}/scripts/test_summary.py" "${results}"
