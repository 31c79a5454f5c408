# The shipped matrix (docs/experiments.md): N in {2, 4, 8, 16} x loss in {0, 10, 20, 30, 40} %
# on every vehicle's link at a CAN-like 10 kB/s per vehicle, plus three runs: a 6 Mbit/s
# ITS-G5-like channel shared by 16 vehicles (the rate on the channel, none per vehicle), 16
# vehicles with Fast DDS's Discovery Server instead of SPDP multicast, and 4 vehicles with one
# driving out of range and back (the AoI timeline). 12 s measured after 6 s of warm-up a point:
# about 9 minutes in all on a 2-core machine.
#   scripts/experiment config/experiments/matrix.yaml
name: matrix
description: "N x loss at 10 kB/s per vehicle; 6 Mbit/s shared; discovery server; an outage"
duration_s: 12
warmup_s: 6
seed: 1
domains: {service: 0, v2v: 1}  # inside the experiment's own namespaces: no clash with the host
vehicles:
  count: 2
  scene: inner_city
link:
  loss_pct: 0
  delay_ms: 2
  jitter_ms: 1
  rate_bytes_per_s: 10000
  queue_bytes: 4000
matrix:
  axes:
    vehicles.count: [2, 4, 8, 16]
    link.loss_pct: [0, 10, 20, 30, 40]
  extra:
    - name: itsg5-6mbit-n16
      set: {vehicles.count: 16, link.rate_bytes_per_s: 0, channel.rate_bytes_per_s: 750000}
    - name: discovery-server-n16
      set: {vehicles.count: 16, discovery: server}  # the server (a road-side unit): no rate limit
    - name: discovery-server-n16-loss20
      set: {vehicles.count: 16, discovery: server, link.loss_pct: 20}
    - name: outage-n4
      set:
        vehicles.count: 4
        link.loss_pct: 10
        report.timeline_pair: [0, 1]
        schedule:
          - {at_s: 4, vehicle: 1, out_of_range: true}
          - {at_s: 8, vehicle: 1, out_of_range: false}
