# Sourced by the other scripts: one place for the paths and the interpreter rules.
# ROS 1 on Debian uses /usr/bin/python3; a pyenv/conda python3 earlier on PATH breaks catkin.
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:${PATH}"
SURGSYNC_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# The workspace lives under build/: rosrun skips <package>/build/ when it searches the package for
# executables, so the workspace seen again through its own src/ link is not a second match.
SURGSYNC_WS="${SURGSYNC_WS:-${SURGSYNC_ROOT}/build/ws}"
# The project's Python venv (scripts/install_venv.sh): PyPI packages Debian 12 lacks (pyarrow), with the
# system's site-packages visible. SURGSYNC_PYTHON runs the tests: the venv's python once it exists.
SURGSYNC_VENV="${SURGSYNC_VENV:-${SURGSYNC_ROOT}/build/venv}"
SURGSYNC_PYTHON=/usr/bin/python3
[ -x "${SURGSYNC_VENV}/bin/python3" ] && SURGSYNC_PYTHON="${SURGSYNC_VENV}/bin/python3"
export SURGSYNC_ROOT SURGSYNC_WS SURGSYNC_VENV SURGSYNC_PYTHON
export ROS_LOG_DIR="${ROS_LOG_DIR:-${SURGSYNC_WS}/log}"
export PYTHONUNBUFFERED=1

surgsync_source_ws() {
  if [ ! -f "${SURGSYNC_WS}/devel/setup.bash" ]; then
    echo "surgsync: workspace not built; run 'make build' first" >&2
    return 1
  fi
  # setup.bash reads unset variables; relax nounset around it.
  set +u
  # shellcheck disable=SC1091
  source "${SURGSYNC_WS}/devel/setup.bash"
  set -u
  mkdir -p "${ROS_LOG_DIR}"
}

# Run a catkin_make (or any make) command with all its output in a log file; print
# "<label>: compiling" when catkin_make starts make, then "<label>: compiling NN%" from make's
# "[ NN%]" lines, at most one per 10 %. Returns the command's exit status.
surgsync_logged_make() {
  local label="$1" log="$2"
  shift 2
  mkdir -p "$(dirname "${log}")"
  "$@" 2>&1 | tee "${log}" | {
    local next=10 line percent
    while IFS= read -r line; do
      if [[ "${line}" == *'Running command: "make'* ]]; then
        echo "${label}: compiling"
      elif [[ "${line}" =~ ^\[\ *([0-9]+)%\] ]]; then
        percent="${BASH_REMATCH[1]}"
        if (( percent >= next )); then
          echo "${label}: compiling ${percent}%"
          next=$(( (percent / 10 + 1) * 10 ))
        fi
      fi
    done
  }
  return "${PIPESTATUS[0]}"
}
