#!/usr/bin/env bash
# Are two trees' results byte-identical? Runs addon/cli.py (no Blender) of each tree, with its own
# built module, on the demo's two clips (adult -> age 9, assets/demo_tags.json), CMU 14_37 (tags
# placed from its motion: a bottle where the left hand starts, a table under it, a mouth; age 9)
# and CMU 131_01 (no tags, age 12), then compares the BVH files and the printed summaries byte for
# byte and the reports as JSON, keys in order, timing_s removed. Prints one line per input and
# each tree's wall time for the four runs; exits 1 if anything differs.
#   tools/same_results.sh BEFORE_TREE AFTER_TREE [OUT_DIR]
# e.g. a clone of main with its module built (or copied) beside this tree.
set -euo pipefail
before="$(cd "$1" && pwd)"
after="$(cd "$2" && pwd)"
out="${3:-$(mktemp -d)}"
data="$(cd "$(dirname "$0")/.." && pwd)/../shared/data/bvh"
mkdir -p "$out"
tags="$out/cmu_14_37_tags.json"
(cd "$after/addon" && /usr/bin/python3 - "$data/cmu_14_37_drink_soda.bvh" "$tags" <<'EOF'
import json, sys
import _mimic_native as core
clip = core.read_bvh(sys.argv[1])
pos, _ = core.forward_kinematics(clip.skeleton, clip.motion, [0])
hand = pos[0, clip.skeleton.find("lHand")]
box = lambda dz: [float(hand[0]), float(hand[1]), float(hand[2] + dz)]
json.dump({"units": "m", "tags": [
    {"name": "bottle", "type": "MOBILE", "status": "FREE", "location": box(0.0), "figure_size": [0.07, 0.07, 0.2],
     "figure_center": box(-0.05), "epsilon": 0.1},
    {"name": "table", "type": "FIXED", "location": box(-0.12), "figure_size": [0.8, 0.6, 0.05],
     "figure_center": box(-0.145), "epsilon": 0.1},
    {"name": "mouth", "type": "SELF", "bone": "head", "offset": [0, -0.1, 0.0], "epsilon": 0.13}]}, open(sys.argv[2], "w"))
EOF
)
run() {  # tree side
  local tree="$1" dir="$out/$2"
  mkdir -p "$dir"
  local start=$(date +%s.%N)
  for action in drink_from_mug touch_table; do
    /usr/bin/python3 "$tree/addon/cli.py" --bvh "$tree/assets/adult_$action.bvh" --target-age 9 \
      --tags "$tree/assets/demo_tags.json" --export-bvh "$dir/$action.bvh" --report "$dir/$action.json" >"$dir/$action.log" 2>&1
  done
  /usr/bin/python3 "$tree/addon/cli.py" --bvh "$data/cmu_14_37_drink_soda.bvh" --target-age 9 --tags "$tags" \
    --export-bvh "$dir/cmu_14_37.bvh" --report "$dir/cmu_14_37.json" >"$dir/cmu_14_37.log" 2>&1
  /usr/bin/python3 "$tree/addon/cli.py" --bvh "$data/cmu_131_01_start_walk_stop.bvh" --target-age 12 \
    --export-bvh "$dir/cmu_131_01.bvh" --report "$dir/cmu_131_01.json" >"$dir/cmu_131_01.log" 2>&1
  echo "$2: four runs in $(echo "$(date +%s.%N) - $start" | bc) s"
}
run "$before" before
run "$after" after
/usr/bin/python3 - "$out" <<'EOF'
import filecmp, json, sys
out = sys.argv[1]
ok = True
for name in ("drink_from_mug", "touch_table", "cmu_14_37", "cmu_131_01"):
    bvh = filecmp.cmp(f"{out}/before/{name}.bvh", f"{out}/after/{name}.bvh", shallow=False)
    reports = [json.load(open(f"{out}/{side}/{name}.json")) for side in ("before", "after")]
    for r in reports:
        r.pop("timing_s", None)
    report = json.dumps(reports[0]) == json.dumps(reports[1])
    logs = [open(f"{out}/{side}/{name}.log").read().replace(f"{out}/{side}", "OUT") for side in ("before", "after")]
    log = logs[0] == logs[1]
    word = lambda same: "identical" if same else "DIFFERS"
    print(f"{name}: bvh {word(bvh)}, report (timing_s removed) {word(report)}, printed summary {word(log)}")
    ok &= bvh and report and log
sys.exit(0 if ok else 1)
EOF
