#!/usr/bin/env bash
# The numbers of docs/speed_native.md: the map stage (Retarget with planted feet and clearance on
# stages_bench's CMU clips) and the BVH parse, timed serial (MIMIC_THREADS=1) and on every core,
# then the map stage's instructions per stage at 10k frames under callgrind, serial (the work:
# the machine's load does not change it, unlike the times).
#   native/bench/profile_map.sh [BUILD_DIR]    (default: build; needs stages_bench, bvh_bench, valgrind)
set -euo pipefail
build="${1:-build}"
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)  ($(nproc) cores)"
run() {  # BIN FILTER THREADS (one benchmark family per call: the CSV has one header)
  MIMIC_THREADS=$3 "$build/$1" --benchmark_filter="$2" --benchmark_min_time=0.5 --benchmark_format=csv 2>/dev/null |
    awk -F, -v t="$3" 'NR > 1 && $1 ~ /BM_/ {gsub(/"|\/min_warmup_time:0.100|\/real_time/, "", $1);
      printf "%-36s threads %-3s wall %8.1f ms   main-thread cpu %8.1f ms\n", $1, (t == 0 ? "all" : t), $3, $4}'
}
for threads in 1 0; do  # 0: MaxThreads() (the cores, at most 8)
  run stages_bench 'BM_RetargetFeetAndClearance/' "$threads"
  run stages_bench 'BM_Retarget/' "$threads"
  run bvh_bench 'BM_ReadBvh/' "$threads"
done
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
MIMIC_THREADS=1 valgrind --tool=callgrind --callgrind-out-file="$out/cg" --collect-atstart=no '--toggle-collect=mimic::Retarget(*' \
  "$build/stages_bench" --benchmark_filter='BM_RetargetFeetAndClearance/10000/' --benchmark_min_time=0.001 \
  >"$out/log" 2>&1
echo "instructions, serial (callgrind, BM_RetargetFeetAndClearance/10000: its warm-up and timed call together):"
callgrind_annotate --inclusive=yes "$out/cg" 2>/dev/null |
  grep -E ':mimic::(Retarget|PlantFeet|MakePlantGoals|SolveLimbs|KeepClear|HoldWithBody|PrepareBodyContacts|MeasureGoals|MeasureFeet|ComputeLegs|TransferMotionUnchecked|InterpolateChain|SpineAssist|SolveGazeGoals)\(|foot_plant_detail::PlantRootDrop|anonymous namespace\)::(TransferStage|Scan)\(' |
  awk '{n = $1; gsub(",", "", n); name = $0; sub(/.*\?\?\?:/, "", name); gsub(/\(anonymous namespace\)::/, "", name); sub(/\(.*/, "", name); printf "  %7.1f M  %s\n", n / 1e6, name}'
