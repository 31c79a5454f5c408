# pfsd for the comma2k19 highway minute (pfs convert comma2k19; docs/recording.md): the stock
# ACC radar reports tracked objects, at most 16, not a scan, so a beam without a track says
# nothing about free space.
radar_model:
  free_when_no_detection: false
