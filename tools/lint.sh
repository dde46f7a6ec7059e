#!/usr/bin/env bash
# Lint: ruff (ruff.toml) on every Python file and clang-format (.clang-format) on every C++ file;
# exits 1 naming what differs. `tools/lint.sh --fix` rewrites the files instead. Installs what it
# needs: Debian's clang-format, ruff pinned from PyPI into the build venv.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
cd "$repo"
venv="${MIMIC_CACHE:-$HOME/.cache/mimic}/build-venv"
ruff_pin=0.17.8
if ! command -v clang-format >/dev/null; then
  sudo_=""; [ "$(id -u)" = 0 ] || sudo_=sudo
  $sudo_ apt-get update -qq && DEBIAN_FRONTEND=noninteractive $sudo_ apt-get install -y -qq --no-install-recommends clang-format >/dev/null
fi
if [ ! -x "$venv/bin/ruff" ] || [ "$("$venv/bin/ruff" --version)" != "ruff $ruff_pin" ]; then
  [ -x "$venv/bin/pip" ] || /usr/bin/python3 -m venv "$venv"
  "$venv/bin/pip" install -q "ruff==$ruff_pin" 2>&1 | grep -v "^WARNING: Location" || true
fi
mapfile -t cxx < <(git ls-files 'native/*.cc' 'native/*.h' 'tests/*.cc' 'tests/*.h')
if [ "${1:-}" = --fix ]; then
  "$venv/bin/ruff" check --fix addon tools tests blender_tests
  clang-format -i "${cxx[@]}"
  exit 0
fi
status=0
"$venv/bin/ruff" check --quiet addon tools tests blender_tests || status=1
clang-format --dry-run -Werror "${cxx[@]}" 2>&1 | grep -E "(warning|error): code should be clang-formatted" | cut -d: -f1 | sort -u | sed 's/$/: not clang-formatted (tools\/lint.sh --fix)/' >&2 || true
clang-format --dry-run -Werror "${cxx[@]}" >/dev/null 2>&1 || status=1
exit $status
