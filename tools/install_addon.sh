#!/usr/bin/env bash
# Installs the add-on for Debian's Blender by linking <repo>/addon as the user add-on "mimic"
# (the compiled module lives in addon/ after the CMake build). Prints the link it made.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
version="$(blender --version 2>/dev/null | awk '/^Blender/{split($2, v, "."); print v[1] "." v[2]; exit}')"
addons="${BLENDER_USER_SCRIPTS:-$HOME/.config/blender/$version/scripts}/addons"
mkdir -p "$addons"
ln -sfn "$repo/addon" "$addons/mimic"
echo "$addons/mimic -> $repo/addon"
