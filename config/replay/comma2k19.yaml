# pfsd for the comma2k19 highway minute (pfs convert comma2k19; docs/recording.md): the stock
# ACC radar reports tracked objects, at most 16, not a scan, so a beam without a track says
# nothing about free space.
radar_model:
  free_when_no_detection: false
# A scan waits for the ego-motion sample that covers it instead of being placed with an
# extrapolated pose, so a replay over DDS (where that sample may arrive a moment after the scan)
# makes the maps an offline replay makes.
ego_motion:
  max_extrapolation_s: 0
# and waits long enough that a busy machine never makes it miss the sample (a replay is not
# latency-critical; on a vehicle the default 0.05 s stays).
pipeline:
  max_ego_wait_s: 0.5
# The converter's radar (Comma2k19Options: the ACC radar behind the front bumper), under the
# converters' frame_id "radar": it replaces pfs sim's radars, which pfsd lists by default.
radar:
  sensors:
    - frame_id: radar
      mounting: {x_m: 3.6, y_m: 0.0, z_m: 0.5}
      fov_azimuth_rad: 0.6981317   # 40 deg
      fov_elevation_rad: 0.1745329  # 10 deg
      range_min_m: 0.5
      range_max_m: 250
