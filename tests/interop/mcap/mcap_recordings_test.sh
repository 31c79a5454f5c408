#!/usr/bin/env bash
# The reference TypeScript reader (@mcap/core, check_mcap.mjs) reads the files pfsd's commands
# write, and finds in them what pfsd's own reader finds:
#   record.mcap  `pfs record` while pfsd runs the inner-city scene of `pfs sim`, ended by SIGINT;
#   maps.mcap    `pfs replay --offline record.mcap --out maps.mcap`;
#   killed.mcap  `pfs record` of the scene once more, killed with SIGKILL 3 s into it: no
#                footer, McapIndexedReader must refuse it and McapStreamReader read every message
#                of its complete chunks (the recorder closes one a second), as pfsd's reader does.
# `mcap_sample_writer --describe` copies the three files and writes expected.json from
# pfsd::mcap::Reader (header, schemas, channels, statistics, chunk indexes, every message).
# Then, as a check of the check, one byte inside a chunk of record.mcap is flipped and
# check_mcap.mjs must fail.
#
#   mcap_recordings_test.sh PFSD PFS MCAP_SAMPLE_WRITER SOURCE_DIR PROJECT_DIR WORK_DIR DOMAIN
#
# DDS on loopback only, on a domain of its own; exits 77 (ctest: skipped) as
# mcap_interop_test.sh does without node, npm or the registry. Every process it starts is stopped
# and its scratch directory removed on exit.
set -euo pipefail
pfsd=$1 pfs=$2 writer=$3 src=$4 project=$5 work=$6 domain=$7

. "$src/reference_reader_setup.sh"
setup_reference_reader "$src" "$work" || exit $?

scratch=$(mktemp -d /tmp/pfsd-mcap-recordings.XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  rm -rf "$scratch"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for f in pfsd.log record.log sim.log replay.log; do
    [ -f "$scratch/$f" ] && { echo "--- $f"; tail -15 "$scratch/$f"; }
  done
  exit 1
}

cat >"$scratch/pfsd.yaml" <<EOF2
service:
  domain_id: $domain
  transport: loopback
  status_period_s: 0.5
  qos_file: $project/config/qos/pfsd_qos.xml
pipeline:
  check_future_stamps: false
v2v:
  enabled: false
EOF2
dds=(--domain "$domain" --transport loopback)

# What the files must hold for the comparison to mean something. The scene's inputs, pfsd's maps
# and the replay's maps in numbers (exit 3): Fast DDS 2.9 now and then loses the endpoint
# exchange between two participants until the next announcement 3 s later, and a recorder then
# misses most of a 3 s scene, so that scene is recorded again (at most 3 times). The layout
# (exit 1): record.mcap complete in two chunks or more, killed.mcap truncated with complete
# chunks over 1.5 s or more (the recorder closes one a second).
cat >"$scratch/content.mjs" <<'EOF2'
import { readFileSync } from "node:fs";
const files = JSON.parse(readFileSync(process.argv[2], "utf8")).files;
const byName = Object.fromEntries(files.map((f) => [f.name, f]));
let code = 0;
const count = (f, topic) => {
  const ids = new Set(f.channels.filter((c) => c.topic === topic).map((c) => c.id));
  return f.messages.filter((m) => ids.has(m.channelId)).length;
};
const topics = (f) => [...new Set(f.channels.map((c) => c.topic))].map((t) => `${t} ${count(f, t)}`).join(", ");
for (const f of files) console.log(`  ${f.name}: ${topics(f)}`);
const need = (what, cond, fail = 1) => {
  if (!cond) { console.log(`  ${fail === 1 ? "FAIL" : "too little"}: ${what}`); code = code || fail; }
};
const rec = byName["record.mcap"], maps = byName["maps.mcap"], killed = byName["killed.mcap"];
// The whole scene is ~260 ego motions, ~80 radar scans and as many maps.
if (rec) {
  need("record.mcap: fewer than 2 chunks", rec.chunkIndexes.length >= 2);
  need("record.mcap: fewer than 100 ego motions", count(rec, "rt/vehicle/ego_motion") >= 100, 3);
  need("record.mcap: fewer than 30 radar scans", count(rec, "rt/sensors/radar/scan") >= 30, 3);
  need("record.mcap: fewer than 30 maps", count(rec, "rt/pfs/map") >= 30, 3);
}
if (maps) need("maps.mcap: fewer than 20 maps", count(maps, "rt/pfs/map") >= 20, 3);
if (killed) {
  need("killed.mcap: not truncated", killed.truncated === true && killed.summary === false);
  const times = killed.messages.map((m) => BigInt(m.logTime));
  const span = Number(times.reduce((a, b) => (a > b ? a : b)) - times.reduce((a, b) => (a < b ? a : b))) / 1e9;
  need(`killed.mcap: its complete chunks span ${span.toFixed(2)} s, not 1.5 s or more`, span >= 1.5);
  need("killed.mcap: fewer than 50 ego motions", count(killed, "rt/vehicle/ego_motion") >= 50, 3);
}
process.exit(code);
EOF2

# One scene into OUT (record.mcap or killed.mcap): a pfs record, then pfs sim. record.mcap: the
# recorder is stopped with SIGINT after the scene and pfs replay --offline makes maps.mcap of it.
# killed.mcap: the recorder gets SIGKILL mid-scene, 3 s after the scene started (it has closed
# three chunks or so by then and holds an open one). Then mcap_sample_writer --describe and the
# content check above; retried when DDS lost the scene.
scene() {
  local out=$1 attempt rec sim status files
  for attempt in 1 2 3; do
    rm -f "$scratch/$out"
    "$pfs" record "$scratch/$out" "${dds[@]}" </dev/null >"$scratch/record.log" 2>&1 &
    rec=$!
    pids+=($rec)
    sleep 2  # the recorder and pfsd discover each other before the scene starts
    "$pfs" sim inner_city --duration 3 "${dds[@]}" --wait 10 </dev/null >"$scratch/sim.log" 2>&1 &
    sim=$!
    pids+=($sim)
    if [ "$out" = killed.mcap ]; then
      sleep 3
      kill -0 "$rec" 2>/dev/null || fail "pfs record exited before it was killed"
      kill -KILL "$rec"
      status=0
      wait "$rec" 2>/dev/null || status=$?
      [ "$status" -eq 137 ] || fail "the killed pfs record exited with $status, not 137 (SIGKILL)"
      wait "$sim" || fail "pfs sim failed"
      files=(--truncated "$scratch/killed.mcap")
    else
      wait "$sim" || fail "pfs sim failed"
      sleep 1  # the last maps reach the recorder
      kill -INT "$rec"
      status=0
      wait "$rec" || status=$?
      [ "$status" -eq 0 ] || fail "pfs record exited with $status on SIGINT"
      tail -1 "$scratch/record.log"
      "$pfs" replay --offline "$scratch/record.mcap" --out "$scratch/maps.mcap" </dev/null \
        >"$scratch/replay.log" 2>&1 || fail "pfs replay --offline failed"
      tr "\r" "\n" <"$scratch/replay.log" | grep -v -e "%" -e "^\s*$" || true
      files=("$scratch/record.mcap" "$scratch/maps.mcap")
    fi
    rm -rf "$scratch/one"
    mkdir "$scratch/one"
    "$writer" --describe "$scratch/one" "${files[@]}" || fail "mcap_sample_writer --describe failed"
    status=0
    node "$scratch/content.mjs" "$scratch/one/expected.json" || status=$?
    [ "$status" -eq 0 ] && return 0
    [ "$status" -eq 3 ] || fail "the recordings do not hold what they should"
    [ "$attempt" -lt 3 ] || fail "DDS lost most of the scene three times in a row"
    echo "attempt $attempt: the recorder missed most of the scene (DDS discovery), recording it again"
  done
}

"$pfsd" --config "$scratch/pfsd.yaml" >"$scratch/pfsd.log" 2>&1 &
pids+=($!)
scene record.mcap
scene killed.mcap

desc="$scratch/described"
mkdir "$desc"
"$writer" --describe "$desc" "$scratch/record.mcap" "$scratch/maps.mcap" \
  --truncated "$scratch/killed.mcap" || fail "mcap_sample_writer --describe failed"
node "$work/check_mcap.mjs" "$desc" || fail "@mcap/core does not read what pfsd's reader reads"

# The check of the check: one byte in the middle of record.mcap's first chunk flipped.
bad="$scratch/corrupted"
cp -r "$desc" "$bad"
node --input-type=module - "$bad" <<'EOF2'
import { readFileSync, writeFileSync } from "node:fs";
const dir = process.argv[2];
const rec = JSON.parse(readFileSync(`${dir}/expected.json`, "utf8")).files.find((f) => f.name === "record.mcap");
const ci = rec.chunkIndexes[0];
const at = Number(BigInt(ci.chunkStartOffset) + BigInt(ci.chunkLength) / 2n);
const bytes = readFileSync(`${dir}/record.mcap`);
bytes[at] ^= 0x10;
writeFileSync(`${dir}/record.mcap`, bytes);
console.log(`record.mcap: byte ${at} (in the chunk at ${ci.chunkStartOffset}) flipped`);
EOF2
if node "$work/check_mcap.mjs" "$bad" >"$scratch/corrupted.log" 2>&1; then
  cat "$scratch/corrupted.log"
  fail "check_mcap.mjs passes a recording with a flipped byte"
fi
grep -q "^FAIL record.mcap" "$scratch/corrupted.log" || {
  cat "$scratch/corrupted.log"
  fail "check_mcap.mjs failed on the flipped byte, but not on record.mcap"
}
grep "^FAIL" "$scratch/corrupted.log" | head -3 | sed 's/^/  as it should: /'
echo "PASS: @mcap/core reads pfs record's, pfs replay's and a killed recorder's files as pfsd does"
