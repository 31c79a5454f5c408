#!/usr/bin/env bash
# The full multi-stage build of docker/Dockerfile (ctest container.FullImageBuild): the build
# stage installs the packages and compiles pfsd inside debian:12, as a fresh clone elsewhere
# would, then the image's pfsd checks its configuration and `pfs sim --list` runs in it.
#
#   full_build_test.sh SOURCE_DIR
#
# It takes about an hour on 2 cores (docs/deployment.md has the numbers), more than CI's whole
# 45-minute budget, so by default it is skipped (exit 77, saying so). PFS_FULL_IMAGE_BUILD=1
# builds; PFS_FULL_IMAGE_BUILD=auto builds only when what it tests changed: any file under
# docker/ or scripts/ differs between HEAD (plus uncommitted changes) and the base, which is
# $PFS_CI_BASE when set, else the merge base with main (origin/main, then main) when HEAD is not
# on main, else HEAD^; when git cannot tell (no history, a shallow clone without the base), it
# builds. Skips say why; so do a missing engine or not being root.
set -euo pipefail
src=$1
cd "$src"

skip() {
  echo "SKIP: $*"
  exit 77
}

[ "$(id -u)" -eq 0 ] || skip "needs root (rootful podman, debootstrap for the base image)"
docker/image engine >/dev/null || skip "no container engine (podman + runc: scripts/install-deps; or a Docker daemon)"

decide() {
  case "${PFS_FULL_IMAGE_BUILD:-0}" in
    1) echo "PFS_FULL_IMAGE_BUILD=1: building"; return 0 ;;
    auto) ;;
    *) skip "the full build takes about an hour on 2 cores, beyond CI's 45 minutes: PFS_FULL_IMAGE_BUILD=1 builds, =auto builds when docker/ or scripts/ changed" ;;
  esac
  local base="${PFS_CI_BASE:-}" head main
  if ! head=$(git rev-parse -q --verify HEAD 2>/dev/null); then
    echo "not a git checkout: cannot tell what changed, building"
    return 0
  fi
  if [ -z "$base" ]; then
    for main in origin/main main; do
      if m=$(git rev-parse -q --verify "$main^{commit}" 2>/dev/null); then
        if [ "$m" = "$head" ]; then
          base=HEAD^
        else
          base=$(git merge-base HEAD "$main" 2>/dev/null || true)
        fi
        break
      fi
    done
    [ -n "$base" ] || base=HEAD^
  fi
  if ! git rev-parse -q --verify "$base^{commit}" >/dev/null 2>&1; then
    echo "base $base is not in this clone (shallow?): cannot tell what changed, building"
    return 0
  fi
  local changed
  changed=$( { git diff --name-only "$base" HEAD -- docker scripts; git status --porcelain -- docker scripts | cut -c4-; } | sort -u)
  if [ -z "$changed" ]; then
    skip "nothing under docker/ or scripts/ changed since $(git rev-parse --short "$base") (PFS_FULL_IMAGE_BUILD=1 forces the full build)"
  fi
  echo "changed under docker/ or scripts/ since $(git rev-parse --short "$base"):"
  printf '  %s\n' $changed
}
decide

tag=localhost/pfsd:full-ctest
start=$(date +%s)
docker/image build "$tag"
eng=$(docker/image engine)
[ "$eng" != podman ] || export CONTAINERS_CONF=${CONTAINERS_CONF:-$src/docker/containers.conf}
"$eng" run --rm "$tag" pfsd --check-config /etc/pfsd/pfsd.yaml
scenes=$("$eng" run --rm "$tag" pfs sim --list)
echo "$scenes" | grep -q inner_city || { echo "FAIL: the image's pfs sim --list has no inner_city:"; echo "$scenes"; exit 1; }
user=$("$eng" image inspect --format '{{.Config.User}}' "$tag")
[ "$user" = 10001:10001 ] || { echo "FAIL: the image runs as '$user'"; exit 1; }
echo "PASS: full build of $tag in $(( $(date +%s) - start )) s"
