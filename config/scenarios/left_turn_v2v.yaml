# The left-turn crossroads of left_turn.yaml with a second vehicle coming from the ego's right
# (from the south), for V2V. Same roads, the same NW plaza behind bollards, the same ego; but the
# SE corner is now a reachable plaza (x 6..40 m, y -70..-30 m, about 1 360 m^2, three trees and a
# parked van) that opens onto the south road's pavement along x = 6 and is walled in by buildings
# to the east and south. The SE corner block (x 6..120, y -30..-6) hides it from everywhere the
# ego drives: from the ego's path (y >= -1.75 west of the crossroads, x <= 1.75 north of it) a
# line of sight into the plaza has to pass x = 6 below y = -30, which leaves at most a thin sliver
# along its west edge, at 30 m or more. The second vehicle ("right") drives north on the south
# road past the plaza's open side (t = 3.6 .. 8.6 s, its right corner radar looking in), stops at
# the crossroads (rear axle at y = -11 from t = 13 s) while the ego turns left in front of it, and
# follows north once the ego has cleared the crossing. Its map holds the plaza; the ego's cannot.
# Odometry drifts (1 % of distance, 0.5 deg per 100 m for the ego) and both have a 0.5 m GNSS.
name: left_turn_v2v
description: "Left turn with a second car from the right that sees a plaza hidden from the ego (2 vehicles, V2V)"
duration_s: 20.6
shared_frame:
  origin: {latitude_deg: 48.398500, longitude_deg: 9.991500, altitude_m: 480}   # arbitrary: ENU around it
vehicle: {length_m: 4.6, width_m: 1.85, rear_overhang_m: 1.0}
global_pose: {enabled: true, period_s: 0.1, sigma_xy_m: 0.5, sigma_yaw_deg: 0.5}
# Every vehicle carries these (a vehicle may give its own 'sensors:'): the left_turn ego's.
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


vehicles:
  - name: ego
    vehicle_id: 1
    ego:
      start: {x_m: -152.25, y_m: -1.75, yaw_deg: 0}   # right lane, heading east
      initial_speed_mps: 10
      profile:
        - {duration_s: 12, speed_mps: 10}
        - {duration_s: 3, speed_mps: 6}                 # brake to 6 m/s; turn starts at x = -8.25
        - {duration_s: 2.617994, speed_mps: 6, yaw_rate_dps: 34.377468}  # 90 deg on a 10 m radius
        - {duration_s: 3, speed_mps: 8}                 # north, right lane x = +1.75
    odometry: {speed_scale_error: 0.01, yaw_drift_deg_per_100m: 0.5}
  - name: right
    vehicle_id: 2
    ego:
      start: {x_m: 1.75, y_m: -99, yaw_deg: 90}       # south road, right lane, heading north
      initial_speed_mps: 8
      profile:
        - {duration_s: 9, speed_mps: 8}                 # past the plaza (y -70 .. -30)
        - {duration_s: 4, speed_mps: 0}                 # stops with the rear axle at y = -11
        - {duration_s: 4.6, speed_mps: 0}               # waits while the ego turns in front of it
        - {duration_s: 3, speed_mps: 6}                 # follows north
    odometry: {speed_scale_error: -0.008, yaw_drift_deg_per_100m: -0.4}

world:
  polygons:
    - {points: [[-220, -6], [-6, -6], [-6, -120], [-220, -120]], height_m: 12, rcs_dbsm: 20}   # SW block
    # SE: a corner block, then the plaza (x 6..40, y -70..-30) open to the south road's pavement,
    # walled in by buildings to the east and the south.
    - {points: [[6, -6], [120, -6], [120, -30], [6, -30]], height_m: 15, rcs_dbsm: 20}        # SE corner block
    - {points: [[40, -30], [120, -30], [120, -120], [40, -120]], height_m: 15, rcs_dbsm: 20}  # east of the plaza
    - {points: [[6, -70], [40, -70], [40, -120], [6, -120]], height_m: 12, rcs_dbsm: 20}      # south of the plaza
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
    # Trees on the SE plaza (the one only the car from the right sees).
    - {center: [18, -45], radius_m: 0.4, height_m: 8, rcs_dbsm: 5}
    - {center: [30, -58], radius_m: 0.4, height_m: 8, rcs_dbsm: 5}
    - {center: [33, -38], radius_m: 0.4, height_m: 8, rcs_dbsm: 5}
  boxes:
    # A van parked on the SE plaza.
    - {center: [24, -64], length_m: 5.5, width_m: 2.1, yaw_deg: 0, height_m: 2.4, rcs_dbsm: 15}
  movers:
    # Oncoming car from the east that clears the crossroads before the turn.
    - {path: [[60, 1.75], [-200, 1.75]], speed_mps: 10, length_m: 4.5, width_m: 1.8}
