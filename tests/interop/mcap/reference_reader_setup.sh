# Sourced by the MCAP interoperability tests: installs the reference reader (@mcap/core and what
# check_mcap.mjs needs, versions pinned in package.json) into WORK_DIR (the build tree), never into
# the source tree, and copies check_mcap.mjs next to it.
#
#   setup_reference_reader SOURCE_DIR WORK_DIR
#
# Returns 77 (ctest: skipped) when node or npm is missing or the npm registry cannot be reached
# and nothing is installed yet, 1 when npm install fails although the registry answered.
setup_reference_reader() {
  local src=$1 work=$2 tool
  for tool in node npm; do
    if ! command -v "$tool" >/dev/null 2>&1; then
      echo "SKIP: $tool not found (the MCAP interoperability test needs Node.js and npm)"
      return 77
    fi
  done
  mkdir -p "$work" || return 1
  cp "$src/package.json" "$src/check_mcap.mjs" "$work/" || return 1
  # Installed once per package.json: the stamp is the package.json the install was made from.
  if ! cmp -s "$work/package.json" "$work/node_modules/.pfsd-installed-from" 2>/dev/null; then
    export npm_config_cache="$work/npm-cache" npm_config_update_notifier=false
    if ! timeout 60 npm ping >"$work/npm-ping.log" 2>&1 </dev/null; then
      echo "SKIP: the npm registry is not reachable, @mcap/core cannot be installed:"
      sed 's/^/  /' "$work/npm-ping.log"
      return 77
    fi
    # No lockfile: package.json pins every package exactly (overrides pin the indirect ones).
    if ! (cd "$work" && timeout 300 npm install --no-audit --no-fund --no-package-lock \
            --ignore-scripts </dev/null >npm-install.log 2>&1); then
      echo "FAIL: npm install failed although the registry answered:"
      sed 's/^/  /' "$work/npm-install.log"
      return 1
    fi
    cp "$work/package.json" "$work/node_modules/.pfsd-installed-from"
  fi
  (cd "$work" && npm ls --all 2>/dev/null | sed 's/^/  /') || true
  return 0
}
