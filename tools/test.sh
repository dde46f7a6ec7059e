#!/usr/bin/env bash
# Builds and runs every test: GoogleTest (C++), pytest on the bindings (plain python3) and the
# pytest suite inside headless Blender, all through CTest. Prints each suite's counts at the end.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
"$repo/tools/setup.sh"
build="${MIMIC_BUILD_DIR:-$repo/build}"
cd "$build"
status=0
ctest --output-on-failure -j"$(nproc)" "$@" || status=$?
log="$build/Testing/Temporary/LastTest.log"
if [ -f "$log" ]; then
  echo "GoogleTest cases passed: $(grep -c '^\[  PASSED  \] 1 test\.' "$log" || true)"
  grep -hE "^=*\s*[0-9]+ (passed|failed)" "$log" | sed 's/^/pytest: /' || true
fi
exit $status
