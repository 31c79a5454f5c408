# pfsd for the Freiburg campus CARMEN log with corrected poses (pfs convert carmen;
# docs/recording.md): outdoor, one planar laser whose pose in the corrected log is the robot's
# pose (mounting zero), no radar, a scan every 2 s (the log has no time: the converter gives it
# 0.5 Hz).
laser:
  enabled: true
# The robot (a Pioneer, about 0.5 m wide), not a car: the free space is eroded by its own half
# width, or the paths between the buildings close under a car's 1.1 m.
# Outdoors the laser's rays thin out with range: the curve is kept off the unknown cells between
# them, so the map does not claim free space the grid never saw (issue #19, docs/extraction.md).
extractor:
  vehicle_radius_m: 0.3
  keep_out_of_unknown: true
# A scan waits for the ego-motion sample that covers it (replays over DDS make the offline maps).
ego_motion:
  max_extrapolation_s: 0
# and waits long enough that a busy machine never makes it miss the sample (a replay is not
# latency-critical; on a vehicle the default 0.05 s stays).
pipeline:
  max_ego_wait_s: 0.5
