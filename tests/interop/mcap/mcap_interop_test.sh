#!/usr/bin/env bash
# MCAP interoperability: files written by pfsd::mcap::Writer (mcap_sample_writer) are read by the
# reference TypeScript reader @mcap/core (check_mcap.mjs), versions pinned in package.json.
# npm installs into WORK_DIR (the build tree), never into the source tree. Exits 77 (ctest: skipped)
# when node or npm is missing or the npm registry cannot be reached and nothing is installed yet.
#
# Usage: mcap_interop_test.sh MCAP_SAMPLE_WRITER SOURCE_DIR WORK_DIR
set -euo pipefail
writer=$1
src=$2
work=$3

for tool in node npm; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "SKIP: $tool not found (the MCAP interoperability test needs Node.js and npm)"
    exit 77
  fi
done

mkdir -p "$work"
cp "$src/package.json" "$src/check_mcap.mjs" "$work/"
# Installed once per package.json: the stamp is the package.json the install was made from.
if ! cmp -s "$work/package.json" "$work/node_modules/.pfsd-installed-from" 2>/dev/null; then
  export npm_config_cache="$work/npm-cache" npm_config_update_notifier=false
  if ! timeout 60 npm ping >"$work/npm-ping.log" 2>&1 </dev/null; then
    echo "SKIP: the npm registry is not reachable, @mcap/core cannot be installed:"
    sed 's/^/  /' "$work/npm-ping.log"
    exit 77
  fi
  # No lockfile: package.json pins every package exactly (overrides pin the indirect ones).
  if ! (cd "$work" && timeout 300 npm install --no-audit --no-fund --no-package-lock \
          --ignore-scripts </dev/null >npm-install.log 2>&1); then
    echo "FAIL: npm install failed although the registry answered:"
    sed 's/^/  /' "$work/npm-install.log"
    exit 1
  fi
  cp "$work/package.json" "$work/node_modules/.pfsd-installed-from"
fi
(cd "$work" && npm ls --all 2>/dev/null | sed 's/^/  /') || true

samples="$work/samples"
rm -rf "$samples"
mkdir -p "$samples"
"$writer" "$samples"
node "$work/check_mcap.mjs" "$samples"
