#!/usr/bin/env bash
# The project's Python virtual environment ($SURGSYNC_VENV, default build/venv): the PyPI packages
# of deps/python-requirements.txt, beside the system's site-packages (ROS, numpy, cv2 and PyAV
# stay the Debian ones). Idempotent: does nothing when the venv holds exactly that list.
set -euo pipefail
source "$(dirname "$0")/common.sh"
list="${SURGSYNC_ROOT}/deps/python-requirements.txt"
stamp="${SURGSYNC_VENV}/.surgsync-requirements"
python="${SURGSYNC_VENV}/bin/python3"
if [ -x "${python}" ] && cmp -s "${list}" "${stamp}"; then
  echo "surgsync: Python venv up to date (${SURGSYNC_VENV})"
  exit 0
fi
if [ ! -x "${python}" ]; then
  echo "surgsync: creating the Python venv ${SURGSYNC_VENV}"
  /usr/bin/python3 -m venv --system-site-packages "${SURGSYNC_VENV}"
fi
echo "surgsync: installing the PyPI packages of ${list#"${SURGSYNC_ROOT}"/} into the venv"
# Wheels only: a source build would take minutes and need compilers the list does not name.
"${python}" -m pip install -q --disable-pip-version-check --only-binary=:all: -r "${list}"
cp "${list}" "${stamp}"
echo "surgsync: Python venv ready"
