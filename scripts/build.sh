#!/usr/bin/env bash
# Create (once) an out-of-tree catkin workspace inside the repo that links this package, and
# build it in Release with the system interpreter. The workspace (build/ws/) is ignored by git.
set -euo pipefail
source "$(dirname "$0")/common.sh"
mkdir -p "${SURGSYNC_WS}/src"
if [ ! -e "${SURGSYNC_WS}/src/surgsync" ]; then
  ln -s "${SURGSYNC_ROOT}" "${SURGSYNC_WS}/src/surgsync"
fi
if [ ! -f "${SURGSYNC_WS}/src/CMakeLists.txt" ]; then
  ln -s /usr/share/catkin/cmake/toplevel.cmake "${SURGSYNC_WS}/src/CMakeLists.txt"
fi
cd "${SURGSYNC_WS}"
jobs="${SURGSYNC_JOBS:-$(nproc)}"
catkin_make -DCMAKE_BUILD_TYPE=Release -DPYTHON_EXECUTABLE=/usr/bin/python3 \
  -DCATKIN_ENABLE_TESTING=ON -j"${jobs}" "$@"
