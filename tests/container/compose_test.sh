#!/usr/bin/env bash
# docker/compose.yaml run for real (ctest container.ComposeThreeVehicles): three vehicles, each a
# pfsd and a `pfs sim` in one network namespace, exchange V2V samples over the compose network;
# `pfs echo rt/pfs/v2v` inside vehicle 1 must see the samples of vehicles 2 and 3, and each
# vehicle's Status must say that it makes maps and hears the others' V2V samples.
#
#   compose_test.sh SOURCE_DIR IMAGE_BUILD_DIR DOMAIN_1 DOMAIN_2 DOMAIN_3 V2V_DOMAIN
#
# Builds the image from IMAGE_BUILD_DIR first (docker/image runtime; its layers are cached, so
# after container.ImageRunsPfsd this takes seconds) as localhost/pfsd:ctest-compose. The file runs
# unchanged except for the DDS domains: an override file moves vehicles 1-3 and the V2V network
# to the given ones, so that it cannot meet anything else on this machine. Runs it through
# docker/compose (docker-compose over podman's API, or Docker's Compose). Exits 77 (skipped)
# when it cannot run, saying why.
set -euo pipefail
src=$1 build_dir=$2 d1=$3 d2=$4 d3=$5 dv=$6
cd "$src"

skip() {
  echo "SKIP: $*"
  exit 77
}
[ "$(id -u)" -eq 0 ] || skip "needs root (rootful podman)"
eng=$(docker/image engine) || skip "no container engine"
if [ "$eng" = podman ]; then
  export CONTAINERS_CONF=${CONTAINERS_CONF:-$src/docker/containers.conf}
  command -v docker-compose >/dev/null || skip "docker-compose is not installed (scripts/install-deps)"
else
  docker compose version >/dev/null 2>&1 || command -v docker-compose >/dev/null || skip "no Compose for Docker"
fi
[ -f "$build_dir/CMakeCache.txt" ] || skip "$build_dir is not built (scripts/build build)"
image=localhost/pfsd:ctest-compose
docker/image runtime "$build_dir" "$image" >"/tmp/pfsd-compose-image.$$.log" 2>&1 ||
  { cat "/tmp/pfsd-compose-image.$$.log"; rm -f "/tmp/pfsd-compose-image.$$.log"; echo "FAIL: docker/image runtime"; exit 1; }
tail -n 1 "/tmp/pfsd-compose-image.$$.log"
rm -f "/tmp/pfsd-compose-image.$$.log"

project=pfsd-ctest-$$
work=$(mktemp -d /tmp/pfsd-compose-test.XXXXXX)
{
  echo "# Moves the vehicles' domains and the V2V domain of docker/compose.yaml to the test's own."
  echo "services:"
  for v in 1 2 3; do
    eval "d=\$d$v"
    echo "  pfsd-$v:"
    echo "    environment: {PFSD_DOMAIN_ID: \"$d\", PFSD_V2V_DOMAIN_ID: \"$dv\"}"
    echo "  sim-$v:"
    echo "    environment: {PFSD_DOMAIN_ID: \"$d\"}"
  done
} >"$work/domains.yaml"
export PFSD_IMAGE=$image PFSD_COMPOSE_PROJECT=$project PFSD_COMPOSE_FILES=$work/domains.yaml
# A podman API service of the test's own, so that it never shares one with a person's session.
export PFSD_PODMAN_SOCKET=$work/podman.sock
dc() { docker/compose "$@"; }
cleanup() {
  dc down -t 5 >"$work/down.log" 2>&1 || true  # its errors: see below
  # docker-compose 1.29 over podman's API may leave a stopped pfsd-N behind (its sim still held
  # the namespace when it was removed), and with it the network.
  if [ "$eng" = podman ]; then
    for c in $(podman ps -aq --filter "label=com.docker.compose.project=$project"); do
      podman rm -f "$c" >/dev/null 2>&1 || true
    done
    podman network rm "${project}_v2v" >/dev/null 2>&1 || true
    if [ -f "$PFSD_PODMAN_SOCKET.pid" ]; then kill -TERM "$(cat "$PFSD_PODMAN_SOCKET.pid")" 2>/dev/null || true; fi
  fi
  rm -rf "$work"
}
trap cleanup EXIT

# The container of a service, by the labels Compose puts on it (an engine call, not a Compose one,
# which costs seconds each over podman's API on a loaded machine).
cid() {
  "$eng" ps -q --filter "label=com.docker.compose.project=$project" \
    --filter "label=com.docker.compose.service=$1"
}

start=$(date +%s.%N)
dc up -d >"$work/up.log" 2>&1 || { cat "$work/up.log"; echo "FAIL: compose up"; exit 1; }
echo "compose up -d: $(awk -v s="$start" -v e="$(date +%s.%N)" 'BEGIN { printf "%.1f", e - s }') s"
"$eng" ps --filter "label=com.docker.compose.project=$project" --format '{{.Names}} {{.Status}}'

# Vehicle 1's pfs echo on the V2V domain: 20 s of samples, from the other two vehicles.
"$eng" exec "$(cid pfsd-1)" pfs echo rt/pfs/v2v --domain "$dv" --transport udp -n 300 -t 20 \
  >"$work/v2v.jsonl" 2>"$work/echo.err" || true
python3 - "$work/v2v.jsonl" <<'EOF'
import collections, json, sys
ids = collections.Counter(json.loads(l).get("vehicle_id") for l in open(sys.argv[1]) if l.strip())
print("pfs echo rt/pfs/v2v in pfsd-1, 20 s: samples by vehicle id:", dict(sorted(ids.items())))
missing = {2, 3} - set(ids)
if missing:
    sys.exit(f"FAIL: no V2V samples from vehicle(s) {sorted(missing)}")
if min(ids[v] for v in (2, 3)) < 20:
    sys.exit("FAIL: fewer than 20 samples from a vehicle in 20 s")
EOF

for v in 1 2 3; do
  eval "d=\$d$v"
  "$eng" exec "$(cid pfsd-$v)" pfs echo rt/pfs/status --domain "$d" --transport udp -n 1 -t 10 >"$work/status-$v.json"
  python3 - "$work/status-$v.json" "$v" <<'EOF'
import json, re, sys
s = json.loads(open(sys.argv[1]).readline())
v, summary = sys.argv[2], s.get("summary", "")
print(f"pfsd-{v} Status: state {s.get('state')}, cycles {s.get('cycles')}: {summary}")
if s.get("state") not in (1, 2) or not s.get("cycles"):
    sys.exit(f"FAIL: pfsd-{v} is not making maps")
m = re.search(r"V2V heard (\d+)", summary)
if not m or int(m.group(1)) == 0:
    sys.exit(f"FAIL: pfsd-{v} hears no other vehicle's V2V samples")
EOF
done
ids=$(for s in pfsd-1 sim-1 pfsd-2 sim-2 pfsd-3 sim-3; do cid "$s"; done)
# shellcheck disable=SC2086
"$eng" stats --no-stream --format '{{.Name}} {{.MemUsage}} {{.CPUPerc}}' $ids || true
echo PASS
