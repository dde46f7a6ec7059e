#!/usr/bin/env bash
# The numbers of docs/speed_native.md: the map stage (Retarget with planted feet and clearance,
# stages_bench's CMU clips) and the BVH parse, timed serial (MIMIC_THREADS=1: the work, which the
# machine's load hardly changes) and on every core (the wall time), then a perf profile of the
# map stage at 10k frames (self time per function, the top 15).
#   native/bench/profile_map.sh [BUILD_DIR]    (default: build; needs stages_bench, bvh_bench, perf)
set -euo pipefail
build="${1:-build}"
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)  ($(nproc) cores)"
run() {  # BIN FILTER THREADS
  MIMIC_THREADS=$3 "$build/$1" --benchmark_filter="$2" --benchmark_min_time=0.5 --benchmark_format=csv 2>/dev/null |
    awk -F, -v t="$3" 'NR > 1 && $1 ~ /BM_/ {gsub(/"|\/min_warmup_time:0.100|\/real_time/, "", $1);
      printf "%-42s threads %s  wall %8.1f ms  main-thread cpu %8.1f ms\n", $1, t, $3, $4}'
}
for threads in 1 0; do  # 0: MaxThreads() (the cores, at most 8)
  run stages_bench 'BM_RetargetFeetAndClearance|BM_Retarget/' "$threads"
  run bvh_bench 'BM_ReadBvh/' "$threads"
done
data="$(mktemp -d)"
trap 'rm -rf "$data"' EXIT
MIMIC_THREADS=1 perf record -q -o "$data/perf.data" -F 1000 "$build/stages_bench" \
  --benchmark_filter='BM_RetargetFeetAndClearance/10000/' --benchmark_min_time=2 >/dev/null 2>&1
echo "perf, BM_RetargetFeetAndClearance/10000 serial, self time:"
perf report -i "$data/perf.data" --no-children --sort symbol --stdio 2>/dev/null |
  awk '/^ +[0-9.]+%/ {sym = $0; sub(/^ +[0-9.]+% +\[[.k]\] /, "", sym); sub(/\(.*/, "", sym); printf "  %6s  %s\n", $1, sym}' |
  head -15
