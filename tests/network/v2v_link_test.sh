#!/usr/bin/env bash
# Two vehicles on a V2V link, each in a network namespace of its own joined by a veth pair (the
# "radio"), and a packet analyser on the link. Vehicle A runs pfsd fed by `pfs sim` on its own
# loopback; vehicle B runs pfsd with no sensors, which only receives and counts A's V2V samples,
# plus `pfs echo rt/pfs/v2v`. A raw AF_PACKET capture on B's end of the link sees every frame
# that crosses it. Vehicle A also has a second interface, its in-vehicle network (a veth pair to a
# third namespace, with a capture of its own), and `v2v.interfaces` names the radio. The test
# asserts that B receives A's samples over the link and B's pfsd accepts them all (so none changed
# on the way), that each sample crosses it as one datagram with one DATA submessage and at most
# 300 bytes of UDP payload (it prints where the bytes go), that A's V2V domain never appears on
# its in-vehicle network, that A sends 10 +- 0.5 samples a second (v2v.max_rate_hz 10 from ~30
# maps a second), and that the whole V2V domain (samples, discovery) stays within 4.5 kB/s of the
# link once discovery is over (10 samples a second of at most 328 B of IP, discovery under 1 kB/s).
#
#   v2v_link_test.sh PFSD PFS SOURCE_DIR SERVICE_DOMAIN V2V_DOMAIN
#
# Needs root (namespaces, veth, raw sockets); exits 77 (ctest: skipped) without. Everything it
# makes (namespaces, veth, files) is removed on exit.
set -euo pipefail
pfsd=$1 pfs=$2 src=$3 domain=$4 v2v_domain=$5
if [ "$(id -u)" -ne 0 ] || ! ip netns add "pfs-probe-$$" 2>/dev/null; then
  echo "SKIP: needs root and network namespaces"
  exit 77
fi
ip netns del "pfs-probe-$$"

tag=$$
ns_a=pfs-v2v-a-$tag ns_b=pfs-v2v-b-$tag ns_c=pfs-v2v-c-$tag
work=$(mktemp -d /tmp/pfsd-v2v-link.XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  ip netns del "$ns_a" 2>/dev/null || true
  ip netns del "$ns_b" 2>/dev/null || true
  ip netns del "$ns_c" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

ip netns add "$ns_a"
ip netns add "$ns_b"
ip netns add "$ns_c"
ip link add va$tag netns "$ns_a" type veth peer name vb$tag netns "$ns_b"  # the radio
ip link add wa$tag netns "$ns_a" type veth peer name wc$tag netns "$ns_c"  # A's in-vehicle network
ip -n "$ns_a" addr add 10.77.0.1/24 dev va$tag
ip -n "$ns_b" addr add 10.77.0.2/24 dev vb$tag
ip -n "$ns_a" addr add 10.78.0.1/24 dev wa$tag
ip -n "$ns_c" addr add 10.78.0.2/24 dev wc$tag
for ns in "$ns_a" "$ns_b" "$ns_c"; do
  ip -n "$ns" link set lo up
done
ip -n "$ns_a" link set va$tag up
ip -n "$ns_b" link set vb$tag up
ip -n "$ns_a" link set wa$tag up
ip -n "$ns_c" link set wc$tag up

# Vehicle A: in-vehicle traffic (sim and pfsd's service participant) and V2V over UDP on every
# interface, so V2V goes over the link (the analyser counts the V2V domain's ports only).
# Vehicle B: the same, with no sensors.
for v in a b; do
  cat >"$work/pfsd-$v.yaml" <<EOF
service:
  domain_id: $domain
  transport: udp
  vehicle_id: $([ $v = a ] && echo 11 || echo 12)
  status_period_s: 0.5
  qos_file: $src/config/qos/pfsd_qos.xml
pipeline:
  check_future_stamps: false
v2v:
  domain_id: $v2v_domain
  max_rate_hz: 10
  interfaces: "$([ $v = a ] && echo va$tag)"
EOF
done

# The analysers start first so that they see discovery from the beginning: one on B's end of the
# radio, one on the far end of A's in-vehicle network.
cat >"$work/analyser.py" <<'EOF'
import json, socket, struct, sys, time, signal
ifname, out = sys.argv[1], sys.argv[2]
s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(0x0003))
s.bind((ifname, 0))
s.settimeout(0.2)
frames = []
stop = False
def handler(*_):
    global stop
    stop = True
signal.signal(signal.SIGTERM, handler)
t0 = time.time()
while not stop:
    try:
        pkt, addr = s.recvfrom(65535)
    except socket.timeout:
        continue
    if addr[2] == socket.PACKET_OUTGOING or len(pkt) < 42 or pkt[12:14] != b'\x08\x00':
        continue
    ip = pkt[14:]
    if ip[9] != 17:
        continue
    ihl = (ip[0] & 15) * 4
    ip_len = struct.unpack('>H', ip[2:4])[0]
    dport = struct.unpack('>H', ip[ihl + 2:ihl + 4])[0]
    data = ip[ihl + 8:ip_len]
    kind = 'other'
    subs = []
    if data[:4] == b'RTPS':
        p = 20
        kinds = set()
        while p + 4 <= len(data):
            sid, fl = data[p], data[p + 1]
            ln = struct.unpack('<H' if fl & 1 else '>H', data[p + 2:p + 4])[0]
            subs.append([sid, 4 + (ln if ln or sid in (0x01, 0x09) else len(data) - p - 4), fl])
            if sid == 0x15 and p + 16 <= len(data):
                wid = data[p + 4 + 8:p + 4 + 12]
                kinds.add('user' if (wid[3] & 0xC0) == 0 else 'data-%02x%02x' % (wid[2], wid[3]))
            elif sid in (0x06, 0x07, 0x08):
                kinds.add({6: 'acknack', 7: 'heartbeat', 8: 'gap'}[sid])
            if ln == 0 and sid not in (0x01, 0x09):  # PAD and INFO_TS may be empty
                break
            p += 4 + ln
        kind = 'user' if 'user' in kinds else '+'.join(sorted(kinds)) or 'rtps'
    # [time s, IP bytes, UDP port, kind, source, UDP payload bytes, [[submessage id, bytes, flags]]]
    frames.append([time.time() - t0, ip_len, dport, kind, socket.inet_ntoa(ip[12:16]), len(data),
                   subs])
json.dump(frames, open(out, 'w'))
EOF
ip netns exec "$ns_b" python3 "$work/analyser.py" "vb$tag" "$work/capture.json" &
pids+=($!)
ip netns exec "$ns_c" python3 "$work/analyser.py" "wc$tag" "$work/capture-in-vehicle.json" &
pids+=($!)
sleep 0.5

ip netns exec "$ns_a" "$pfsd" --config "$work/pfsd-a.yaml" >"$work/pfsd-a.log" 2>&1 &
pfsd_a=$!
pids+=($pfsd_a)
sleep 1
ip netns exec "$ns_b" "$pfsd" --config "$work/pfsd-b.yaml" >"$work/pfsd-b.log" 2>&1 &
pfsd_b=$!
pids+=($pfsd_b)
ip netns exec "$ns_b" "$pfs" echo rt/pfs/v2v --domain "$v2v_domain" --transport udp >"$work/v2v-b.jsonl" 2>/dev/null &
echo_pid=$!
pids+=($echo_pid)
# Let discovery settle over the link before samples flow: Fast DDS 2.9 now and then loses the
# endpoint exchange between two participants (an ACKNACK storm; the reader gets nothing) until
# the next participant announcement, 3 s later. pfsd's samples then reach a new vehicle from
# its first seconds on; this test measures the steady link.
sleep 4
ip netns exec "$ns_a" "$pfs" sim inner_city --duration 10 --domain "$domain" --transport udp --wait 10 \
  >"$work/sim.log" 2>&1 || { echo "pfs sim failed:"; cat "$work/sim.log"; exit 1; }
sleep 1
kill -INT "$echo_pid" 2>/dev/null || true
kill -TERM "${pids[0]}" "${pids[1]}"  # the analysers write their captures
wait "${pids[0]}" || true
wait "${pids[1]}" || true
kill -TERM "$pfsd_a" "$pfsd_b" 2>/dev/null || true
wait "$pfsd_a" 2>/dev/null || true
wait "$pfsd_b" 2>/dev/null || true

if python3 - "$work/capture.json" "$work/v2v-b.jsonl" "$work/pfsd-a.log" "$v2v_domain" \
  "$work/capture-in-vehicle.json" "$work/pfsd-b.log" <<'EOF'
import json, sys
frames = json.load(open(sys.argv[1]))
in_vehicle = json.load(open(sys.argv[5]))
v2v = [json.loads(l) for l in open(sys.argv[2]) if l.strip()]
from_a = [m for m in v2v if m.get("vehicle_id") == 11]
dom = int(sys.argv[4])
lo, hi = 7400 + 250 * dom, 7400 + 250 * (dom + 1)
link = [f for f in frames if lo <= f[2] < hi]
user = [f for f in link if f[3] == 'user']
dur = (link[-1][0] - link[0][0]) if len(link) > 1 else 0.0
sent = None
for line in open(sys.argv[3]):
    if "V2V samples" in line:
        sent = int(line.split("maps, ")[1].split(" V2V")[0])
print(f"link: {len(link)} V2V-domain datagrams in {dur:.1f} s, {sum(f[1] for f in link) / max(dur, 1e-9):.0f} B/s of IP; "
      f"{len(user)} carried samples (largest {max((f[1] for f in user), default=0)} B of IP), "
      f"{sum(f[1] for f in link if f[3] != 'user') / max(dur, 1e-9):.0f} B/s discovery")
print(f"vehicle A sent {sent} V2V samples; vehicle B's pfs echo got {len(from_a)} of them over the link")
# Vehicle B's pfsd decodes what it hears (CRC included): a sample whose bytes changed on the way
# (a transport writing into it) is rejected.
heard, heard_line = None, ""
for line in open(sys.argv[6]):
    if "V2V heard: received" in line:
        heard_line = line.split("V2V heard: ")[1].strip()
        heard = [int(w.strip(",")) for w in heard_line.split()[:6] if w.strip(",").isdigit()]
print(f"vehicle B's pfsd heard: {heard_line}")
kinds = {}
for f in link:
    k = kinds.setdefault(f[3], [0, 0])
    k[0] += 1
    k[1] += f[1]
print("by kind (datagrams, bytes of IP):", ", ".join(f"{k} {n} / {b}" for k, (n, b) in sorted(kinds.items())))
ok = True
if sent is None or sent < 30:
    print("FAIL: vehicle A did not report its V2V samples"); ok = False
elif len(from_a) < 0.9 * sent:
    print("FAIL: fewer than 90 % of A's samples reached B"); ok = False
if heard is None or len(heard) != 3 or heard[2] != 0 or heard[1] < 0.9 * (sent or 0):
    print("FAIL: vehicle B's pfsd did not accept 90 % of A's samples or rejected some"); ok = False
if len(user) > 1.05 * (sent or 0) + 2:
    print("FAIL: more sample datagrams on the link than samples: not one multicast datagram each"); ok = False
# Where a sample datagram's bytes go (UDP payload): the RTPS header, then each submessage.
names = {0x01: 'PAD', 0x07: 'HEARTBEAT', 0x09: 'INFO_TS', 0x0e: 'INFO_DST', 0x15: 'DATA',
         0x80: 'Fast DDS statistics 0x80'}
def layout(f):
    return " + ".join(["RTPS header 20"] + [f"{names.get(i, hex(i))} {n}" for i, n, _ in f[6]])
if user:
    sizes = sorted(f[5] for f in user)
    largest = max(user, key=lambda f: f[5])
    print(f"sample datagrams: {sizes[0]}-{sizes[-1]} B of UDP payload (median {sizes[len(sizes) // 2]}); "
          f"largest {largest[5]} B = {layout(largest)}")
    shapes = {}
    for f in user:
        key = " + ".join(names.get(i, hex(i)) for i, _, _ in f[6])
        shapes[key] = shapes.get(key, 0) + 1
    print("sample datagram layouts:", "; ".join(f"{n} x {k}" for k, n in sorted(shapes.items())))
    # The serialized sample (encapsulation + CDR) is the DATA submessage less its 24-byte header
    # when no inline QoS (flag Q, 0x02: a key hash, say) is sent.
    inline_qos = sum(1 for f in user for i, _, fl in f[6] if i == 0x15 and fl & 0x02)
    serialized = sorted(n - 24 for f in user for i, n, fl in f[6] if i == 0x15)
    print(f"serialized samples {serialized[0]}-{serialized[-1]} B; {inline_qos} DATA with inline QoS")
# At most 300 bytes of UDP payload per V2V sample datagram, and each carries one sample (one DATA
# submessage). Discovery's announcements are larger (docs/topics.md) and are not samples.
over = [f for f in user if f[5] > 300]
if over:
    print(f"FAIL: {len(over)} sample datagrams above 300 B of UDP payload, e.g. {over[0][5]} B: "
          f"{layout(over[0])}"); ok = False
if any(sum(1 for i, _, _ in f[6] if i == 0x15) != 1 for f in user):
    print("FAIL: a sample datagram with more than one DATA submessage"); ok = False
# v2v.interfaces: A's V2V domain stays off its in-vehicle network.
leaked = [f for f in in_vehicle if lo <= f[2] < hi and f[4] == "10.78.0.1"]
print(f"A's in-vehicle network: {len(leaked)} V2V-domain datagrams from A "
      f"({sum(1 for f in leaked if f[3] == 'user')} samples)")
if leaked:
    print("FAIL: A's V2V domain went out on its in-vehicle interface too"); ok = False
# The rate rule: 10 samples a second from faster maps, within 5 % (on the wire, first to last).
if len(user) > 10:
    wire_rate = (len(user) - 1) / max(user[-1][0] - user[0][0], 1e-9)
    print(f"A's samples on the radio: {wire_rate:.2f} a second")
    if abs(wire_rate - 10.0) > 0.5:
        print("FAIL: the V2V rate is not 10 +- 0.5 samples a second"); ok = False
# Steady state: from 2 s after the first sample (discovery of three participants starting up is
# over) to the last one.
if user:
    t0, t1 = user[0][0] + 2.0, user[-1][0]
    steady = [f for f in link if t0 <= f[0] <= t1]
    rate = sum(f[1] for f in steady) / max(t1 - t0, 1e-9)
    disc = sum(f[1] for f in steady if f[3] != 'user') / max(t1 - t0, 1e-9)
    print(f"steady state: {rate:.0f} B/s of IP on the link, {disc:.0f} B/s of it discovery")
    # 10 samples a second of at most 328 B of IP, plus discovery under 1 kB/s: within the
    # paper's 5.1 kB/s.
    if rate > 4500 or disc > 1000:
        print("FAIL: the V2V domain used more than 4.5 kB/s of the link (or discovery more than "
              "1 kB/s) in steady state"); ok = False
sys.exit(0 if ok else 1)
EOF
then :; else
  for f in pfsd-a.log pfsd-b.log sim.log; do echo "--- $f"; tail -5 "$work/$f"; done
  exit 1
fi
echo "PASS: V2V samples cross the link as one small datagram each"
