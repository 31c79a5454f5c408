# pfsd for the Freiburg CARMEN laser logs (pfs convert carmen; docs/recording.md): one planar
# laser, mounted 4 cm behind the odometry origin (the log's robot_frontlaser_offset), no radar.
laser:
  enabled: true
  mounting:
    x_m: -0.04
# The robot (a Pioneer, about 0.5 m wide), not a car: the free space is eroded by its own half
# width, or the 2 m corridors of building 079 vanish under a car's 1.1 m.
extractor:
  vehicle_radius_m: 0.3
# A scan waits for the ego-motion sample that covers it instead of being placed with an
# extrapolated pose: over DDS that sample may arrive a moment after the scan, offline it never
# does, so extrapolation would make the two differ (one map at IoU 0.97 with 0.05 s).
ego_motion:
  max_extrapolation_s: 0
# and waits long enough that a busy machine never makes it miss the sample (a replay is not
# latency-critical; on a vehicle the default 0.05 s stays).
pipeline:
  max_ego_wait_s: 0.5
