# A four-way intersection of two 7 m roads (pavements to 6 m from the centre lines, buildings on
# all four corners) with four cars arriving from the four directions at 10 m/s. Each stops with
# its rear axle 12 m from the centre at t = 7.8 s, then they cross straight over in turn: the ego
# (from the west) after 1 s, "south" (heading north) after 5 s, "north" (heading south) after
# 9 s, "east" (heading west) after 11 s, so the cars see each other standing, starting and
# crossing when in view (moving objects with their Doppler), and no two meet. The buildings
# hide each approach road from the others until the corner: each car's map shows its own arm;
# together they cover the whole intersection. Odometry drift about 1 % and 0.5 deg per 100 m,
# GNSS 0.5 m. Sensors kept small for four at once: a 56 deg front radar, two corner radars and a
# 160 x 120 stereo camera per car.
name: four_way_intersection
description: "Four-way intersection, four cars from four directions crossing in turn (4 vehicles, V2V)"
duration_s: 26
shared_frame:
  origin: {latitude_deg: 52.520000, longitude_deg: 13.405000, altitude_m: 35}   # arbitrary: ENU around it
vehicle: {length_m: 4.6, width_m: 1.85, rear_overhang_m: 1.0}
global_pose: {enabled: true, period_s: 0.1, sigma_xy_m: 0.5, sigma_yaw_deg: 0.5}
sensors:
  radars:
    - name: front_near
      mounting: {x_m: 3.7, y_m: 0.0, z_m: 0.5}
      fov_azimuth_deg: 56
      range_max_m: 60
      ray_spacing_deg: 0.5
      azimuth_sigma_deg: 0.3
      period_s: 0.065
    - name: front_left_corner
      mounting: {x_m: 3.6, y_m: 0.8, z_m: 0.5, yaw_deg: 45}
      fov_azimuth_deg: 150
      range_max_m: 60
      ray_spacing_deg: 0.75
      azimuth_sigma_deg: 0.5
      period_s: 0.065
      phase_s: 0.016
    - name: front_right_corner
      mounting: {x_m: 3.6, y_m: -0.8, z_m: 0.5, yaw_deg: -45}
      fov_azimuth_deg: 150
      range_max_m: 60
      ray_spacing_deg: 0.75
      azimuth_sigma_deg: 0.5
      period_s: 0.065
      phase_s: 0.048
  stereo:
    - name: windscreen
      mounting: {x_m: 1.6, y_m: 0.15, z_m: 1.3, pitch_deg: 3}
      width_px: 160
      height_px: 120
      fx_px: 175
      baseline_m: 0.3
      disparity_sigma_px: 0.3
      invalid_probability: 0.08
      max_range_m: 40
      period_s: 0.1

vehicles:
  - name: ego
    vehicle_id: 1
    ego:
      start: {x_m: -70, y_m: -1.75, yaw_deg: 0}
      initial_speed_mps: 10
      profile:
        - {duration_s: 3.8, speed_mps: 10}
        - {duration_s: 4, speed_mps: 0}                 # stops with the rear axle 12 m from the centre
        - {duration_s: 1, speed_mps: 0}
        - {duration_s: 4, speed_mps: 8}                 # straight across
        - {duration_s: 13.2, speed_mps: 8}
    odometry: {speed_scale_error: 0.01, yaw_drift_deg_per_100m: 0.5}
  - name: south
    vehicle_id: 2
    ego:
      start: {x_m: 1.75, y_m: -70, yaw_deg: 90}
      initial_speed_mps: 10
      profile:
        - {duration_s: 3.8, speed_mps: 10}
        - {duration_s: 4, speed_mps: 0}                 # stops with the rear axle 12 m from the centre
        - {duration_s: 5, speed_mps: 0}
        - {duration_s: 4, speed_mps: 8}                 # straight across
        - {duration_s: 9.2, speed_mps: 8}
    odometry: {speed_scale_error: -0.007, yaw_drift_deg_per_100m: -0.4}
  - name: north
    vehicle_id: 3
    ego:
      start: {x_m: -1.75, y_m: 70, yaw_deg: -90}
      initial_speed_mps: 10
      profile:
        - {duration_s: 3.8, speed_mps: 10}
        - {duration_s: 4, speed_mps: 0}                 # stops with the rear axle 12 m from the centre
        - {duration_s: 9, speed_mps: 0}
        - {duration_s: 4, speed_mps: 8}                 # straight across
        - {duration_s: 5.2, speed_mps: 8}
    odometry: {speed_scale_error: 0.009, yaw_drift_deg_per_100m: 0.3}
  - name: east
    vehicle_id: 4
    ego:
      start: {x_m: 70, y_m: 1.75, yaw_deg: 180}
      initial_speed_mps: 10
      profile:
        - {duration_s: 3.8, speed_mps: 10}
        - {duration_s: 4, speed_mps: 0}                 # stops with the rear axle 12 m from the centre
        - {duration_s: 11, speed_mps: 0}
        - {duration_s: 4, speed_mps: 8}                 # straight across
        - {duration_s: 3.2, speed_mps: 8}
    odometry: {speed_scale_error: -0.01, yaw_drift_deg_per_100m: -0.5}

world:
  polygons:
    - {points: [[-150, -6], [-6, -6], [-6, -150], [-150, -150]], height_m: 12, rcs_dbsm: 20}  # SW block
    - {points: [[6, -6], [150, -6], [150, -150], [6, -150]], height_m: 15, rcs_dbsm: 20}      # SE block
    - {points: [[6, 6], [150, 6], [150, 150], [6, 150]], height_m: 18, rcs_dbsm: 20}          # NE block
    - {points: [[-150, 6], [-6, 6], [-6, 150], [-150, 150]], height_m: 12, rcs_dbsm: 20}      # NW block
  circles:
    # Sign posts at the four corners of the crossing.
    - {center: [-5.0, -5.0], radius_m: 0.08, height_m: 2.5, rcs_dbsm: 0}
    - {center: [5.0, -5.0], radius_m: 0.08, height_m: 2.5, rcs_dbsm: 0}
    - {center: [5.0, 5.0], radius_m: 0.08, height_m: 2.5, rcs_dbsm: 0}
    - {center: [-5.0, 5.0], radius_m: 0.08, height_m: 2.5, rcs_dbsm: 0}
  boxes:
    # A car parked on the pavement of each approach, 30 m out.
    - {center: [-30, -4.8], length_m: 4.5, width_m: 1.8, yaw_deg: 0}
    - {center: [4.8, -30], length_m: 4.5, width_m: 1.8, yaw_deg: 90}
    - {center: [-4.8, 30], length_m: 4.5, width_m: 1.8, yaw_deg: 90}
    - {center: [30, 4.8], length_m: 4.5, width_m: 1.8, yaw_deg: 0}
