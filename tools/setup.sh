#!/usr/bin/env bash
# Installs what Mimic needs (when missing), builds the native core and the Python module for
# every supported Python, installs every supported Blender (tools/blender_versions.tsv) and links
# the add-on into each. Safe to run again: a second run installs nothing.
#   tools/setup.sh [cmake targets...]   (default: everything; the demo builds python_modules only)
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
cache="${MIMIC_CACHE:-$HOME/.cache/mimic}"
versions="$repo/tools/blender_versions.tsv"
sudo_cmd=""
[ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
packages=(cmake g++ clang libclang-rt-14-dev libeigen3-dev googletest libgtest-dev libbenchmark-dev
          python3-dev python3-venv python3-numpy python3-pytest python3-matplotlib python3-jsonschema
          xvfb xdotool x11-utils assimp-testmodels python3-distributed python3-tqdm python3-psutil
          debootstrap unzip clang-format
          godot3)  # Godot 3.2: blender_tests plays the exported GLB in it (docs/formats.md)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "mimic setup: installing ${missing[*]}"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
mkdir -p "$cache/blender"

python_for() {  # X.Y -> a CPython X.Y interpreter (Debian's, else pyenv's)
  local found
  for found in "/usr/bin/python$1" $(ls -d "${PYENV_ROOT:-$HOME/.pyenv}"/versions/"$1".*/bin/python"$1" 2>/dev/null | sort -V -r); do
    [ -x "$found" ] && { echo "$found"; return; }
  done
  command -v "python$1" 2>/dev/null || { echo "mimic setup: no Python $1 on this machine" >&2; exit 1; }
}

# pybind11 >= 2.12 (NumPy 2); Debian 12 has 2.10, so the pinned one from PyPI in a build venv.
build_venv="$cache/build-venv"
if [ ! -f "$build_venv/.pybind11-2.13.6" ]; then
  rm -rf "$build_venv"
  "$(python_for 3.11)" -m venv "$build_venv"
  "$build_venv/bin/pip" install -q pybind11==2.13.6 2>&1 | grep -v "^WARNING: Location" || true
  touch "$build_venv/.pybind11-2.13.6"
fi
pybind11_dir="$("$build_venv/bin/python" -m pybind11 --cmakedir)"

# Every supported Blender, in the background while the build below compiles (downloads and
# compiling overlap; the first run on a new machine is the slow one).
install_blenders() {
  grep -v '^#' "$versions" | while read -r name kind pin python; do
    case "$kind" in
      bpy)
        env="$cache/blender/bpy-$name"
        stamp="$env/.installed-$pin-$(md5sum <"$repo/tools/bpy_test_requirements.txt" | cut -c1-8)"
        [ -f "$stamp" ] && continue
        if [ ! -f "$env/.bpy-$pin" ]; then
          echo "mimic setup: installing bpy $pin (Blender $name, Python $python)"
          rm -rf "$env"
          "$(python_for "$python")" -m venv "$env"
          "$env/bin/pip" install -q "bpy==$pin" 2>&1 | grep -v "^WARNING: Location" || true
          touch "$env/.bpy-$pin"
        fi
        numpy="$("$env/bin/python" -c 'import numpy; print(numpy.__version__)')"
        "$env/bin/pip" install -q -r "$repo/tools/bpy_test_requirements.txt" "numpy==$numpy" 2>&1 | grep -v "^WARNING: Location" || true
        "$env/bin/python" -c "import bpy, pytest, matplotlib" >/dev/null
        touch "$env/.installed" "$stamp" ;;
      debian)
        "$repo/tools/debian13.sh" --install ;;
    esac
  done
}
install_blenders &
blenders=$!

# The core, the tests and the native module for every Python the supported Blenders run
# (side by side in addon/: each Python loads the one with its own tag); the tests' is 3.11.
build="${MIMIC_BUILD_DIR:-$repo/build}"
extra=()
for python in $(grep -v '^#' "$versions" | cut -f4 | sort -u); do
  [ "$python" = 3.11 ] || extra+=("$(python_for "$python")")
done
cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=Release -Dpybind11_DIR="$pybind11_dir" \
  -DPython3_EXECUTABLE="$(python_for 3.11)" -DMIMIC_EXTRA_PYTHONS="$(IFS=';'; echo "${extra[*]}")" >/dev/null
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --build "$build" -j"$(nproc)" "${targets[@]}"
wait "$blenders" || { echo "mimic setup: installing Blender failed (see above)" >&2; exit 1; }
"$repo/tools/install_addon.sh"
