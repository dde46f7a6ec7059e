#!/usr/bin/env bash
# The package test of one Blender version (CTest entries "package_<version>"):
#   tools/package_test.sh VERSION
# Builds dist/mimic-<version>.zip (tools/package.sh), runs Blender's own validator on it, then in
# fresh temporary user folders (BLENDER_USER_RESOURCES: Blender's user scripts, config and
# extensions; honoured by the binary and the bpy module alike):
#  * installs it as an extension (`--command extension install-file -r user_default`), enables it
#    as bl_ext.user_default.mimic and runs the demo's drink clip through the installed copy's
#    cli.py in that Blender (tools/package_check.py: registered, one native module);
#  * runs that cli.py again in a Blender that has not enabled it (it loads its folder itself);
#  * installs it as a legacy add-on (bpy.ops.preferences.addon_install), enables it as mimic and
#    runs the clip through that copy's cli.py;
# and checks each report (3 constraints, each error_after < 1 mm) and that no run printed a
# traceback or Blender's add-on name-collision warning. Leaves nothing outside its temporary folder
# but the zip in dist/.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
if [ $# -ne 1 ]; then
  echo "usage: tools/package_test.sh VERSION   (one of: $("$repo/tools/blender" --list | paste -sd' '))" >&2
  exit 2
fi
version="$1"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
# A copy: the package tests of other versions may rebuild dist/ meanwhile.
cp "$("$repo/tools/package.sh")" "$work/mimic.zip"
zip="$work/mimic.zip"
run_blender() {  # USER-FOLDER LOG ARGS...: this version's Blender with that user folder, output in LOG
  local user="$1" log="$2"
  shift 2
  mkdir -p "$user"
  if ! BLENDER_USER_RESOURCES="$user" "$repo/tools/blender" "$version" -b --factory-startup "$@" >"$log" 2>&1; then
    cat "$log"
    echo "package $version: FAILED: blender $*" >&2
    exit 1
  fi
  if grep -q "^Traceback\|without '__addon_enabled__' field" "$log"; then
    cat "$log"
    echo "package $version: FAILED: a traceback or a warning in blender $*" >&2
    exit 1
  fi
}
demo=(--bvh "$repo/assets/adult_drink_from_mug.bvh" --target-age 9 --tags "$repo/assets/demo_tags.json")
check_report() {  # REPORT WHAT
  /usr/bin/python3 - "$1" "$version" "$2" <<'PY'
import json, sys
report, version, what = json.load(open(sys.argv[1])), sys.argv[2], sys.argv[3]
kept = [c for c in report["constraints"] if c["error_after"] is not None]
assert len(report["constraints"]) == 3, report["constraints"]
assert all(c["error_after"] < 1e-3 for c in kept), [c["error_after"] for c in kept]
print(f"package {version}: {what}: demo through the installed cli.py: {len(kept)} constraints kept, worst "
      f"{max(c['error_after'] for c in kept) * 1000:.5f} mm")
PY
}

run_blender "$work/validate" "$work/validate.log" --command extension validate "$zip"
grep -q "^Success parsing TOML" "$work/validate.log" || { cat "$work/validate.log"; exit 1; }
echo "package $version: Blender's validator: $(grep "^Success" "$work/validate.log")"

ext="$work/ext"
run_blender "$ext" "$work/install.log" --command extension install-file -r user_default "$zip"
installed="$ext/extensions/user_default/mimic"
[ -f "$installed/blender_manifest.toml" ] && ls "$installed"/_mimic_native.cpython-311-*.so \
  "$installed"/_mimic_native.cpython-313-*.so >/dev/null || { cat "$work/install.log"; exit 1; }
echo "package $version: extension: $(grep -m1 "Installed" "$work/install.log")"
run_blender "$ext" "$work/extension.log" --python-exit-code 1 -P "$repo/tools/package_check.py" -- \
  extension "$installed" "${demo[@]}" --report "$work/extension.json" --out "$work/extension.blend"
grep "^package:" "$work/extension.log" | sed "s/^package:/package $version:/"
check_report "$work/extension.json" extension
run_blender "$ext" "$work/plain.log" --python-exit-code 1 -P "$repo/tools/package_check.py" -- \
  plain "$installed" "${demo[@]}" --report "$work/plain.json"
grep "^package:" "$work/plain.log" | sed "s/^package:/package $version:/"
check_report "$work/plain.json" "extension not enabled"

run_blender "$work/legacy" "$work/legacy.log" --python-exit-code 1 -P "$repo/tools/package_check.py" -- \
  legacy "$zip" "${demo[@]}" --report "$work/legacy.json" --out "$work/legacy.blend"
grep "^package:" "$work/legacy.log" | sed "s/^package:/package $version:/"
check_report "$work/legacy.json" "legacy add-on"
echo "package $version: OK"
