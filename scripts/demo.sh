#!/usr/bin/env bash
# `make demo`: start the simulated dVRK and cameras (launch/sim.launch) on a private master,
# measure every topic's rate for a few seconds (nodes/topic_rates), print the table, shut down.
# Extra arguments go to roslaunch, e.g. `bash scripts/demo.sh arms:="PSM1 PSM2 PSM3 ECM"`.
set -euo pipefail
source "$(dirname "$0")/common.sh"
surgsync_source_ws
duration_s="${SURGSYNC_DEMO_SECONDS:-5}"
port="$(python3 -c 'import socket; s=socket.socket(); s.bind(("localhost", 0)); print(s.getsockname()[1])')"
export ROS_MASTER_URI="http://localhost:${port}"
mkdir -p "${ROS_LOG_DIR}"
report="$(mktemp /tmp/surgsync-demo-rates.XXXXXX.json)"
launch_log="${ROS_LOG_DIR}/demo_sim_launch.log"

roslaunch -p "${port}" "${SURGSYNC_ROOT}/launch/sim.launch" output:=log "$@" >"${launch_log}" 2>&1 &
launch_pid=$!
stop_sim() {
  if kill -0 "${launch_pid}" 2>/dev/null; then
    kill -INT "${launch_pid}"
    for _ in $(seq 50); do kill -0 "${launch_pid}" 2>/dev/null || break; sleep 0.2; done
    kill -TERM "${launch_pid}" 2>/dev/null || true
  fi
  wait "${launch_pid}" 2>/dev/null || true
  rm -f "${report}"
}
trap stop_sim EXIT

echo "surgsync demo: simulator starting on master ${ROS_MASTER_URI} (log: ${launch_log})"
for _ in $(seq 60); do
  if rostopic list 2>/dev/null | grep -q '^/side/image_raw$\|^/endoscope/left/image_raw$'; then break; fi
  kill -0 "${launch_pid}" 2>/dev/null || { tail -20 "${launch_log}"; echo "surgsync demo: sim.launch exited"; exit 1; }
  sleep 0.5
done
"${SURGSYNC_WS}/devel/lib/surgsync/topic_rates" _duration_s:="${duration_s}" _settle_s:=1.5 _json:="${report}"
expected=("$(rosparam get /dvrk_sim/rate_hz)" "$(rosparam get /camera_sim/stereo_rate_hz)" \
  "$(rosparam get /camera_sim/side_rate_hz)")
python3 - "${report}" "${expected[@]}" <<'PY'
import json, sys
rates = json.load(open(sys.argv[1]))
arm_hz, stereo_hz, side_hz = (float(v) for v in sys.argv[2:5])
def expected_hz(topic):
    if topic.startswith("/endoscope/"):
        return stereo_hz
    return side_hz if topic.startswith("/side/") else arm_hz
# Contact inputs are events (published on change only): counted apart. A stream is "at its rate"
# when this subscriber received at least 90 % of its nominal rate.
streams = {t: r for t, r in rates.items() if not t.startswith("/IO/")}
at_rate = [t for t, r in streams.items() if (r["arrival_hz"] or 0) >= 0.9 * expected_hz(t)]
events = sum(r["messages"] for t, r in rates.items() if t.startswith("/IO/"))
print(f"simulator running, {len(at_rate)} topics at their rates (of {len(streams)} streams; "
      f"{len(rates) - len(streams)} contact inputs with {events} events)")
for t in sorted(set(streams) - set(at_rate)):
    print(f"  below its rate: {t}: {streams[t]['arrival_hz'] or 0:.1f} Hz received, "
          f"{expected_hz(t):.1f} Hz nominal")
PY
