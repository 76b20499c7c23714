#!/usr/bin/env bash
# make bench: every benchmark scenario against the simulator (bench/run.py; not part of make test).
# Arguments are passed on, e.g. `bash scripts/bench.sh --quick --scenario paper`.
set -uo pipefail
source "$(dirname "$0")/common.sh"
surgsync_source_ws || exit 1
export PYTHONPATH="${SURGSYNC_ROOT}/src${PYTHONPATH:+:${PYTHONPATH}}"
exec python3 "${SURGSYNC_ROOT}/bench/run.py" "$@"
