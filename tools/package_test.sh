#!/usr/bin/env bash
# The package test (CTest entry "package"): builds dist/mimic-<version>.zip, installs it with
# bpy.ops.preferences.addon_install into a fresh user-scripts folder, enables it there, and
# runs the demo's drink clip through the installed copy's cli.py; checks the report.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
zip="$("$repo/tools/package.sh")"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
export BLENDER_USER_SCRIPTS="$work/scripts"
mkdir -p "$BLENDER_USER_SCRIPTS"
cat > "$work/install.py" <<PY
import os, sys, addon_utils, bpy
bpy.ops.preferences.addon_install(filepath="$zip")
mod = addon_utils.enable("mimic", default_set=True)
assert mod is not None, "the installed add-on did not enable"
where = os.path.realpath(os.path.dirname(mod.__file__))
assert where == os.path.realpath(os.path.join("$BLENDER_USER_SCRIPTS", "addons", "mimic")), where
assert hasattr(bpy.types.Scene, "mimic") and hasattr(bpy.ops.mimic, "abstract_retarget")
from mimic.native import core
print("package: installed and enabled from", where, "native module", os.path.basename(core.__file__))
PY
blender -b --factory-startup --python-exit-code 1 -P "$work/install.py" 2>&1 | grep "^package:"
installed="$BLENDER_USER_SCRIPTS/addons/mimic"
[ ! -L "$installed" ] && [ -f "$installed/cli.py" ] && ls "$installed"/_mimic_native*.so >/dev/null
blender -b --factory-startup --python-exit-code 1 -P "$installed/cli.py" -- \
  --bvh "$repo/assets/adult_drink_from_mug.bvh" --target-age 9 --tags "$repo/assets/demo_tags.json" \
  --report "$work/report.json" --out "$work/result.blend" >"$work/demo.log" 2>&1 || { cat "$work/demo.log"; exit 1; }
/usr/bin/python3 - "$work/report.json" "$work/demo.log" "$installed" <<'PY'
import json, sys
report, log, installed = json.load(open(sys.argv[1])), open(sys.argv[2]).read(), sys.argv[3]
kept = [c for c in report["constraints"] if c["error_after"] is not None]
assert len(report["constraints"]) == 3, report["constraints"]
assert all(c["error_after"] < 1e-3 for c in kept), [c["error_after"] for c in kept]
print(f"package: demo through the installed add-on: {len(kept)} constraints kept, worst "
      f"{max(c['error_after'] for c in kept) * 1000:.3f} mm")
PY
echo "package: $zip OK"
