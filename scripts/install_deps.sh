#!/usr/bin/env bash
# Install the Debian packages in deps/debian-packages.txt, then the project's Python venv
# (scripts/install_venv.sh: deps/python-requirements.txt from PyPI). Idempotent: does nothing when
# all are present. rosdep is not used: its index is unreachable from isolated lab networks.
set -euo pipefail
source "$(dirname "$0")/common.sh"
list="${SURGSYNC_ROOT}/deps/debian-packages.txt"
# The "learned" group (torch and friends, the last in the list) is optional: SURGSYNC_WITHOUT_LEARNED=1
# leaves it out on a machine where its 1 GB is not wanted; the tests that need it then skip.
mapfile -t pkgs < <(awk -v skip="${SURGSYNC_WITHOUT_LEARNED:-0}" '
  /^# --- learned/ { learned = 1 }
  /^\s*#/ || /^\s*$/ { next }
  !(learned && skip == "1") { print }' "$list")
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "surgsync: all ${#pkgs[@]} Debian packages present"
  exec bash "${SURGSYNC_ROOT}/scripts/install_venv.sh"
fi
echo "surgsync: installing ${#missing[@]} Debian packages: ${missing[*]}"
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "surgsync: Debian packages installed"
exec bash "${SURGSYNC_ROOT}/scripts/install_venv.sh"
