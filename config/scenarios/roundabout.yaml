# Fig. 4(f): a roundabout driven all the way round. The ring is 12 m in radius at the lane centre,
# inside a 16 m outer edge (a hedge) and round a 7 m island; four arms 11 m wide. The car enters
# from the south arm with a 10 m right-hand entry curve, drives 385 deg counter-clockwise and
# leaves by the east arm. Another car circulates ahead of it.
# Two corner radars (150 deg, 60 m, at the front corners looking 45 deg out), as on the paper's
# test vehicle, watch the sides the narrow front beams only graze.
name: roundabout
description: "Roundabout, entered from the south, driven all the way round, left to the east (front + corner radars, stereo)"
duration_s: 23.3
vehicle: {length_m: 4.6, width_m: 1.85, rear_overhang_m: 1.0}

ego:
  start: {x_m: 1.75, y_m: -56.5994, yaw_deg: 90}   # right lane of the south arm, heading north
  initial_speed_mps: 8
  profile:
    - {duration_s: 3, speed_mps: 8}
    - {duration_s: 2, speed_mps: 6}
    - {duration_s: 1.678940, speed_mps: 6, yaw_rate_dps: -34.377468}  # entry: 57.7 deg right
    - {duration_s: 13.454235, speed_mps: 6, yaw_rate_dps: 28.647890}  # 385.4 deg round the ring
    - {duration_s: 1.678940, speed_mps: 6, yaw_rate_dps: -34.377468}  # exit: 57.7 deg right
    - {duration_s: 1.5, speed_mps: 6}                          # just out: the ring is still in view

sensors:
  radars:
    - name: front_far
      mounting: {x_m: 3.7, y_m: 0.0, z_m: 0.5}
      fov_azimuth_deg: 17
      range_max_m: 150
      period_s: 0.065
    - name: front_near
      mounting: {x_m: 3.7, y_m: 0.0, z_m: 0.5}
      fov_azimuth_deg: 56
      range_max_m: 60
      ray_spacing_deg: 0.5
      azimuth_sigma_deg: 0.3
      clutter_per_scan: 2
      period_s: 0.065
      phase_s: 0.0325
    - name: front_left_corner
      mounting: {x_m: 3.6, y_m: 0.8, z_m: 0.5, yaw_deg: 45}
      fov_azimuth_deg: 150
      range_max_m: 60
      ray_spacing_deg: 0.5
      azimuth_sigma_deg: 0.5
      period_s: 0.065
      phase_s: 0.016
    - name: front_right_corner
      mounting: {x_m: 3.6, y_m: -0.8, z_m: 0.5, yaw_deg: -45}
      fov_azimuth_deg: 150
      range_max_m: 60
      ray_spacing_deg: 0.5
      azimuth_sigma_deg: 0.5
      period_s: 0.065
      phase_s: 0.048
  stereo:
    - name: windscreen
      mounting: {x_m: 1.6, y_m: 0.15, z_m: 1.3, pitch_deg: 3}
      width_px: 320
      height_px: 240
      fx_px: 350
      baseline_m: 0.3
      disparity_sigma_px: 0.3
      invalid_probability: 0.08
      max_range_m: 40
      period_s: 0.05

world:
  circles:
    - {center: [0, 0], radius_m: 7, height_m: 1.0, rcs_dbsm: 10}    # the planted island
  polylines:
    # Outer edge (a 1.6 m hedge, taller than the camera) between the arms; each arm opening spans +-20.1 deg.
    - {arc: {center: [0, 0], radius_m: 16, start_deg: 20.1, end_deg: 69.9, step_deg: 2}, height_m: 1.6, thickness_m: 0.5, rcs_dbsm: 5}
    - {arc: {center: [0, 0], radius_m: 16, start_deg: 110.1, end_deg: 159.9, step_deg: 2}, height_m: 1.6, thickness_m: 0.5, rcs_dbsm: 5}
    - {arc: {center: [0, 0], radius_m: 16, start_deg: 200.1, end_deg: 249.9, step_deg: 2}, height_m: 1.6, thickness_m: 0.5, rcs_dbsm: 5}
    - {arc: {center: [0, 0], radius_m: 16, start_deg: 290.1, end_deg: 339.9, step_deg: 2}, height_m: 1.6, thickness_m: 0.5, rcs_dbsm: 5}
    # The arms' edges, 5.5 m either side of their centre lines.
    - {points: [[5.5, -15.02], [5.5, -200]], height_m: 1.6, thickness_m: 0.5, rcs_dbsm: 5}
    - {points: [[-5.5, -15.02], [-5.5, -200]], height_m: 1.6, thickness_m: 0.5, rcs_dbsm: 5}
    - {points: [[15.02, 5.5], [200, 5.5]], height_m: 1.6, thickness_m: 0.5, rcs_dbsm: 5}
    - {points: [[15.02, -5.5], [200, -5.5]], height_m: 1.6, thickness_m: 0.5, rcs_dbsm: 5}
    - {points: [[5.5, 15.02], [5.5, 200]], height_m: 1.6, thickness_m: 0.5, rcs_dbsm: 5}
    - {points: [[-5.5, 15.02], [-5.5, 200]], height_m: 1.6, thickness_m: 0.5, rcs_dbsm: 5}
    - {points: [[-15.02, 5.5], [-200, 5.5]], height_m: 1.6, thickness_m: 0.5, rcs_dbsm: 5}
    - {points: [[-15.02, -5.5], [-200, -5.5]], height_m: 1.6, thickness_m: 0.5, rcs_dbsm: 5}
  polygons:
    # Houses behind the hedges in the four quadrants.
    - {points: [[22, 22], [60, 22], [60, 60], [22, 60]], height_m: 10, rcs_dbsm: 20}
    - {points: [[-22, 22], [-60, 22], [-60, 60], [-22, 60]], height_m: 10, rcs_dbsm: 20}
    - {points: [[-22, -22], [-60, -22], [-60, -60], [-22, -60]], height_m: 10, rcs_dbsm: 20}
    - {points: [[22, -22], [60, -22], [60, -60], [22, -60]], height_m: 10, rcs_dbsm: 20}
  movers:
    # A car on the ring, 120 deg ahead of the ego when it enters, at the same speed.
    - {path: [[12.000, 0.000], [11.954, 1.046], [11.818, 2.084], [11.591, 3.106], [11.276, 4.104], [10.876, 5.071], [10.392, 6.000], [9.830, 6.883], [9.193, 7.713], [8.485, 8.485], [7.713, 9.193], [6.883, 9.830], [6.000, 10.392], [5.071, 10.876], [4.104, 11.276], [3.106, 11.591], [2.084, 11.818], [1.046, 11.954], [0.000, 12.000], [-1.046, 11.954], [-2.084, 11.818], [-3.106, 11.591], [-4.104, 11.276], [-5.071, 10.876], [-6.000, 10.392], [-6.883, 9.830], [-7.713, 9.193], [-8.485, 8.485], [-9.193, 7.713], [-9.830, 6.883], [-10.392, 6.000], [-10.876, 5.071], [-11.276, 4.104], [-11.591, 3.106], [-11.818, 2.084], [-11.954, 1.046], [-12.000, 0.000], [-11.954, -1.046], [-11.818, -2.084], [-11.591, -3.106], [-11.276, -4.104], [-10.876, -5.071], [-10.392, -6.000], [-9.830, -6.883], [-9.193, -7.713], [-8.485, -8.485], [-7.713, -9.193], [-6.883, -9.830], [-6.000, -10.392], [-5.071, -10.876], [-4.104, -11.276], [-3.106, -11.591], [-2.084, -11.818], [-1.046, -11.954], [-0.000, -12.000], [1.046, -11.954], [2.084, -11.818], [3.106, -11.591], [4.104, -11.276], [5.071, -10.876], [6.000, -10.392], [6.883, -9.830], [7.713, -9.193], [8.485, -8.485], [9.193, -7.713], [9.830, -6.883], [10.392, -6.000], [10.876, -5.071], [11.276, -4.104], [11.591, -3.106], [11.818, -2.084], [11.954, -1.046]], loop: true, speed_mps: 6, start_offset_m: 48.35, length_m: 4.5, width_m: 1.8}
