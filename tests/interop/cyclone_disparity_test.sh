#!/usr/bin/env bash
# A Cyclone DDS stereo camera publishes 100 full-size (1241 x 376) disparity images at 10 Hz over
# UDP on loopback (issue #24). With the socket buffers pfsd sizes from limits.max_image_pixels at
# least 99 of them must reach it (its log line at stop: "inputs received: ... stereo N") and
# Status must not call the camera low; with a receive buffer of the operating system's default
# size (service.socket_buffer_bytes 106496: Linux doubles a request, to Debian's 212 992) images
# are lost whole, and pfsd must say the camera is degraded ("stereo arrives at ... Hz").
#
#   cyclone_disparity_test.sh PFSD PUBLISHER SOURCE_DIR DOMAIN
#
# Loopback only, domain DOMAIN; every process is stopped and the scratch directory removed on exit.
set -euo pipefail
pfsd=$1 pub=$2 src=$3 domain=$4
images=100
work=$(mktemp -d /tmp/pfsd-interop-disparity.XXXXXX)
pid=""
cleanup() {
  if [ -n "$pid" ]; then kill -TERM "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT

write_config() {  # $1 = file, $2 = extra service lines
  cat >"$1" <<YAML
service:
  domain_id: $domain
  transport: loopback
  qos_file: $src/config/qos/pfsd_qos.xml
  status_period_s: 0.5
$2
v2v:
  enabled: false
pipeline:
  radar_required: false
  stereo_required: true
  stereo_expected_rate_hz: 10
  rate_window_s: 2
limits:
  max_image_pixels: $((1241 * 376))
YAML
}
write_config "$work/sized.yaml" ""
write_config "$work/small.yaml" "  socket_buffer_bytes: 106496"
cat >"$work/cyclone.xml" <<'XML'
<CycloneDDS><Domain id="any"><General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><Peers><Peer Address="127.0.0.1"/></Peers><ParticipantIndex>auto</ParticipantIndex></Discovery></Domain></CycloneDDS>
XML

run() {  # $1 = configuration name; leaves pfsd's log in $work/pfsd-$1.log
  "$pfsd" --config "$work/$1.yaml" >"$work/pfsd-$1.log" 2>&1 &
  pid=$!
  sleep 1
  CYCLONEDDS_URI="file://$work/cyclone.xml" "$pub" "$domain" "$images" 1241 376 10 \
    >"$work/pub-$1.log" 2>&1 || {
    echo "FAIL ($1): the Cyclone publisher did not run or matched no reader"
    cat "$work/pub-$1.log"; kill -INT "$pid"; wait "$pid" || true; pid=""; return 1; }
  kill -INT "$pid"; wait "$pid" || true
  pid=""
  received=$(grep -o 'inputs received: .*' "$work/pfsd-$1.log" | grep -o 'stereo [0-9]*' |
             grep -o '[0-9]*$' || echo 0)
  echo "Cyclone publisher ($1 buffers): pfsd received $received of $images images"
}

status=0
run sized || status=1
if [ "${received:-0}" -lt $((images * 99 / 100)) ]; then
  echo "FAIL (sized): fewer than 99 % of the images arrived"; tail -20 "$work/pfsd-sized.log"; status=1
fi
if grep -q 'stereo arrives at' "$work/pfsd-sized.log"; then
  echo "FAIL (sized): pfsd called the camera low although its images arrived"
  grep 'stereo arrives at' "$work/pfsd-sized.log"; status=1
fi
grep -q 'socket receive buffer: pfsd asks' "$work/pfsd-sized.log" &&
  echo "note: this host caps the receive buffer below pfsd's request (its warning is above)"

run small || status=1
if [ "${received:-0}" -ge "$images" ]; then
  echo "note (small): every image arrived through a default-sized buffer; the loss check is moot"
elif ! grep -q 'stereo arrives at .* degraded' "$work/pfsd-small.log"; then
  echo "FAIL (small): $((images - received)) images were lost and pfsd did not say degraded"
  tail -20 "$work/pfsd-small.log"; status=1
else
  grep 'stereo arrives at' "$work/pfsd-small.log" | head -1
fi
[ "$status" -eq 0 ] && echo "PASS: full-size images from Cyclone DDS arrive; losses show as degraded"
exit "$status"
