#!/usr/bin/env bash
# Create an out-of-tree catkin workspace inside the repo (build/ws/, ignored by git) that links
# this package, and build it in Release with the system interpreter.
#
# The package in the workspace is a folder of links, one per top-level entry of the repository,
# not one link to the whole repository: that would put the workspace inside its own package, and
# roslaunch/rostest (which follow links while searching a package) would find every launch file
# again through build/ws/src/surgsync/build/ws/src/surgsync/... without end.
set -euo pipefail
source "$(dirname "$0")/common.sh"
package="${SURGSYNC_WS}/src/surgsync"
mkdir -p "${SURGSYNC_WS}/src"
[ -L "${package}" ] && rm "${package}"  # the earlier layout: one link to the repository
mkdir -p "${package}"
# The top-level entry that holds the workspace itself (build/ by default) is left out.
relative="${SURGSYNC_WS#"${SURGSYNC_ROOT}"/}"
workspace_entry="${relative%%/*}"
for entry in "${SURGSYNC_ROOT}"/*; do
  name="$(basename "${entry}")"
  [ "${name}" = "${workspace_entry}" ] && continue
  ln -sfn "${entry}" "${package}/${name}"
done
find "${package}" -maxdepth 1 -xtype l -delete  # entries removed from the repository
if [ ! -f "${SURGSYNC_WS}/src/CMakeLists.txt" ]; then
  ln -s /usr/share/catkin/cmake/toplevel.cmake "${SURGSYNC_WS}/src/CMakeLists.txt"
fi
cd "${SURGSYNC_WS}"
jobs="${SURGSYNC_JOBS:-$(nproc)}"
# Quiet: catkin_make's output goes to the log; one line per stage, progress every 10 %, and the
# end of the log when it fails.
log="${SURGSYNC_WS}/log/build.log"
start_s=${SECONDS}
echo "build: configuring ${SURGSYNC_WS} (${jobs} jobs; log: ${log})"
status=0
surgsync_logged_make build "${log}" catkin_make -DCMAKE_BUILD_TYPE=Release \
  -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCATKIN_ENABLE_TESTING=ON -j"${jobs}" "$@" || status=$?
if [ "${status}" -ne 0 ]; then
  tail -40 "${log}"
  echo "build: FAILED (catkin_make exit ${status}) after $((SECONDS - start_s)) s; the whole output: ${log}"
  exit "${status}"
fi
echo "build: done in $((SECONDS - start_s)) s"
