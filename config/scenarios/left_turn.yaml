# Fig. 4(e): a left turn at an urban crossroads (roads 7 m wide, pavements to 6 m from the
# centre lines). Buildings stand on three corners; the fourth (upper left) is a plaza behind a
# line of bollards 1.5 m apart: the sensors see across it while the car turns, but no car fits
# between the bollards, so that free space is unreachable and a PFS map must leave it out.
# Two corner radars (150 deg, 60 m, at the front corners looking 45 deg out), as on the paper's
# test vehicle, watch the sides the narrow front beams only graze.
name: left_turn
description: "Left turn at a crossroads, observed but unreachable plaza on the upper left (front + corner radars, stereo)"
duration_s: 20.6
vehicle: {length_m: 4.6, width_m: 1.85, rear_overhang_m: 1.0}

ego:
  start: {x_m: -152.25, y_m: -1.75, yaw_deg: 0}   # right lane, heading east
  initial_speed_mps: 10
  profile:
    - {duration_s: 12, speed_mps: 10}
    - {duration_s: 3, speed_mps: 6}                 # brake to 6 m/s; turn starts at x = -8.25
    - {duration_s: 2.617994, speed_mps: 6, yaw_rate_dps: 34.377468}  # 90 deg on a 10 m radius
    - {duration_s: 3, speed_mps: 8}                 # north, right lane x = +1.75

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
  polygons:
    - {points: [[-220, -6], [-6, -6], [-6, -120], [-220, -120]], height_m: 12, rcs_dbsm: 20}   # SW block
    - {points: [[6, -6], [120, -6], [120, -120], [6, -120]], height_m: 15, rcs_dbsm: 20}      # SE block
    - {points: [[6, 6], [6, 150], [60, 150], [60, 40], [120, 40], [120, 6]], height_m: 18, rcs_dbsm: 20}  # NE block
    - {points: [[-80, 45], [-35, 45], [-35, 150], [-80, 150]], height_m: 12, rcs_dbsm: 20}   # behind the plaza
  circle_rows:
    # Bollards around the plaza (NW corner): gaps of 1.3 m.
    - {from: [-220, 5.5], to: [-5.5, 5.5], spacing_m: 1.5, radius_m: 0.1, height_m: 1.0, rcs_dbsm: 0}
    - {from: [-5.5, 7.0], to: [-5.5, 150], spacing_m: 1.5, radius_m: 0.1, height_m: 1.0, rcs_dbsm: 0}
  circles:
    # Trees on the plaza.
    - {center: [-20, 20], radius_m: 0.4, height_m: 8, rcs_dbsm: 5}
    - {center: [-30, 28], radius_m: 0.4, height_m: 8, rcs_dbsm: 5}
    - {center: [-15, 35], radius_m: 0.4, height_m: 8, rcs_dbsm: 5}
  movers:
    # Oncoming car from the east that clears the crossroads before the turn.
    - {path: [[60, 1.75], [-200, 1.75]], speed_mps: 10, length_m: 4.5, width_m: 1.8}
