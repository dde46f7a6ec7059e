#!/usr/bin/env bash
# Links <repo>/addon as the user add-on "mimic" of every installed Blender version (the compiled
# modules live in addon/ after the build). Prints the links it made.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
for version in $("$repo/tools/blender" --list); do
  addons="${BLENDER_USER_SCRIPTS:-$HOME/.config/blender/$version/scripts}/addons"
  mkdir -p "$addons"
  ln -sfn "$repo/addon" "$addons/mimic"
  echo "$addons/mimic -> $repo/addon"
done
