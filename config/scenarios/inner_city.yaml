# Fig. 4(c): an inner-city street. House fronts 9 m either side of the centre line, set back in
# places, a side street on the left; cars parked on both sides with gaps; trees and lamp posts
# on the pavements; oncoming traffic. The long-range radar alternates with a 56 deg near-range
# mode, like the paper's automotive radar.
name: inner_city
description: "Inner-city street, parked cars and house fronts (radar far + near mode)"
duration_s: 30
vehicle: {length_m: 4.6, width_m: 1.85, rear_overhang_m: 1.0}

ego:
  start: {x_m: 0, y_m: -1.75, yaw_deg: 0}   # right lane; parking strips at |y| = 3.5..5.5
  initial_speed_mps: 8
  profile:
    - {duration_s: 30, speed_mps: 8}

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

world:
  polylines:
    # Right side: continuous terrace with a recessed entrance and a driveway gap at x = 150..156.
    - {points: [[-30, -9], [60, -9], [60, -10.5], [75, -10.5], [75, -9], [150, -9]], height_m: 12, thickness_m: 0.4, rcs_dbsm: 20}
    - {points: [[156, -9], [320, -9]], height_m: 12, thickness_m: 0.4, rcs_dbsm: 20}
    # Left side: house fronts up to a side street at x = 110..122, then a setback block.
    - {points: [[-30, 9], [110, 9], [110, 40]], height_m: 15, thickness_m: 0.4, rcs_dbsm: 20}
    - {points: [[122, 40], [122, 9], [200, 9], [200, 10], [260, 10], [260, 9], [320, 9]], height_m: 15, thickness_m: 0.4, rcs_dbsm: 20}
  box_rows:
    # Parked cars (4.5 x 1.8 m) nose to tail, with gaps between the rows.
    - {from: [12, -4.5], to: [54, -4.5], spacing_m: 6, length_m: 4.5, width_m: 1.8, height_m: 1.5}
    - {from: [80, -4.5], to: [140, -4.5], spacing_m: 6.5, length_m: 4.5, width_m: 1.8, height_m: 1.5}
    - {from: [170, -4.5], to: [250, -4.5], spacing_m: 6, length_m: 4.5, width_m: 1.8, height_m: 1.5}
    - {from: [5, 4.5], to: [100, 4.5], spacing_m: 7, length_m: 4.5, width_m: 1.8, height_m: 1.5}
    - {from: [135, 4.5], to: [240, 4.5], spacing_m: 6.5, length_m: 4.5, width_m: 1.8, height_m: 1.5}
  boxes:
    - {center: [160, -4.6], length_m: 7.5, width_m: 2.3, yaw_deg: 2, height_m: 3.0, rcs_dbsm: 15}  # delivery van
  circle_rows:
    # Street trees and lamp posts on the pavements.
    - {from: [0, -7], to: [300, -7], spacing_m: 18, radius_m: 0.25, height_m: 8, rcs_dbsm: 3}
    - {from: [9, 7], to: [99, 7], spacing_m: 18, radius_m: 0.25, height_m: 8, rcs_dbsm: 3}
    - {from: [135, 7], to: [315, 7], spacing_m: 18, radius_m: 0.25, height_m: 8, rcs_dbsm: 3}
    - {from: [4, 6.2], to: [300, 6.2], spacing_m: 30, radius_m: 0.1, height_m: 5, rcs_dbsm: 5}
  movers:
    - {path: [[260, 1.75], [-50, 1.75]], speed_mps: 9, length_m: 4.5, width_m: 1.8}
    - {path: [[116, 45], [116, 1.75], [-50, 1.75]], speed_mps: 6, start_time_s: 6, length_m: 4.2, width_m: 1.8}
    - {path: [[330, 1.75], [-50, 1.75]], speed_mps: 8, start_time_s: 10, length_m: 10, width_m: 2.5, height_m: 3.2, rcs_dbsm: 20}
