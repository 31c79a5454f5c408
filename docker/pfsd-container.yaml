# pfsd's container profile: the configuration the image (docker/Dockerfile) runs with, installed
# there as /etc/pfsd/pfsd.yaml. Only what differs from the shipped defaults is here; every other
# key keeps its default (all keys with units and ranges: docs/configuration.md, or
# /usr/local/share/pfsd/pfsd.yaml in the image).
#
# Mount your own file over /etc/pfsd/pfsd.yaml, or override single keys with the entry point's
# PFSD_* variables (PFSD_VEHICLE_ID, PFSD_DOMAIN_ID, PFSD_V2V_DOMAIN_ID, ...; docker/entrypoint.sh).

service:
  vehicle_id: 1  # PFSD_VEHICLE_ID; unique per vehicle on the V2V network
  domain_id: 1  # PFSD_DOMAIN_ID; the in-vehicle domain, shared with this vehicle's sensors
  # UDP only: Fast DDS's shared-memory transport does not reach other containers unless they
  # share the IPC namespace, and a participant that offers it to a peer in another container
  # can pick it and never deliver.
  transport: udp
  log_level: info  # PFSD_LOG_LEVEL; logs go to stdout (docker logs)
  debug_grid: false  # PFSD_DEBUG_GRID; true publishes rt/pfs/grid for `pfs view` / rviz2

realtime:
  # Containers do not get real-time scheduling by default; to use it, run with
  # --ulimit rtprio=90 --ulimit memlock=-1 and set these (pfsd warns and runs normally otherwise).
  fifo_priority: 0
  lock_memory: false

v2v:
  enabled: true
  domain_id: 0  # PFSD_V2V_DOMAIN_ID; the same on every vehicle
  bandwidth_bytes_per_s: 10000  # PFSD_V2V_BANDWIDTH
  subscribe: true  # count the other vehicles' samples in Status
