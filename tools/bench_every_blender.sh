#!/usr/bin/env bash
# tools/bench_blender.py in every installed supported Blender (tools/blender --list), one after the
# other, each with the same arguments; writes tools/bench_results.md: one table with a row per
# Blender (file to baked, Blender's floor, their ratio, peak memory beside the floor's, growth,
# load average), then every table of each run.
#   tools/bench_every_blender.sh [bench_blender.py's arguments, e.g. --sizes 1000,10000,100000 --baseline-max 1000 --rigify-sizes ""]
# Run it on an idle machine: the load average is in every row.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
out="${MIMIC_BENCH_OUT:-$repo/tools/bench_results.md}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
shown_args="$(for a in "$@"; do if [ -z "$a" ]; then printf "'' "; else printf '%s ' "$a"; fi; done)"
versions="${MIMIC_BENCH_VERSIONS:-$("$repo/tools/blender" --list)}"  # or those named, e.g. "4.5 5.2"
for v in $versions; do
  echo "bench_every_blender: Blender $v ($(date -u +%H:%M:%S), load $(cut -d' ' -f1 /proc/loadavg))" >&2
  "$repo/tools/blender" "$v" -b --factory-startup --python-exit-code 1 -P "$repo/tools/bench_blender.py" -- "$@" \
    --out "$work/$v.md" >"$work/$v.log" 2>&1 || { tail -30 "$work/$v.log" >&2; exit 1; }
  grep '^SUMMARY ' "$work/$v.log" | tail -1 | cut -d' ' -f2- >"$work/$v.summary"
done
{
  echo "# tools/bench_blender.py on every supported Blender"
  echo
  echo "Made by \`tools/bench_every_blender.sh ${shown_args% }\` ($(date -u +%Y-%m-%d), $(nproc) cores, one Blender after the other)."
  echo
  for v in $versions; do
    read -r sizes row <"$work/$v.summary"
    if [ -z "${shown:-}" ]; then
      echo "Sizes ${sizes//,/ / } frames, onto the child (each value in the order of the sizes):"
      echo
      sed -n '/^| Blender | file to baked/{p;n;p;q}' "$work/$v.md"
      shown=1
    fi
    echo "$row"
  done
  for v in $versions; do
    echo
    echo "---"
    echo
    cat "$work/$v.md"
  done
} >"$out"
echo "bench_every_blender: wrote $out" >&2
