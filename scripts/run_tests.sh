#!/usr/bin/env bash
# Run every test suite (gtest, rostest through catkin; pytest) and print one summary.
# Quiet: each step's full output goes to a log file under the workspace's log/; the terminal gets
# one line per stage and per suite (scripts/test_progress.py), and the end of a failed suite's
# output. The last line is always scripts/test_summary.py's "summary: N passed, N failed, N skipped"
# (CI reads it). Exits non-zero if any test failed or any suite produced no result.
set -uo pipefail
source "$(dirname "$0")/common.sh"
surgsync_source_ws || exit 1
# rostest's masters and the nodes of every test listen on loopback only.
export ROS_IP=127.0.0.1
# The Python tests of native code (the PNG encoder library) fail rather than skip when it is missing.
export SURGSYNC_REQUIRE_NATIVE=1
results="${SURGSYNC_WS}/build/test_results/surgsync"
logs="${SURGSYNC_WS}/log"
rm -rf "${results}"
mkdir -p "${results}" "${logs}"
cd "${SURGSYNC_WS}"
jobs="${SURGSYNC_JOBS:-$(nproc)}"
start_s=${SECONDS}
# gtest and rostest: build the test targets, then run them one after another (-j1: integration
# tests start real nodes; running two at once on 2 cores starves them).
echo "test: building the test targets (log: ${logs}/build_tests.log)"
if ! surgsync_logged_make test "${logs}/build_tests.log" catkin_make tests -j"${jobs}"; then
  tail -40 "${logs}/build_tests.log"
  echo "test: building the tests FAILED (log: ${logs}/build_tests.log)"
  exit 1
fi
echo "test: gtest and rostest suites, one at a time (log: ${logs}/run_tests.log)"
catkin_make run_tests -j1 2>&1 | tee "${logs}/run_tests.log" \
  | python3 "${SURGSYNC_ROOT}/scripts/test_progress.py" suites "${results}"
cd "${SURGSYNC_ROOT}"
echo "test: pytest test/python (log: ${logs}/pytest.log)"
# The venv's python (scripts/install_venv.sh) where it exists: it has pyarrow for the LeRobot export.
"${SURGSYNC_PYTHON}" -m pytest -q -p no:cacheprovider test/python --junitxml="${results}/pytest-python.xml" "$@" 2>&1 \
  | tee "${logs}/pytest.log" | python3 "${SURGSYNC_ROOT}/scripts/test_progress.py" pytest
echo "test: all suites run in $((SECONDS - start_s)) s"
python3 "${SURGSYNC_ROOT}/scripts/test_summary.py" "${results}"
