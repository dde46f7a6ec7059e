#!/usr/bin/env bash
# Runs the in-Blender tests (CTest entry "blender_tests").
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
"$here/../tools/install_addon.sh" >/dev/null
exec blender -b --factory-startup --python-exit-code 1 -P "$here/run_pytest.py" -- "$@"
