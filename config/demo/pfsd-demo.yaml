# pfsd for scripts/demo: the defaults, on a domain of its own, UDP on loopback, with the debug
# grid on so `pfs view` can draw the map over it.
service:
  domain_id: 77
  transport: loopback
  debug_grid: true
  debug_grid_period_s: 1.0
  qos_file: ../qos/pfsd_qos.xml
v2v:
  domain_id: 77
