#!/usr/bin/env bash
# Soak: pfsd for SECONDS at twice the input rates of the inner-city scene (both radars at 30.8 Hz
# instead of 15.4, ego-motion at 200 Hz), the scene replayed back to back, with a hostile
# publisher beside it (tests/soak/hostile_publisher.cpp: NaN detections, absurd accuracies, a
# radar claiming 360 deg and 1000 m, ego-motion an hour ahead or at 1e6 m/s from a second writer,
# a disparity image of the wrong size, random and forged V2V payloads, random bytes under the
# radar and ego-motion types). Asserts: pfsd runs to the
# end and stops on SIGTERM with status 0; its RSS at the end is within 5 % of the RSS after the
# warm-up (a quarter of the run); maps keep flowing (no status period without a new map beyond
# the scene restarts, and at least 20 maps a second over the run); every hostile sample pfsd
# got is counted in Status under a reject reason.
#
#   soak.sh PFSD PFS HOSTILE SOURCE_DIR DOMAIN V2V_DOMAIN SECONDS
#
# ctest runs 300 s (soak.FiveMinutes); docs/security.md has an hour's run.
set -euo pipefail
pfsd=$1 pfs=$2 hostile=$3 src=$4 domain=$5 v2v_domain=$6 seconds=$7
work=$(mktemp -d /tmp/pfsd-soak.XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT

# Twice the input rates: every period halved.
sed -e 's/period_s: 0.065/period_s: 0.0325/' -e 's/phase_s: 0.0325/phase_s: 0.01625/' \
  "$src/config/scenarios/inner_city.yaml" >"$work/scene.yaml"
printf '  ego_motion: {period_s: 0.005}\n' >"$work/ego.yaml"
python3 - "$work/scene.yaml" "$work/ego.yaml" <<'PY'
import sys
scene, ego = sys.argv[1], open(sys.argv[2]).read()
lines = open(scene).read().split("\n")
out = []
for l in lines:
    out.append(l)
    if l.strip() == "sensors:":
        out.append(ego.rstrip("\n"))
open(scene, "w").write("\n".join(out))
PY

cat >"$work/pfsd.yaml" <<CFG
service:
  domain_id: $domain
  transport: loopback
  status_period_s: 1
  qos_file: $src/config/qos/pfsd_qos.xml
v2v:
  domain_id: $v2v_domain
CFG

# Under AddressSanitizer (the CI build) freed memory waits in ASan's quarantine (256 MB by
# default) before it is reused, so RSS climbs for minutes without any leak: the soak measures
# pfsd's own memory with the quarantine off (leaks are still reported at exit).
ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}quarantine_size_mb=0:thread_local_quarantine_size_kb=0" \
  "$pfsd" --config "$work/pfsd.yaml" >"$work/pfsd.log" 2>&1 &
pfsd_pid=$!
pids+=($pfsd_pid)
"$pfs" echo rt/pfs/status --domain "$domain" --transport loopback >"$work/status.jsonl" 2>/dev/null &
pids+=($!)
sleep 2
(
  end=$(( $(date +%s) + seconds ))
  while [ "$(date +%s)" -lt "$end" ]; do
    left=$(( end - $(date +%s) ))
    [ "$left" -ge 2 ] || break
    d=$(( left < 30 ? left : 30 ))
    "$pfs" sim "$work/scene.yaml" --duration "$d" --domain "$domain" --transport loopback \
      --wait 5 >>"$work/sim.log" 2>&1 || echo "sim exited $?" >>"$work/sim.log"
  done
) &
sim_loop=$!
pids+=($sim_loop)
"$hostile" --domain "$domain" --v2v-domain "$v2v_domain" --transport loopback --rate 20 \
  --duration "$(( seconds - 2 ))" --vehicle-id 1 >"$work/hostile.json" 2>"$work/hostile.log" &
hostile_pid=$!
pids+=($hostile_pid)

start=$(date +%s)
: >"$work/rss.txt"
while kill -0 "$hostile_pid" 2>/dev/null; do
  if ! kill -0 "$pfsd_pid" 2>/dev/null; then echo "FAIL: pfsd died"; tail -20 "$work/pfsd.log"; exit 1; fi
  echo "$(( $(date +%s) - start )) $(awk '/VmRSS/ {print $2}' /proc/$pfsd_pid/status)" >>"$work/rss.txt"
  sleep 5
done
wait "$hostile_pid" || true
wait "$sim_loop" 2>/dev/null || true
sleep 2
kill -TERM "$pfsd_pid"
stopped=0
for _ in $(seq 50); do kill -0 "$pfsd_pid" 2>/dev/null || { stopped=1; break; }; sleep 0.1; done
[ "$stopped" = 1 ] || { echo "FAIL: pfsd did not stop within 5 s of SIGTERM"; exit 1; }
status=0
wait "$pfsd_pid" || status=$?
[ "$status" = 0 ] || { echo "FAIL: pfsd exited $status"; tail -20 "$work/pfsd.log"; exit 1; }

python3 - "$work" "$seconds" <<'PY'
import json, sys
work, seconds = sys.argv[1], float(sys.argv[2])
rss = [tuple(map(int, l.split())) for l in open(f"{work}/rss.txt") if len(l.split()) == 2]
status = [json.loads(l) for l in open(f"{work}/status.jsonl") if l.strip().startswith("{")]
sent = json.load(open(f"{work}/hostile.json"))["sent"]
ok = True
warm = [kb for t, kb in rss if t >= seconds / 4]
if len(warm) < 2:
    print("FAIL: too few RSS samples"); sys.exit(1)
growth = (warm[-1] - warm[0]) / warm[0]
print(f"RSS: {rss[0][1] / 1024:.1f} MB at start, {warm[0] / 1024:.1f} MB after warm-up, "
      f"{warm[-1] / 1024:.1f} MB at the end ({100 * growth:+.1f} %), max {max(kb for _, kb in rss) / 1024:.1f} MB")
if growth > 0.05:
    print("FAIL: RSS grew by more than 5 % after the warm-up"); ok = False
last = status[-1]
maps = last["maps_published"]
print(f"maps: {maps} in {seconds:.0f} s ({maps / seconds:.1f} a second); Status state {last['state']}")
if maps < 20 * seconds * 0.9:
    print("FAIL: fewer than 20 maps a second"); ok = False
# A scene restart costs a few status periods without a map (pfs sim starts and is discovered
# again: 1-3 s, longer under ASan); anything else is a stall.
stalls, run, longest, prev = 0, 0, 0, None
for s in status:
    if prev is not None and s["maps_published"] == prev:
        stalls += 1
        run += 1
        longest = max(longest, run)
    else:
        run = 0
    prev = s["maps_published"]
restarts = int(seconds // 30) + 1
print(f"status periods without a new map: {stalls}, at most {longest} in a row "
      f"(scene restarts: {restarts})")
if stalls > 4 * restarts + 2 or longest > 5:
    print("FAIL: maps stalled"); ok = False
rej = {i["topic"]: i["rejected"] for i in last["inputs"]}
# Each kind under the reasons it must be counted as (a sample lost on loopback is not counted:
# 90 %). The hostile ego-motion writer is a second writer: other_writer, or, while it owns the
# input in a gap between two scene runs, the reason of its own fault.
checks = [("rt/sensors/radar/scan", ["radar_nan"], ["non_finite"]),
          # The radar check against the configured sensor (geometry_mismatch) runs before core's
          # accuracy limits, so coarse accuracies from a configured radar are refused there.
          ("rt/sensors/radar/scan", ["radar_accuracy", "radar_wide"],
           ["accuracy_out_of_limits", "geometry_mismatch"]),
          ("rt/vehicle/ego_motion", ["ego_future", "ego_absurd"],
           ["other_writer", "stamp_in_future", "speed_out_of_limits"]),
          ("rt/sensors/stereo/disparity", ["disparity_mismatch"], ["size_mismatch"]),
          ("rt/pfs/v2v", ["v2v_garbage", "v2v_own_id"],
           ["malformed", "bound_exceeded", "decode_failed", "out_of_range", "own_vehicle_id"])]
for topic, kinds, reasons in checks:
    n = sum(sent.get(k, 0) for k in kinds)
    got = sum(rej.get(topic, {}).get(r, 0) for r in reasons)
    print(f"{topic}: {'+'.join(kinds)} {n} sent, {got} counted as {'/'.join(reasons)}")
    if got < 0.9 * n:
        print(f"FAIL: hostile samples on {topic} not counted"); ok = False
print("rejected by topic:", json.dumps(rej))
sys.exit(0 if ok else 1)
PY
echo "PASS: soak of ${seconds} s"
