#!/usr/bin/env bash
# A second DDS implementation subscribes to pfsd: pfsd (Fast DDS) runs the inner-city scene fed
# by `pfs sim`; a Cyclone DDS subscriber (cyclone_subscriber.c, built from pfsd's IDL with the
# wire type names) and Fast DDS's `pfs echo` read rt/pfs/map side by side. The test asserts that
# Cyclone receives maps, V2V samples and status, that every map it receives is field for field
# the map `pfs echo` received with the same stamp, and that a Cyclone subscriber joining after
# the scene has ended still gets the latest map (transient local).
#
#   cyclone_subscriber_test.sh PFSD PFS CYCLONE_SUBSCRIBER SOURCE_DIR DOMAIN
#
# Loopback only (pfsd's `transport: loopback`, Cyclone bound to 127.0.0.1), on a domain of its
# own; every process is stopped and the scratch directory removed on exit.
set -euo pipefail
pfsd=$1 pfs=$2 sub=$3 src=$4 domain=$5
work=$(mktemp -d /tmp/pfsd-interop.XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT

cat >"$work/pfsd.yaml" <<EOF
service:
  domain_id: $domain
  transport: loopback
  vehicle_id: 7
  status_period_s: 0.5
  qos_file: $src/config/qos/pfsd_qos.xml
pipeline:
  check_future_stamps: false
v2v:
  domain_id: $domain
EOF
cat >"$work/cyclone.xml" <<EOF
<CycloneDDS><Domain id="any"><General>
  <Interfaces><NetworkInterface address="127.0.0.1" multicast="true"/></Interfaces>
  <AllowMulticast>true</AllowMulticast>
</General></Domain></CycloneDDS>
EOF
export CYCLONEDDS_URI="file://$work/cyclone.xml"

"$pfsd" --config "$work/pfsd.yaml" >"$work/pfsd.log" 2>&1 &
pids+=($!)
"$pfs" echo rt/pfs/map --domain "$domain" --transport loopback >"$work/fastdds.jsonl" 2>"$work/echo.log" &
pids+=($!)
# Cyclone reads for 14 s: discovery, the 8 s scene, and the last samples.
"$sub" "$domain" 14 20 5 3 "$work/cyclone.jsonl" >"$work/sub.log" 2>&1 &
sub_pid=$!
"$pfs" sim inner_city --duration 8 --domain "$domain" --transport loopback --wait 10 \
  >"$work/sim.log" 2>&1 || { echo "pfs sim failed:"; cat "$work/sim.log"; exit 1; }
status=0
wait "$sub_pid" || status=$?
cat "$work/sub.log"
if [ "$status" -ne 0 ]; then
  echo "FAIL: the Cyclone DDS subscriber did not get what pfsd publishes (exit $status)"
  echo "--- pfsd.log"; tail -20 "$work/pfsd.log"
  exit 1
fi

# Late joiner: the scene is over, pfsd publishes no new map; transient local must still deliver
# the latest one (and status keeps coming). V2V is best effort and volatile: none expected.
"$sub" "$domain" -8 1 0 1 "$work/late.jsonl" >"$work/late.log" 2>&1 || {
  cat "$work/late.log"
  echo "FAIL: a late-joining Cyclone DDS subscriber did not get the latest map"
  exit 1
}
cat "$work/late.log"

kill -INT "${pids[1]}" 2>/dev/null || true  # pfs echo flushes and exits

python3 - "$work/fastdds.jsonl" "$work/cyclone.jsonl" "$work/late.jsonl" <<'EOF'
import json, sys
fast = {}
for line in open(sys.argv[1]):
    line = line.strip()
    if line:
        m = json.loads(line)
        fast[m["stamp_ns"]] = m
cyc = [json.loads(l) for l in open(sys.argv[2]) if l.strip()]
late = [json.loads(l) for l in open(sys.argv[3]) if l.strip()]
attr = {"obstacle": 0, "unknown": 1}
kind = {"circle": 0, "rectangle": 1}

def same(c, f):
    b = f["boundary"]
    if c["control_points"] != b["control_points"]:
        return "control points differ"
    if c["attributes"] != [attr[a] for a in b["attributes"]]:
        return "attributes differ"
    if len(c["primitives"]) != len(f["primitives"]):
        return "primitive count differs"
    for cp, fp in zip(c["primitives"], f["primitives"]):
        if cp[0] != kind[fp["kind"]] or cp[1:3] != fp["center"]:
            return "primitive kind or centre differs"
        size = [fp["radius"], 0.0, 0.0, 0.0] if fp["kind"] == "circle" else [0.0, fp["length"], fp["width"], fp["yaw"]]
        if fp["kind"] == "circle" and cp[3] != size[0]:
            return "circle radius differs"
        if fp["kind"] == "rectangle" and cp[4:7] != size[1:]:
            return "rectangle size differs"
    return None

common = [c for c in cyc if c["stamp_ns"] in fast]
bad = [(c["stamp_ns"], same(c, fast[c["stamp_ns"]])) for c in common]
bad = [b for b in bad if b[1]]
nonempty = sum(1 for c in common if c["control_points"])
print(f"interop: Cyclone got {len(cyc)} maps, Fast DDS {len(fast)}; {len(common)} by stamp in both "
      f"({nonempty} non-empty), {len(bad)} differ")
ok = True
if len(common) < 0.9 * len(cyc) or nonempty < 10:
    print("FAIL: too few maps seen by both subscribers"); ok = False
if bad:
    print("FAIL: first difference at stamp", bad[0][0], ":", bad[0][1]); ok = False
if not late or not late[-1]["control_points"]:
    print("FAIL: the late joiner got no map or an empty one"); ok = False
elif late[-1]["stamp_ns"] != max(c["stamp_ns"] for c in cyc):
    print("FAIL: the late joiner's map is not the latest one"); ok = False
sys.exit(0 if ok else 1)
EOF
echo "PASS: Cyclone DDS reads pfsd's map, V2V and status topics"
