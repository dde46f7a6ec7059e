#!/usr/bin/env bash
# Writes the CLI's results (exported BVH and report.json, no Blender) on the demo's two actions
# and three CMU clips into OUT, to compare two trees' results byte for byte after a refactor:
#   tools/results_snapshot.sh OUT_BEFORE   (in the tree before)   tools/results_snapshot.sh OUT_AFTER
#   tools/results_compare.py OUT_BEFORE OUT_AFTER
# Needs the 3.11 module built in this tree's addon/ and ../shared/data.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:?usage: results_snapshot.sh OUT}"
clips="$repo/../shared/data/bvh"
mkdir -p "$out"
export PYTHONDONTWRITEBYTECODE=1
run() {
  local name=$1
  shift
  if ! /usr/bin/python3 "$repo/addon/cli.py" "$@" --export-bvh "$out/$name.bvh" --report "$out/$name.json" \
      >"$out/$name.log" 2>&1; then
    echo "results_snapshot: $name failed (see $out/$name.log)" >&2
    exit 1
  fi
}
run drink --bvh "$repo/assets/adult_drink_from_mug.bvh" --target-age 9 --tags "$repo/assets/demo_tags.json"
run touch --bvh "$repo/assets/adult_touch_table.bvh" --target-age 9 --tags "$repo/assets/demo_tags.json"
run drink_profile --bvh "$repo/assets/adult_drink_from_mug.bvh" --target-age 6 --tags "$repo/assets/demo_tags.json" \
  --mode profile --root-motion in-place
run soda --bvh "$clips/cmu_14_37_drink_soda.bvh" --target-age 9
run walk --bvh "$clips/cmu_131_01_start_walk_stop.bvh" --target-age 9
run stool --bvh "$clips/cmu_14_30_stepstool_hand_on_chin.bvh" --target-stature 1.2
echo "results_snapshot: $(ls "$out"/*.bvh | wc -l) results in $out"
