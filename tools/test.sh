#!/usr/bin/env bash
# Builds and runs every test: GoogleTest (C++), pytest on the bindings (plain python3) and the
# pytest suite inside headless Blender, all through CTest.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
"$repo/tools/setup.sh"
cd "${MIMIC_BUILD_DIR:-$repo/build}"
ctest --output-on-failure -j"$(nproc)" "$@"
