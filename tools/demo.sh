#!/usr/bin/env bash
# The main job: an adult drinks from a mug and touches a table (motion the project generates
# into assets/); Mimic finds the constraints and retargets both actions onto a nine-year-old
# child in headless Blender. Writes, per action, out/<action>/: result.blend (adult, child,
# table, mug copy following the child's hand, markers), report.json, plots/, child.bvh and
# contact_sheet.png, and prints each action's constraint table.
# It runs Blender 5.2, the newest LTS of tools/blender_versions.tsv (MIMIC_DEMO_BLENDER names
# another), through tools/blender: Blender as a Python module, which also renders the contact
# sheet headless (Workbench on its own EGL context: no X server needed).
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
version="${MIMIC_DEMO_BLENDER:-5.2}"
"$repo/tools/setup.sh" python_modules >/dev/null
PYTHONPATH="$repo/tests" /usr/bin/python3 -m fixtures.make_assets  # the demo data (tests/fixtures)
for action in drink_from_mug touch_table; do
  dir="$repo/out/$action"
  rm -rf "$dir"
  mkdir -p "$dir"
  log="$dir/blender.log"
  echo "== $action: adult -> nine-year-old child"
  if ! "$repo/tools/blender" "$version" -b --factory-startup --python-exit-code 1 -P "$repo/addon/cli.py" -- \
      --bvh "$repo/assets/adult_$action.bvh" --target-age 9 --tags "$repo/assets/demo_tags.json" \
      --out "$dir/result.blend" --export-bvh "$dir/child.bvh" --report "$dir/report.json" \
      --plots "$dir/plots" >"$log" 2>&1; then
    cat "$log" >&2
    exit 1
  fi
  sed -n '/^mimic: [0-9]* frames/,$p' "$log"
  if ! "$repo/tools/blender" "$version" -b "$dir/result.blend" -P "$repo/tools/contact_sheet.py" -- \
      --report "$dir/report.json" --out "$dir/contact_sheet.png" --source "adult_$action" --target Child \
      >"$dir/render.log" 2>&1; then
    cat "$dir/render.log" >&2
    exit 1
  fi
done
echo "demo: results in $repo/out/drink_from_mug and $repo/out/touch_table"
