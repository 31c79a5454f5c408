#!/bin/sh
# Entry point of the pfsd image (docker/Dockerfile); docs/deployment.md describes it.
#
#   pfsd-entrypoint [PFSD_ARGS...]   render the configuration, then exec pfsd --config FILE ARGS
#   pfsd-entrypoint sim [ARGS...]    render the scene, then exec pfs sim SCENE ARGS (one vehicle's
#                                    simulated sensors, on its in-vehicle domain)
#   pfsd-entrypoint render-config    print the configuration pfsd would get, and exit
#   pfsd-entrypoint render-scene     print the scene `sim` would run, and exit
#   pfsd-entrypoint COMMAND...       exec any other command (pfs echo ..., tc ..., sh)
#
# Configuration: $PFSD_CONFIG (default /etc/pfsd/pfsd.yaml, the container profile; mount your own
# file there). The variables below override single keys of it; when none is set, pfsd reads the
# file itself, unchanged. Otherwise a copy with the overrides goes to $PFSD_RUNTIME_DIR (default
# /tmp/pfsd), so relative paths in the file (service.qos_file) should be made absolute.
#   PFSD_VEHICLE_ID            -> service.vehicle_id
#   PFSD_DOMAIN_ID             -> service.domain_id
#   PFSD_TRANSPORT             -> service.transport (default | udp | loopback)
#   PFSD_LOG_LEVEL             -> service.log_level
#   PFSD_DEBUG_GRID            -> service.debug_grid (true | false)
#   PFSD_V2V_DOMAIN_ID         -> v2v.domain_id
#   PFSD_V2V_BANDWIDTH         -> v2v.bandwidth_bytes_per_s
#   PFSD_V2V_INTERFACES        -> v2v.interfaces (the radio: interface names or IPv4 addresses,
#                                 comma-separated, e.g. eth0)
# The scene for `sim`: PFS_SIM_SCENE (a shipped name such as inner_city, or a file), with the ego
# start pose replaced when any of PFS_SIM_START_X_M, PFS_SIM_START_Y_M, PFS_SIM_START_YAW_DEG is
# set (each vehicle gets its own position in the same world). `sim` publishes on
# PFSD_DOMAIN_ID, the domain of the pfsd it feeds.
#
# Values are checked here only for their shape (so nothing but a number or a word reaches the
# file); pfsd checks ranges itself and exits with status 2 on a bad value.
set -eu

die() {
  echo "pfsd-entrypoint: $*" >&2
  exit 2
}

is_int() {
  case "$1" in '' | *[!0-9]*) return 1 ;; *) return 0 ;; esac
}
is_number() {
  printf '%s' "$1" | grep -Eq '^-?[0-9]+(\.[0-9]+)?$'
}

config=${PFSD_CONFIG:-/etc/pfsd/pfsd.yaml}
runtime_dir=${PFSD_RUNTIME_DIR:-/tmp/pfsd}
datadir=${PFSD_DATADIR:-/usr/local/share/pfsd}

# Collects "section.key=value" overrides, separated by ';' (the values are checked numbers or
# words, so they hold no ';').
overrides=""
add_override() {  # KEY VALUE
  overrides="${overrides}${overrides:+;}$1=$2"
}

collect_overrides() {
  if [ -n "${PFSD_VEHICLE_ID:-}" ]; then
    is_int "$PFSD_VEHICLE_ID" || die "PFSD_VEHICLE_ID must be a non-negative integer, not '$PFSD_VEHICLE_ID'"
    add_override service.vehicle_id "$PFSD_VEHICLE_ID"
  fi
  if [ -n "${PFSD_DOMAIN_ID:-}" ]; then
    is_int "$PFSD_DOMAIN_ID" || die "PFSD_DOMAIN_ID must be a non-negative integer, not '$PFSD_DOMAIN_ID'"
    add_override service.domain_id "$PFSD_DOMAIN_ID"
  fi
  if [ -n "${PFSD_TRANSPORT:-}" ]; then
    case "$PFSD_TRANSPORT" in default | udp | loopback) ;; *) die "PFSD_TRANSPORT must be default, udp or loopback" ;; esac
    add_override service.transport "$PFSD_TRANSPORT"
  fi
  if [ -n "${PFSD_LOG_LEVEL:-}" ]; then
    case "$PFSD_LOG_LEVEL" in trace | debug | info | warn | error) ;;
      *) die "PFSD_LOG_LEVEL must be trace, debug, info, warn or error" ;; esac
    add_override service.log_level "$PFSD_LOG_LEVEL"
  fi
  if [ -n "${PFSD_DEBUG_GRID:-}" ]; then
    case "$PFSD_DEBUG_GRID" in true | false) ;; *) die "PFSD_DEBUG_GRID must be true or false" ;; esac
    add_override service.debug_grid "$PFSD_DEBUG_GRID"
  fi
  if [ -n "${PFSD_V2V_DOMAIN_ID:-}" ]; then
    is_int "$PFSD_V2V_DOMAIN_ID" || die "PFSD_V2V_DOMAIN_ID must be a non-negative integer"
    add_override v2v.domain_id "$PFSD_V2V_DOMAIN_ID"
  fi
  if [ -n "${PFSD_V2V_BANDWIDTH:-}" ]; then
    is_int "$PFSD_V2V_BANDWIDTH" || die "PFSD_V2V_BANDWIDTH must be a non-negative integer (bytes per second)"
    add_override v2v.bandwidth_bytes_per_s "$PFSD_V2V_BANDWIDTH"
  fi
  if [ -n "${PFSD_V2V_INTERFACES:-}" ]; then
    printf '%s' "$PFSD_V2V_INTERFACES" | grep -Eq '^[A-Za-z0-9._:-]+(,[A-Za-z0-9._:-]+)*$' ||
      die "PFSD_V2V_INTERFACES must be interface names or IPv4 addresses separated by commas"
    add_override v2v.interfaces "\"$PFSD_V2V_INTERFACES\""
  fi
}

# Writes FILE with the overrides applied to stdout. The file must use block style for the
# sections (`service:` on its own line, keys indented below it), as config/pfsd.yaml does; a key
# or section the file lacks is appended.
render_config() {  # FILE
  awk -v sets="$overrides" '
    function flush(sec,   k) {  # keys of section sec that were not in the file
      for (k in want) if (!(k in done) && index(k, sec ".") == 1) {
        print "  " substr(k, length(sec) + 2) ": " want[k]
        done[k] = 1
      }
    }
    BEGIN {
      n = split(sets, pairs, ";")
      for (j = 1; j <= n; j++) { i = index(pairs[j], "="); want[substr(pairs[j], 1, i - 1)] = substr(pairs[j], i + 1) }
    }
    /^[A-Za-z_][A-Za-z0-9_]*:[ \t]*(#.*)?$/ {
      if (section != "") flush(section)
      section = substr($0, 1, index($0, ":") - 1)
      print
      next
    }
    /^[^ \t#]/ { if (section != "") flush(section); section = "" }
    section != "" && /^[ \t]+[A-Za-z_][A-Za-z0-9_]*:/ {
      line = $0
      sub(/^[ \t]+/, "", line)
      key = section "." substr(line, 1, index(line, ":") - 1)
      if (key in want) {
        print "  " substr(key, length(section) + 2) ": " want[key] "  # set by the container environment"
        done[key] = 1
        next
      }
    }
    { print }
    END {
      if (section != "") flush(section)
      for (k in want) if (!(k in done)) {
        sec = substr(k, 1, index(k, ".") - 1)
        print ""
        print sec ":"
        flush(sec)
      }
    }
  ' "$1"
}

# The config file pfsd runs with: the mounted one, or a rendered copy when variables override keys.
effective_config() {
  [ -r "$config" ] || die "cannot read the configuration $config (PFSD_CONFIG)"
  collect_overrides
  if [ -z "$overrides" ]; then
    printf '%s\n' "$config"
    return
  fi
  mkdir -p "$runtime_dir"
  rendered="$runtime_dir/pfsd.yaml"
  render_config "$config" >"$rendered.tmp"
  mv "$rendered.tmp" "$rendered"
  printf '%s\n' "$rendered"
}

scene_file() {
  scene=${PFS_SIM_SCENE:-inner_city}
  case "$scene" in
    */* | *.yaml) src=$scene ;;
    *) src="$datadir/scenarios/$scene.yaml" ;;
  esac
  [ -r "$src" ] || die "cannot read the scene $src (PFS_SIM_SCENE)"
  printf '%s\n' "$src"
}

# Writes the scene with the ego start pose replaced (when a PFS_SIM_START_* is set) to stdout.
render_scene() {  # FILE
  if [ -z "${PFS_SIM_START_X_M:-}${PFS_SIM_START_Y_M:-}${PFS_SIM_START_YAW_DEG:-}" ]; then
    cat "$1"
    return
  fi
  for v in "${PFS_SIM_START_X_M:-0}" "${PFS_SIM_START_Y_M:-0}" "${PFS_SIM_START_YAW_DEG:-0}"; do
    is_number "$v" || die "PFS_SIM_START_* must be numbers, not '$v'"
  done
  grep -Eq '^  start: \{.*\}' "$1" || die "$1 has no one-line 'start: {...}' under ego:, cannot move the start"
  awk -v x="${PFS_SIM_START_X_M:-0}" -v y="${PFS_SIM_START_Y_M:-0}" -v yaw="${PFS_SIM_START_YAW_DEG:-0}" '
    /^ego:/ { in_ego = 1; print; next }
    /^[^ \t#]/ { in_ego = 0 }
    in_ego && /^  start: \{/ {
      print "  start: {x_m: " x ", y_m: " y ", yaw_deg: " yaw "}  # set by the container environment"
      next
    }
    { print }
  ' "$1"
}

case "${1:-}" in
  render-config)
    collect_overrides
    render_config "$config"
    ;;
  render-scene)
    src=$(scene_file)  # an assignment, so that set -e sees scene_file fail
    render_scene "$src"
    ;;
  sim)
    shift
    src=$(scene_file)
    mkdir -p "$runtime_dir"
    name=$(basename "$src" .yaml)
    render_scene "$src" >"$runtime_dir/$name.tmp"
    mv "$runtime_dir/$name.tmp" "$runtime_dir/$name.yaml"
    exec pfs sim "$runtime_dir/$name.yaml" --domain "${PFSD_DOMAIN_ID:-0}" "$@"
    ;;
  '' | -*)
    file=$(effective_config)
    exec pfsd --config "$file" "$@"
    ;;
  *)
    exec "$@"
    ;;
esac
