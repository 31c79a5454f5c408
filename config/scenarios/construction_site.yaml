# Fig. 4(b): a construction site. Delineator posts line both sides of an 11 m wide temporary
# carriageway; four small obstacles stand inside it with room to drive round each of them, so a
# PFS map shows them as primitives (two round, two rectangular), not as dents in the boundary.
# Two corner radars (150 deg, 60 m, at the front corners looking 45 deg out), as on the paper's
# test vehicle, watch the sides the narrow front beams only graze.
name: construction_site
description: "Construction site, delineator posts both sides, four small obstacles (radar 17 deg + corner radars)"
duration_s: 25
vehicle: {length_m: 4.6, width_m: 1.85, rear_overhang_m: 1.0}

ego:
  start: {x_m: 0, y_m: 0, yaw_deg: 0}
  initial_speed_mps: 12
  profile:
    - {duration_s: 25, speed_mps: 12}

sensors:
  radars:
    - name: front_long_range
      mounting: {x_m: 3.7, y_m: 0.0, z_m: 0.5}
      fov_azimuth_deg: 17
      range_max_m: 150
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

world:
  circle_rows:
    # Delineator posts (about 12 cm wide, 1 m tall, with reflectors) every 5 m.
    - {from: [10, 5.5], to: [360, 5.5], spacing_m: 5, radius_m: 0.06, height_m: 1.0, rcs_dbsm: 5}
    - {from: [10, -5.5], to: [360, -5.5], spacing_m: 5, radius_m: 0.06, height_m: 1.0, rcs_dbsm: 5}
  circles:
    - {center: [70, 3.0], radius_m: 0.4, height_m: 1.0, rcs_dbsm: 5}     # a barrel
    - {center: [120, -3.0], radius_m: 0.35, height_m: 0.8, rcs_dbsm: 0}  # a stack of cones
  boxes:
    - {center: [170, 3.0], length_m: 1.2, width_m: 0.8, height_m: 1.2, rcs_dbsm: 10}              # generator
    - {center: [220, -3.0], length_m: 2.0, width_m: 0.9, yaw_deg: 10, height_m: 1.0, rcs_dbsm: 10}  # barrier
  polylines:
    # Site fences 3 m beyond the posts.
    - {points: [[0, 8.5], [360, 8.5]], height_m: 2.0, thickness_m: 0.1, rcs_dbsm: 0}
    - {points: [[0, -8.5], [360, -8.5]], height_m: 2.0, thickness_m: 0.1, rcs_dbsm: 0}
