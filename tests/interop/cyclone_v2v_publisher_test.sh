#!/usr/bin/env bash
# A second DDS implementation publishes V2V to pfsd (issue #18, defect 6): a Cyclone DDS peer
# configured as docs/topics.md says (bound to 127.0.0.1, multicast allowed) writes 50 samples on
# rt/pfs/v2v; pfsd must hear at least 45 of them (its log line at stop: "V2V heard: received N").
# Before pfsd's V2V reader announced a unicast locator, Cyclone matched it and got 0 of 50
# through. The same again with multicast off on the Cyclone side (unicast discovery peers).
#
#   cyclone_v2v_publisher_test.sh PFSD PUBLISHER SOURCE_DIR DOMAIN
#
# Loopback only, in-vehicle domain DOMAIN and V2V domain DOMAIN + 1; every process is stopped and
# the scratch directory removed on exit.
set -euo pipefail
pfsd=$1 pub=$2 src=$3 domain=$4
v2v_domain=$((domain + 1))
work=$(mktemp -d /tmp/pfsd-interop-v2v.XXXXXX)
pid=""
cleanup() {
  if [ -n "$pid" ]; then kill -TERM "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT

cat >"$work/pfsd.yaml" <<YAML
service:
  domain_id: $domain
  transport: loopback
  vehicle_id: 5
  qos_file: $src/config/qos/pfsd_qos.xml
v2v:
  domain_id: $v2v_domain
  subscribe: true
YAML
cat >"$work/docs.xml" <<'XML'
<CycloneDDS><Domain id="any"><General><Interfaces><NetworkInterface address="127.0.0.1" multicast="true"/></Interfaces><AllowMulticast>true</AllowMulticast></General></Domain></CycloneDDS>
XML
cat >"$work/unicast.xml" <<'XML'
<CycloneDDS><Domain id="any"><General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><Peers><Peer Address="127.0.0.1"/></Peers><ParticipantIndex>auto</ParticipantIndex></Discovery></Domain></CycloneDDS>
XML

status=0
for config in docs unicast; do
  "$pfsd" --config "$work/pfsd.yaml" >"$work/pfsd-$config.log" 2>&1 &
  pid=$!
  sleep 1
  CYCLONEDDS_URI="file://$work/$config.xml" "$pub" "$v2v_domain" 50 >"$work/pub-$config.log" 2>&1 || {
    echo "FAIL ($config): the Cyclone publisher did not run or matched no reader"
    cat "$work/pub-$config.log"; status=1; }
  kill -INT "$pid"; wait "$pid" || true
  pid=""
  heard=$(grep -o 'V2V heard: received [0-9]*' "$work/pfsd-$config.log" | grep -o '[0-9]*$' || echo 0)
  echo "Cyclone ($config configuration): pfsd received $heard of 50 V2V samples"
  if [ "${heard:-0}" -lt 45 ]; then
    echo "FAIL ($config): pfsd heard too few of Cyclone's V2V samples"
    tail -5 "$work/pfsd-$config.log"; status=1
  fi
done
[ "$status" -eq 0 ] && echo "PASS: pfsd hears V2V from Cyclone DDS, with multicast and without"
exit "$status"
