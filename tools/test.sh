#!/usr/bin/env bash
# Builds and runs every test: GoogleTest (C++), pytest on the bindings (plain python3), and in
# every supported Blender (tools/blender_versions.tsv) the in-Blender pytest suite and the
# package test, plus the real clicks in Debian's binary, all through CTest. Prints each
# entry's counts at the end (tools/test_counts.py).
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
"$repo/tools/setup.sh"
build="${MIMIC_BUILD_DIR:-$repo/build}"
cd "$build"
status=0
ctest --output-on-failure -j"$(nproc)" "$@" || status=$?
log="$build/Testing/Temporary/LastTest.log"
[ -f "$log" ] && /usr/bin/python3 "$repo/tools/test_counts.py" "$log"
exit $status
