#!/usr/bin/env bash
# Installs what Mimic needs on Debian 12 (when missing), builds the native core and the
# Python module, and links the add-on into Blender's user add-ons. Safe to run again.
#   tools/setup.sh [cmake targets...]   (default: everything; the demo builds _mimic_native only)
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
packages=(blender cmake g++ clang libclang-rt-14-dev pybind11-dev libeigen3-dev googletest libgtest-dev libbenchmark-dev
          python3-dev python3-numpy python3-pytest python3-matplotlib python3-jsonschema xvfb xdotool x11-utils
          assimp-testmodels python3-distributed python3-tqdm python3-psutil)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "mimic setup: installing ${missing[*]}"
  sudo_cmd=""
  [ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
build="${MIMIC_BUILD_DIR:-$repo/build}"
cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --build "$build" -j"$(nproc)" "${targets[@]}"
"$repo/tools/install_addon.sh"
