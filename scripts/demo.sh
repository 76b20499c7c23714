#!/usr/bin/env bash
# `make demo`: the whole product on the simulator, each stage with the command a lab user types,
# in the fastest set-up (nodelets: cameras and recorder share a manager; the offline stage with
# compressed cameras, as an MJPEG grabber delivers them), at the paper's rates (stereo 1080p60 +
# side 1080p30, PSM1 PSM2 ECM at 1 kHz):
#   1. simulator: launch/sim.launch, every topic's measured rate (nodes/topic_rates; cameras by
#      their camera_info, so that the probe does not pull 1080p images over TCP)
#   2. calibration: latency_probe.py measures each simulated camera's capture latency
#   3. online recording: record_online.launch sim:=true latency_file:=..., then its figures
#   4. offline recording: record_offline.launch sim:=true image_transport:=compressed, then
#      detached_match.py (timed)
#   5. toolbox: process.py, sync_report.py (true synchronization error from ground truth) and
#      sync_audit.py (residual lag from tool motion)
# Every master runs on a free port of this machine's loopback. Output under build/demo/ (or
# SURGSYNC_DEMO_ROOT). SURGSYNC_DEMO_SECONDS sets the recording length (default 10);
# SURGSYNC_DEMO_SIZE the camera size (default 1920x1080, e.g. 640x480).
set -euo pipefail
source "$(dirname "$0")/common.sh"
surgsync_source_ws
record_s="${SURGSYNC_DEMO_SECONDS:-10}"
demo_root="${SURGSYNC_DEMO_ROOT:-${SURGSYNC_ROOT}/build/demo}"
mkdir -p "${ROS_LOG_DIR}" "${demo_root}"
export ROS_IP=127.0.0.1  # masters and nodes of the demo talk over loopback only
summary() { python3 -m surgsync.demo.summary "$@"; }
sim_config="${demo_root}/sim.yaml"
camera_log="${demo_root}/camera_sim.publog"
summary sim-config "${SURGSYNC_ROOT}/config/sim.yaml" "${sim_config}" "${camera_log}" --size "${SURGSYNC_DEMO_SIZE:-}"
latency_file="${demo_root}/camera_latency.json"

free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
newest() { ls -1d "$1"/*/ 2>/dev/null | sed 's:/$::' | sort -t/ -k"$(($(tr -dc / <<<"$1" | wc -c) + 2))" -n | tail -1; }

# Record for record_s seconds with a recorder launch file (sim:=true starts the simulator with it,
# in the recorder's nodelet manager), on a fresh master; the launch ends when the recorder does.
record() {
  local launch_file="$1" name="$2" title="$3" log="${ROS_LOG_DIR}/demo_$2.log" port
  shift 3
  echo "== ${title}: roslaunch surgsync ${launch_file} sim:=true side_camera:=true duration_s:=${record_s} $*"
  port="$(free_port)"
  ROS_MASTER_URI="http://127.0.0.1:${port}" roslaunch -p "${port}" surgsync "${launch_file}" sim:=true \
    side_camera:=true duration_s:="${record_s}" data_root:="${demo_root}" sim_config:="${sim_config}" "$@" \
    >"${log}" 2>&1 || { tail -30 "${log}"; echo "demo: the ${name} recording failed (log: ${log})"; exit 1; }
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

echo "== 1/5 simulator: roslaunch surgsync sim.launch ==========================================="
port="$(free_port)"
export ROS_MASTER_URI="http://127.0.0.1:${port}"
roslaunch -p "${port}" surgsync sim.launch output:=log config:="${sim_config}" enable_side:=true \
  >"${ROS_LOG_DIR}/demo_sim.log" 2>&1 &
launch_pid=$!
for _ in $(seq 60); do
  rostopic list 2>/dev/null | grep -q '^/endoscope/left/camera_info$' && break
  kill -0 "${launch_pid}" 2>/dev/null || { tail -20 "${ROS_LOG_DIR}/demo_sim.log"; echo "demo: sim.launch exited"; exit 1; }
  sleep 0.5
done
topics="$(rostopic list | grep -v -e '^/rosout' -e '/image_raw' | tr '\n' ' ')"
rosrun surgsync topic_rates _duration_s:=5 _settle_s:=1.5 _topics:="${topics}" _json:="${demo_root}/topic_rates.json" >/dev/null
summary rates "${demo_root}/topic_rates.json" "$(rosparam get /dvrk_sim/rate_hz)" \
  "$(rosparam get /camera_sim/stereo_rate_hz)" "$(rosparam get /camera_sim/side_rate_hz)"

echo "== 2/5 calibration: rosrun surgsync latency_probe.py --no-display ============================="
python3 "${SURGSYNC_ROOT}/nodes/latency_probe.py" --no-display --duration-s 4 --out "${latency_file}" \
  >"${ROS_LOG_DIR}/demo_latency_probe.log" 2>&1 \
  || { tail -20 "${ROS_LOG_DIR}/demo_latency_probe.log"; echo "demo: latency_probe.py failed"; exit 1; }
summary latency "${latency_file}"
stop_launch

record record_online.launch online "3/5 online recording" latency_file:="${latency_file}"
online_clip="$(newest "${demo_root}/online")"
summary online "${online_clip}"
rosrun surgsync validate_clip.py --no-images "${online_clip}"

rm -f "${camera_log}"
record record_offline.launch offline "4/5 offline recording" latency_file:="${latency_file}" image_transport:=compressed
raw_dir="$(newest "${demo_root}/offline_raw")"
summary offline "${raw_dir}"
echo "-- rosrun surgsync detached_match.py ${raw_dir} --fps 10 --out ${demo_root}"
started_s="$(date +%s.%N)"
rosrun surgsync detached_match.py "${raw_dir}" --fps 10 --out "${demo_root}" --no-progress
offline_clip="$(newest "${demo_root}/offline_data")"
summary match "${offline_clip}" "$(python3 -c "import time; print(time.time() - ${started_s})")"
rosrun surgsync validate_clip.py --no-images "${offline_clip}"

echo "== 5/5 toolbox ============================================================================"
rosrun surgsync process.py "${online_clip}" --stages rectify,reproject,quality --quiet
rosrun surgsync sync_audit.py "${online_clip}" || echo "demo: sync_audit.py could not estimate the lag (see above)"
rosrun surgsync sync_report.py "${online_clip}"  # with the audit's residual lag
# The offline stage's cameras replayed pre-encoded frames: their true capture times are in the
# simulator's publish log, not in their time code.
rosrun surgsync sync_report.py "${offline_clip}" --camera-publish-log "${camera_log}"
echo "demo done: online clip ${online_clip} (processed: ${online_clip}/preprocess/),"
echo "           offline clip ${offline_clip}, raw log ${raw_dir}"
