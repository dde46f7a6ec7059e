#!/usr/bin/env bash
# Debian 13's Blender on this Debian 12 machine: a Debian 13 root (debootstrap, Debian's own
# packages) under the cache, in which Debian 13's blender package is installed; commands run in
# it see this machine's files at the same paths (the work folder, /tmp, $HOME, /usr/share/assimp).
#   tools/debian13.sh --install     make the root and install the pinned blender (once; cached)
#   tools/debian13.sh --installed   exit 0 when it is installed
#   tools/debian13.sh CMD [ARGS]    run CMD in it (a private mount namespace: nothing stays mounted)
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
cache="${MIMIC_CACHE:-$HOME/.cache/mimic}"
root="$cache/debian13"
pin="$(grep -v '^#' "$repo/tools/blender_versions.tsv" | awk '$2 == "debian" {print $3; exit}')"
# Blender and what the tests, the batch and the figures use inside it (Debian 13's packages).
packages=("blender=$pin" python3-numpy python3-pytest python3-matplotlib python3-jsonschema python3-distributed
          python3-tqdm python3-psutil)
stamp="$root/.mimic-installed-$(echo "${packages[*]}" | md5sum | cut -c1-8)"
case "${1:-}" in
  --installed) [ -f "$stamp" ]; exit ;;
  --install)
    [ -f "$stamp" ] && exit 0
    command -v debootstrap >/dev/null || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq debootstrap >/dev/null
    if [ ! -x "$root/usr/bin/apt-get" ]; then
      rm -rf "$root.tmp"
      debootstrap --variant=minbase trixie "$root.tmp" http://deb.debian.org/debian >"$cache/debootstrap.log" 2>&1 \
        || { tail -5 "$cache/debootstrap.log" >&2; echo "debian13: debootstrap failed (log: $cache/debootstrap.log)" >&2; exit 1; }
      rm -rf "$root"  # a root left half-made by an interrupted run
      mv "$root.tmp" "$root"
    fi
    chroot "$root" bash -c "apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
      --no-install-recommends ${packages[*]} >/dev/null"
    touch "$stamp"
    exit 0 ;;
  "") echo "usage: tools/debian13.sh --install | --installed | CMD [ARGS]" >&2; exit 2 ;;
esac
[ -f "$stamp" ] || { echo "debian13: Debian 13's blender is not installed: run tools/setup.sh" >&2; exit 2; }
# Already in the root (a test in Debian 13's Blender starting another Blender): run it here.
[ "${MIMIC_IN_DEBIAN13:-}" = 1 ] && exec "$@"
# The folder holding the repository (and ../shared beside it), /tmp, $HOME and the current
# folder are bound at their own paths; then CMD runs in the root from the current folder.
binds=("$(dirname "$repo")" /tmp "$HOME" "$PWD")
[ -d /usr/share/assimp ] && binds+=(/usr/share/assimp)
# The shared clips beside the repository may be a link to elsewhere: bind where it points too.
shared="$(dirname "$repo")/shared"
[ -L "$shared" ] && [ -d "$shared" ] && binds+=("$(readlink -f "$shared")")
exec unshare --mount --propagation private -- /bin/bash -c '
  set -e
  root="$1"; shift
  count="$1"; shift
  bound=()
  for ((i = 0; i < count; i++)); do
    d="$1"; shift
    case "$d" in /|/usr|/usr/bin|/usr/lib|/etc|/etc/*|/proc|/sys|/dev|/bin|/lib|/sbin) continue ;; esac
    inside=0
    for b in "${bound[@]}"; do case "$d/" in "$b"/*) inside=1 ;; esac; done
    [ "$inside" = 1 ] && continue
    mkdir -p "$root$d"
    mount --rbind "$d" "$root$d"
    bound+=("$d")
  done
  for d in proc sys dev; do mount --rbind "/$d" "$root/$d"; done
  cwd="$PWD"
  export MIMIC_IN_DEBIAN13=1
  exec chroot "$root" /bin/sh -c "cd \"\$0\" && exec \"\$@\"" "$cwd" "$@"
' mimic-debian13 "$root" "${#binds[@]}" "${binds[@]}" "$@"
