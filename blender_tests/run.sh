#!/usr/bin/env bash
# Runs the in-Blender tests in one supported Blender (CTest entries "blender_tests_<version>"):
#   blender_tests/run.sh VERSION [pytest args]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
version="$1"
shift
export MIMIC_BLENDER_VERSION="$version"
"$here/../tools/install_addon.sh" >/dev/null
exec "$here/../tools/blender" "$version" -b --factory-startup --python-exit-code 1 -P "$here/run_pytest.py" -- "$@"
