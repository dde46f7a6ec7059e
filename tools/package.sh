#!/usr/bin/env bash
# Builds dist/mimic-<version>.zip: the add-on package "mimic/" with its compiled module and
# blender_manifest.toml, installable with Preferences > Add-ons > Install (Blender 3.4, tested
# by tools/package_test.sh) and as a Blender 4.2+ extension (manifest checked against the
# schema by tools/check_manifest.py; not tested in Blender 4.2 here). Builds the module first
# if it is missing. Prints the zip's path.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
addon="$repo/addon"
if ! ls "$addon"/_mimic_native*.so >/dev/null 2>&1; then
  "$repo/tools/setup.sh" _mimic_native >/dev/null
fi
version="$(/usr/bin/python3 - "$addon/__init__.py" <<'PY'
import ast, sys
tree = ast.parse(open(sys.argv[1]).read())
info = next(n.value for n in tree.body if isinstance(n, ast.Assign) and n.targets[0].id == "bl_info")
print(".".join(map(str, ast.literal_eval(info)["version"])))
PY
)"
"$repo/tools/check_manifest.py" "$addon/blender_manifest.toml" --version "$version"
dist="$repo/dist"
zip="$dist/mimic-$version.zip"
mkdir -p "$dist"
/usr/bin/python3 - "$addon" "$zip" <<'PY'
import glob, os, sys, zipfile
addon, out = sys.argv[1:]
files = sorted(glob.glob(os.path.join(addon, "*.py")) + glob.glob(os.path.join(addon, "_mimic_native*.so"))
               + [os.path.join(addon, "report_schema.json"), os.path.join(addon, "blender_manifest.toml")])
tmp = out + ".tmp"
with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
    for path in files:
        z.write(path, "mimic/" + os.path.basename(path))
os.replace(tmp, out)
PY
echo "$zip"
