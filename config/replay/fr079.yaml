# pfsd for the Freiburg CARMEN laser logs (pfs convert carmen; docs/recording.md): one planar
# laser, mounted 4 cm behind the odometry origin (the log's robot_frontlaser_offset), no radar.
laser:
  enabled: true
  mounting:
    x_m: -0.04
