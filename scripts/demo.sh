#!/usr/bin/env bash
# `make demo`: the whole product on the simulator, each stage with the command a lab user types.
#   1. simulator: launch/sim.launch, every topic's measured rate (nodes/topic_rates)
#   2. online recording: record_online.launch sim:=true duration:=10, then its report
#   3. offline recording: record_offline.launch sim:=true duration:=10, then detached_match.py
#   4. toolbox: process.py (rectify, reproject heatmaps, quality) and sync_report.py with its PNGs
# Every master runs on a free port of this machine's loopback. Output under build/demo/ (or
# SURGSYNC_DEMO_ROOT). SURGSYNC_DEMO_SECONDS sets the recording length (default 10);
# SURGSYNC_DEMO_SIM_ARGS passes simulator args, e.g. "width:=1280 height:=720".
set -euo pipefail
source "$(dirname "$0")/common.sh"
surgsync_source_ws
record_s="${SURGSYNC_DEMO_SECONDS:-10}"
demo_root="${SURGSYNC_DEMO_ROOT:-${SURGSYNC_ROOT}/build/demo}"
read -r -a sim_args <<<"${SURGSYNC_DEMO_SIM_ARGS:-}"
mkdir -p "${ROS_LOG_DIR}" "${demo_root}"
export ROS_IP=127.0.0.1  # masters and nodes of the demo talk over loopback only

free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
newest() { ls -1d "$1"/*/ 2>/dev/null | sed 's:/$::' | sort -t/ -k"$(($(tr -dc / <<<"$1" | wc -c) + 2))" -n | tail -1; }

# Record for record_s seconds with a recorder launch file (sim:=true starts the simulator with it),
# on a fresh master; the launch ends when the recorder does.
record() {
  local launch_file="$1" log="${ROS_LOG_DIR}/demo_$2.log" port
  echo "== $3: roslaunch surgsync ${launch_file} sim:=true duration:=${record_s}"
  port="$(free_port)"
  ROS_MASTER_URI="http://127.0.0.1:${port}" roslaunch -p "${port}" surgsync "${launch_file}" sim:=true \
    duration:="${record_s}" data_root:="${demo_root}" "${sim_args[@]}" >"${log}" 2>&1 \
    || { tail -30 "${log}"; echo "demo: the $2 recording failed (log: ${log})"; exit 1; }
}

launch_pid=""
stop_launch() {
  if [ -n "${launch_pid}" ] && kill -0 "${launch_pid}" 2>/dev/null; then
    kill -INT "${launch_pid}"
    for _ in $(seq 100); do kill -0 "${launch_pid}" 2>/dev/null || break; sleep 0.2; done
    kill -TERM "${launch_pid}" 2>/dev/null || true
  fi
  [ -z "${launch_pid}" ] || wait "${launch_pid}" 2>/dev/null || true
  launch_pid=""
}
trap stop_launch EXIT

echo "== 1/4 simulator =========================================================================="
port="$(free_port)"
export ROS_MASTER_URI="http://127.0.0.1:${port}"
rates_json="${demo_root}/topic_rates.json"
roslaunch -p "${port}" surgsync sim.launch output:=log "${sim_args[@]}" >"${ROS_LOG_DIR}/demo_sim.log" 2>&1 &
launch_pid=$!
for _ in $(seq 60); do
  rostopic list 2>/dev/null | grep -q '^/endoscope/left/image_raw$' && break
  kill -0 "${launch_pid}" 2>/dev/null || { tail -20 "${ROS_LOG_DIR}/demo_sim.log"; echo "demo: sim.launch exited"; exit 1; }
  sleep 0.5
done
rosrun surgsync topic_rates _duration_s:=5 _settle_s:=1.5 _json:="${rates_json}"
expected=("$(rosparam get /dvrk_sim/rate_hz)" "$(rosparam get /camera_sim/stereo_rate_hz)" \
  "$(rosparam get /camera_sim/side_rate_hz)")
python3 - "${rates_json}" "${expected[@]}" <<'PY'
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
stop_launch

record record_online.launch online "2/4 online recording"
online_clip="$(newest "${demo_root}/online")"
python3 - "${online_clip}" <<'PY'
import json, sys
report = json.load(open(f"{sys.argv[1]}/recording_report.json"))
rate, lat = report["rate_hz"], report["latency_ms"]["all_topics"]
print(f"clip {report['clip']}: {report['packets_written']} synchronized packets written of "
      f"{report['references_received']} left images received; {rate['mean']:.2f} ± {rate['std']:.2f} packets/s")
print(f"latency to the left image over all topics: mean {lat['mean']:.3f} ms, median {lat['median']:.3f}, "
      f"p99 {lat['p99']:.3f}, max {lat['max']:.3f}")
drops = report["drops"]
print(f"drops: {drops['match_total']} unmatched references, {drops['queue_overflow']} queue overflows")
PY
rosrun surgsync validate_clip.py --no-images "${online_clip}"

record record_offline.launch offline "3/4 offline recording"
raw_dir="$(newest "${demo_root}/offline_raw")"
python3 - "${raw_dir}" <<'PY'
import json, sys
report = json.load(open(f"{sys.argv[1]}/meta/recording_report.json"))
for name, camera in report["cameras"].items():
    print(f"{name}: {camera['frames_written']} frames written of {camera['frames_received']} received "
          f"({camera['frames_dropped']} dropped by the logger, {camera['frames_missing_upstream']} lost upstream)")
samples = sum(topic["samples"] for topic in report["topics"].values())
print(f"{len(report['topics'])} kinematic/contact logs, {samples} samples")
PY
echo "-- rosrun surgsync detached_match.py ${raw_dir} --fps 30 --out ${demo_root}"
rosrun surgsync detached_match.py "${raw_dir}" --fps 30 --out "${demo_root}" --no-progress
offline_clip="$(newest "${demo_root}/offline_data")"
rosrun surgsync validate_clip.py --no-images "${offline_clip}"

echo "== 4/4 toolbox ============================================================================"
rosrun surgsync process.py "${online_clip}" --stages rectify,reproject,quality
rosrun surgsync sync_report.py "${online_clip}"
rosrun surgsync sync_report.py "${offline_clip}"
echo "demo done: online clip ${online_clip} (processed: ${online_clip}/preprocess/),"
echo "           offline clip ${offline_clip}, raw log ${raw_dir}"
