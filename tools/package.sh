#!/usr/bin/env bash
# Builds dist/mimic-<version>.zip: the add-on package "mimic/" with blender_manifest.toml and one
# compiled module per Python of tools/blender_versions.tsv (cpython-311 for 4.5, cpython-313 for
# 4.3 and 5.x; each Python loads only its own). The same zip installs as a Blender 4.2+ extension
# (Preferences > Get Extensions > Install from Disk; `blender --command extension install-file`)
# and as a legacy add-on (Preferences > Add-ons > Install); tools/package_test.sh VERSION tests
# both and Blender's own validator. Builds the modules first if one is missing. Prints the zip's path.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
addon="$repo/addon"
missing() {  # the Pythons of the supported versions whose module is not built, one a line
  grep -v '^#' "$repo/tools/blender_versions.tsv" | cut -f4 | sort -u | while read -r py; do
    ls "$addon"/_mimic_native.cpython-"${py/./}"-*.so >/dev/null 2>&1 || echo "$py"
  done
}
if [ -n "$(missing)" ]; then
  "$repo/tools/setup.sh" python_modules >/dev/null
fi
if [ -n "$(missing)" ]; then
  echo "package: no native module built for Python $(missing | paste -sd' ') in $addon" >&2
  exit 1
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
# The package's folders (core, blender, ui: docs/architecture.md), its compiled modules and data.
files = sorted(glob.glob(os.path.join(addon, "*.py")) + glob.glob(os.path.join(addon, "*", "*.py"))
               + glob.glob(os.path.join(addon, "_mimic_native*.so"))
               + [os.path.join(addon, "core", "report_schema.json"), os.path.join(addon, "blender_manifest.toml")])
tmp = f"{out}.tmp-{os.getpid()}"  # the package tests of several versions may build it at once
with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
    for path in files:
        z.write(path, "mimic/" + os.path.relpath(path, addon))
os.replace(tmp, out)
PY
echo "$zip"
