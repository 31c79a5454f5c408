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
