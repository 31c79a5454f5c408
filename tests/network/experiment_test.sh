#!/usr/bin/env bash
# The CI experiment (config/experiments/ci.yaml) run by scripts/experiment: three vehicles, each
# in a network namespace of its own with pfsd and `pfs sim`, on 10 kB/s links through the
# experiment's radio channel; 5 s at 0 % loss, then 12 s at 20 % loss on every link. Asserts:
#   - the delivery ratio of the lossy phase (all pairs) is within 5 points of 1 - 0.20, both on
#     the links and as samples the receivers' pfsd accepted (their Status),
#   - the age of information's p99 in the clean phase is at most 3 sample periods (300 ms),
#   - every vehicle discovered every other, each sender's samples came up its link at ~10 a
#     second, and each pfsd heard (accepted) what the channel delivered to its link,
#   - every namespace the run made is gone afterwards, with its veths and qdiscs (they live
#     only inside those namespaces), and the host's own qdiscs and links are as before,
#   - and a second run interrupted with SIGINT (Ctrl-C) exits 130 and leaves nothing behind.
#
#   experiment_test.sh PFSD PFS SOURCE_DIR SERVICE_DOMAIN V2V_DOMAIN
#
# Needs root and network namespaces; exits 77 (ctest: skipped) without.
set -euo pipefail
pfsd=$1 pfs=$2 src=$3 domain=$4 v2v_domain=$5
if [ "$(id -u)" -ne 0 ] || ! ip netns add "pfsx-probe-$$" 2>/dev/null; then
  echo "SKIP: needs root and network namespaces"
  exit 77
fi
ip netns del "pfsx-probe-$$"
tag=t$$
work=$(mktemp -d /tmp/pfs-experiment-test.XXXXXX)
cleanup() {
  # The runner removes what it made; this is for a runner killed before it could.
  for ns in $(ip netns list | awk '{print $1}' | grep "^pfsx-$tag" || true); do ip netns del "$ns" || true; done
  rm -rf "$work"
}
trap cleanup EXIT
links_before=$(ip -o link show | awk -F': ' '{print $2}' | sort)
qdiscs_before=$(tc qdisc show | sort)
sed -e "s/service: 226, v2v: 227/service: $domain, v2v: $v2v_domain/" "$src/config/experiments/ci.yaml" >"$work/ci.yaml"
rc=0
"$src/scripts/experiment" "$work/ci.yaml" --pfsd "$pfsd" --pfs "$pfs" --out "$work/out" --tag "$tag" || rc=$?
if [ "$rc" -eq 77 ]; then exit 77; fi
if [ "$rc" -ne 0 ]; then
  echo "FAIL: scripts/experiment exited $rc"
  for f in "$work"/out/*.log; do echo "--- $f"; tail -5 "$f"; done
  exit 1
fi
cat "$work/out/report.md"
ok=0
left=$(ip netns list | awk '{print $1}' | grep "^pfsx-$tag" || true)
if [ -n "$left" ]; then echo "FAIL: namespaces left behind: $left"; ok=1; fi
if [ "$(ip -o link show | awk -F': ' '{print $2}' | sort)" != "$links_before" ]; then
  echo "FAIL: the host's links changed"; ok=1
fi
if [ "$(tc qdisc show | sort)" != "$qdiscs_before" ]; then echo "FAIL: the host's qdiscs changed"; ok=1; fi
python3 - "$work/out/summary.json" "$work/out/vehicles.csv" <<'PY' || ok=1
import csv, json, sys
s = json.load(open(sys.argv[1]))
veh = list(csv.DictReader(open(sys.argv[2])))
ok = True
lossy, clean = s['windows']['lossy'], s['windows']['clean']
print(f"lossy phase: delivery ratio {lossy['delivery_ratio']:.3f} of {lossy['sent']} sample-receptions (expected 0.80 +- 0.05)")
if not abs(lossy['delivery_ratio'] - 0.80) <= 0.05:
    print('FAIL: delivery ratio at 20 % loss is not within 5 points of 0.80'); ok = False
# What the receivers' pfsd accepted (their Status) against what the senders published.
print(f"lossy phase: accepted by the receivers' pfsd {lossy['app_delivery_ratio']:.3f} of what the others published")
if not abs(lossy['app_delivery_ratio'] - 0.80) <= 0.05:
    print('FAIL: the samples pfsd accepted at 20 % loss are not within 5 points of 0.80'); ok = False
print(f"clean phase: delivery ratio {clean['delivery_ratio']:.3f}, AoI mean {clean['aoi_mean_ms']:.0f} ms, p99 {clean['aoi_p99_ms']:.0f} ms (at most 300)")
if not clean['aoi_p99_ms'] <= 300:
    print('FAIL: AoI p99 at 0 % loss above 3 sample periods'); ok = False
if s['full_discovery_s'] is None:
    print(f"FAIL: discovery incomplete: {s['discovered_pairs']} of {s['expected_pairs']} pairs"); ok = False
else:
    print(f"full discovery after {s['full_discovery_s']:.2f} s")
dur = s['windows']['all']['duration_s']
for v in veh:
    sent = int(v['samples_sent'])
    print(f"vehicle {v['vehicle']}: {sent} samples up its link, channel delivered {v['samples_delivered_whole_run']} to it, its pfsd heard {v['pfsd_heard']}")
    if v['sends'] == '1' and abs(sent / dur - 10) > 1:
        print(f"FAIL: vehicle {v['vehicle']} sent {sent / dur:.1f} samples a second, not 10"); ok = False
    if not v['pfsd_heard'] or int(v['pfsd_heard']) < 0.9 * int(v['samples_delivered_whole_run']):
        print(f"FAIL: vehicle {v['vehicle']}'s pfsd heard fewer than 90 % of the samples its link delivered"); ok = False
# The link's bytes as the channel counted them against the veth counters of the same ports.
print(f"channel's byte count against the veth counters: at most {100 * s['veth_vs_channel_max_diff']:.1f} % apart")
if not s['veth_vs_channel_max_diff'] <= 0.05:
    print('FAIL: the channel\'s byte count and the veth counters differ by more than 5 %'); ok = False
if s['leftover_namespaces']:
    print(f"FAIL: the runner reports namespaces it could not remove: {s['leftover_namespaces']}"); ok = False
sys.exit(0 if ok else 1)
PY
if [ $ok -ne 0 ]; then
  for f in "$work"/out/pfsd-v*.log; do echo "--- $f"; tail -4 "$f"; done
  exit 1
fi
# Ctrl-C: a second run, interrupted (SIGINT) once its links and first pfsd are up, exits 130 and leaves no
# namespace and no process behind.
"$src/scripts/experiment" "$work/ci.yaml" --pfsd "$pfsd" --pfs "$pfs" --out "$work/int" --tag "${tag}i" \
  >"$work/int.log" 2>&1 &
runner=$!
for _ in $(seq 150); do
  [ -e "$work/int/pfsd-v0.log" ] && break
  sleep 0.1
done
sleep 0.5
during=$(ip netns list | grep -c "^pfsx-${tag}i" || true)
kill -INT "$runner"
rc=0
wait "$runner" || rc=$?
left=$(ip netns list | awk '{print $1}' | grep "^pfsx-${tag}i" || true)
procs=$(pgrep -f "$work/int/" || true)
echo "interrupted run: $during namespaces while running, exit status $rc, left: '${left}' '${procs}'"
if [ "$during" -lt 4 ]; then echo "FAIL: the interrupted run had not made its namespaces"; exit 1; fi
if [ "$rc" -ne 130 ]; then echo "FAIL: the interrupted run exited $rc, not 130"; cat "$work/int.log"; exit 1; fi
if [ -n "$left" ] || [ -n "$procs" ]; then echo "FAIL: Ctrl-C left namespaces or processes behind"; exit 1; fi
if [ "$(tc qdisc show | sort)" != "$qdiscs_before" ]; then echo "FAIL: the host's qdiscs changed"; exit 1; fi
echo "PASS: three vehicles through the experiment's radio, measured, and nothing left behind"
