#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for a bounded time.
#   tools/fuzz.sh [seconds per target, default 60]
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
seconds="${1:-60}"
for p in clang libclang-rt-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="${missing:-} $p"
done
if [ -n "${missing:-}" ]; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $missing >/dev/null
fi
build="$repo/build-fuzz"
cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ -DMIMIC_FUZZ=ON \
  -DMIMIC_BUILD_TESTS=OFF -DMIMIC_BUILD_PYTHON=OFF -DMIMIC_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" -j"$(nproc)" >/dev/null
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mkdir "$work/corpus"
cp "$repo"/tests/fuzz/bvh_corpus/* "$work/corpus/"
cp "$repo"/tests/bad_input/*.bvh "$work/corpus/"  # the bad-input corpus seeds it too
status=0
(cd "$work" && "$build/bvh_fuzz" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 \
  -print_final_stats=1 -artifact_prefix="$work/" corpus) >"$work/log" 2>&1 || status=$?
grep -E "^(stat::number_of_executed_units|stat::peak_rss_mb|==[0-9]+==ERROR|SUMMARY)" "$work/log" || true
if [ "$status" -ne 0 ]; then
  tail -40 "$work/log" >&2
  for crash in "$work"/crash-* "$work"/leak-* "$work"/timeout-* "$work"/oom-*; do
    [ -e "$crash" ] && cp "$crash" "$repo/tests/fuzz/" && echo "fuzz: finding saved as tests/fuzz/$(basename "$crash")" >&2
  done
  exit 1
fi
echo "fuzz: bvh_fuzz ran clean for ${seconds}s"
