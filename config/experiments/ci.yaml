# The CI experiment (tests/network/experiment_test.sh): three vehicles on 10 kB/s links, a clean
# phase (0 % loss: age of information) and a lossy one (20 % loss on every link: delivery ratio).
name: ci
description: "N = 3, 5 s at 0 % loss then 12 s at 20 % loss, 10 kB/s per vehicle"
duration_s: 17
warmup_s: 2
warmup_until_heard_s: 30  # a sanitizer build in a loaded CI starts slowly: measure once all hear
domains: {service: 226, v2v: 227}
vehicles:
  count: 3
  scene: inner_city
link:
  loss_pct: 0
  delay_ms: 2
  jitter_ms: 1
  rate_bytes_per_s: 10000
  queue_bytes: 4000
phases:
  - {name: clean, duration_s: 5, loss_pct: 0}
  - {name: lossy, duration_s: 12, loss_pct: 20}
