#!/usr/bin/env bash
# Benchmark of the offline path at the simulator's default rates (1080p stereo 60 Hz + side 30 Hz,
# PSM1 PSM2 ECM at 1 kHz): raw_logger for SECONDS, then detached_match.py on the log. Prints, per
# camera, frames published (in the recorded span) vs written, the logger's CPU use, and the
# matching time per recorded second. A benchmark, not a test: the figures depend on the machine
# and its load. Needs a built workspace (make build, or SURGSYNC_WS=...).
#   [SIM_ARGS="width:=1280 height:=720"] [MATCH_ARGS="--fps 10"] [SKIP_MATCH=1] bash bench/offline_logger_bench.sh [SECONDS=10] [PORT=11611] [record_offline.launch args...]
set -euo pipefail
source "$(dirname "$0")/../scripts/common.sh"
surgsync_source_ws
seconds="${1:-10}"; port="${2:-11611}"; shift $(( $# > 2 ? 2 : $# )) || true
work="$(mktemp -d /tmp/surgsync_offline_bench_XXXX)"
export ROS_MASTER_URI="http://localhost:${port}" ROS_IP=127.0.0.1 ROS_LOG_DIR="${work}/log"
pids=()
cleanup() { for pid in "${pids[@]}"; do kill -INT "${pid}" 2>/dev/null || true; done; sleep 2
            for pid in "${pids[@]}"; do kill "${pid}" 2>/dev/null || true; done; }
trap cleanup EXIT
roscore -p "${port}" >"${work}/roscore.log" 2>&1 & pids+=($!)
sleep 3
# shellcheck disable=SC2086
roslaunch -p "${port}" surgsync sim.launch ${SIM_ARGS:-} publish_log:="${work}/kin_publish.bin" \
  camera_publish_log:="${work}/camera_publish.bin" >"${work}/sim.log" 2>&1 & pids+=($!)
roslaunch -p "${port}" surgsync contact_bridge.launch >"${work}/contact.log" 2>&1 & pids+=($!)
sleep 5  # the simulator warms up
roslaunch -p "${port}" surgsync record_offline.launch duration:="${seconds}" side_camera:=true \
  data_root:="${work}/data" "$@" >"${work}/logger.log" 2>&1
sleep 2  # publish logs are flushed once a second
raw="${work}/data/offline_raw/0"
python3 - "${raw}" "${work}/camera_publish.bin" <<'PY'
import json, sys
from surgsync.rawlog import reader as rawlog
from surgsync.sim.publish_log import read_publish_log
raw, published = sys.argv[1], read_publish_log(sys.argv[2])
report = json.load(open(f"{raw}/meta/recording_report.json"))
topics = {"left": "/endoscope/left/image_raw", "right": "/endoscope/right/image_raw", "side1": "/side/image_raw"}
for stem, topic in topics.items():
    table = rawlog.read_timetable(f"{raw}/meta/{stem}_timetable.json")
    stamps = published.topic_records(topic)["stamp_ns"]
    span = stamps[(stamps >= table.stamps_ns[0]) & (stamps <= table.stamps_ns[-1])] if len(table) else stamps[:0]
    camera = report["cameras"][stem]
    print(f"{stem}: published {len(span)} in the recorded span, received {camera['frames_received']}, "
          f"written {camera['frames_written']}, dropped {camera['frames_dropped']}, "
          f"{camera['written_rate_hz']:.2f} Hz written, {camera['encode_ms_per_frame']:.1f} ms/frame encode, "
          f"max queue {camera['max_queue_depth']}")
samples = sum(t["samples"] for t in report["topics"].values())
print(f"kinematics: {samples} samples in {len(report['topics'])} topics; logger CPU "
      f"{report['cpu_cores_used']:.2f} cores over {report['wall_time_s']:.1f} s; {report['total_bytes'] / 1e6:.0f} MB")
PY
cleanup; pids=()  # matching runs alone, as after a session
if [ -n "${SKIP_MATCH:-}" ]; then echo "files: ${work}"; exit 0; fi
start=$(date +%s.%N)
# shellcheck disable=SC2086
python3 "${SURGSYNC_ROOT}/nodes/detached_match.py" "${raw}" --no-progress ${MATCH_ARGS:-}
end=$(date +%s.%N)
python3 -c "import json,sys; r=json.load(open(sys.argv[1])); print(f'detached_match: {float(sys.argv[2]):.1f} s wall for {r[\"window\"][\"duration_s\"]:.1f} s recorded ({float(sys.argv[2]) / r[\"window\"][\"duration_s\"]:.1f} x), {r[\"frames\"]} frames at {r[\"fps\"]:.2f} Hz, {r[\"workers\"]} workers')" \
  "${work}/data/offline_data/0/match_report.json" "$(echo "${end} - ${start}" | bc)"
echo "files: ${work}"
