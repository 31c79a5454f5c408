# Fig. 4(a): a country road with a guardrail on the left and a turn-off to the left. The long-range
# radar's 17 deg opening never sees the right-hand side near the car: the trees there are only in
# view 90 m ahead, outside an 80 m grid, so the right boundary of the free space stays "unknown".
name: country_road
description: "Country road, guardrail and turn-off on the left, right side unobserved (radar 17 deg)"
duration_s: 30
vehicle: {length_m: 4.6, width_m: 1.85, rear_overhang_m: 1.0}

ego:
  start: {x_m: 0, y_m: 0, yaw_deg: 0}        # right lane centre of a two-lane road
  initial_speed_mps: 20
  profile:
    - {duration_s: 30, speed_mps: 20}

sensors:
  ego_motion: {period_s: 0.01, speed_sigma_mps: 0.02, yaw_rate_sigma_dps: 0.1}
  radars:
    - name: front_long_range
      mounting: {x_m: 3.7, y_m: 0.0, z_m: 0.5}
      fov_azimuth_deg: 17
      range_max_m: 150
      period_s: 0.065

world:
  polylines:
    # Left guardrail (0.75 m) 1 m beyond the left lane, broken by the turn-off at x = 300..316.
    - {points: [[-50, 6.25], [300, 6.25]], height_m: 0.75, thickness_m: 0.3, rcs_dbsm: 5}
    - {points: [[316, 6.25], [900, 6.25]], height_m: 0.75, thickness_m: 0.3, rcs_dbsm: 5}
    # The side road leaves at about 75 deg, bordered by guardrails.
    - {points: [[300, 6.25], [286, 60]], height_m: 0.75, thickness_m: 0.3, rcs_dbsm: 5}
    - {points: [[316, 6.25], [302, 60]], height_m: 0.75, thickness_m: 0.3, rcs_dbsm: 5}
  circle_rows:
    # A line of trees 12 m right of the road: never inside the narrow beam near the car.
    - {from: [-40, -12], to: [900, -12], spacing_m: 20, radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    # Trees behind the left guardrail.
    - {from: [-40, 14], to: [280, 14], spacing_m: 15, radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {from: [330, 14], to: [900, 14], spacing_m: 15, radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
  movers:
    # Oncoming traffic in the left lane.
    - {path: [[700, 3.5], [-200, 3.5]], speed_mps: 22, length_m: 4.5, width_m: 1.8}
    - {path: [[900, 3.5], [-200, 3.5]], speed_mps: 20, start_time_s: 8, length_m: 12, width_m: 2.5, height_m: 3.5, rcs_dbsm: 20}
