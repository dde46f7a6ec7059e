#!/usr/bin/env bash
# The main job: builds what it needs, regenerates the example clip in assets/, imports it
# into Blender headless and writes out/demo.blend (animated armature) and out/example_reach.bvh.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
"$repo/tools/setup.sh" >/dev/null
mkdir -p "$repo/out"
/usr/bin/python3 "$repo/tools/make_assets.py"
log="$repo/out/blender.log"
if ! blender -b --factory-startup --python-exit-code 1 -P "$repo/addon/cli.py" -- \
    --bvh "$repo/assets/example_reach.bvh" --out "$repo/out/demo.blend" \
    --export-bvh "$repo/out/example_reach.bvh" >"$log" 2>&1; then
  cat "$log" >&2
  exit 1
fi
grep -E "^mimic" "$log" || true
echo "demo: wrote $repo/out/demo.blend and $repo/out/example_reach.bvh"
