# The country road of country_road.yaml driven by a platoon of three, 22 m apart at 20 m/s
# (1.1 s headway): "lead" starts at x = 22, the ego at x = 0 (as in country_road), "tail" at
# x = -22. Each drives the same path: 100 m - x0 straight, then the 400 m right-hand bend. The
# lead car's back fills the middle third of the ego's 17 deg beam (a moving object, raw Doppler
# ~0 as both drive 20 m/s) and shadows the lane ahead of it, which only the lead's map shows; the
# tail sees the ego's back the same way. The drifts differ per car (about 1 % of distance and
# 0.5 deg per 100 m), GNSS 0.5 m.
name: country_road_platoon
description: "Platoon of three on the country road, 22 m apart at 20 m/s, front radar each (3 vehicles, V2V)"
duration_s: 30
shared_frame:
  origin: {latitude_deg: 48.450000, longitude_deg: 9.850000, altitude_m: 520}   # arbitrary: ENU around it
vehicle: {length_m: 4.6, width_m: 1.85, rear_overhang_m: 1.0}
global_pose: {enabled: true, period_s: 0.1, sigma_xy_m: 0.5, sigma_yaw_deg: 0.5}
sensors:
  ego_motion: {period_s: 0.01, speed_sigma_mps: 0.02, yaw_rate_sigma_dps: 0.1}
  radars:
    - name: front_long_range
      mounting: {x_m: 3.7, y_m: 0.0, z_m: 0.5}
      fov_azimuth_deg: 17
      range_max_m: 150
      period_s: 0.065

vehicles:
  - name: ego
    vehicle_id: 1
    ego:
      start: {x_m: 0, y_m: 0, yaw_deg: 0}
      initial_speed_mps: 20
      profile:
        - {duration_s: 5, speed_mps: 20}                          # straight to x = 100
        - {duration_s: 25, speed_mps: 20, yaw_rate_dps: -2.864789}  # R = 400 m
    odometry: {speed_scale_error: 0.01, yaw_drift_deg_per_100m: 0.5}
  - name: lead
    vehicle_id: 2
    ego:
      start: {x_m: 22, y_m: 0, yaw_deg: 0}
      initial_speed_mps: 20
      profile:
        - {duration_s: 3.9, speed_mps: 20}                        # straight to x = 100
        - {duration_s: 26.1, speed_mps: 20, yaw_rate_dps: -2.864789}
    odometry: {speed_scale_error: -0.006, yaw_drift_deg_per_100m: -0.3}
  - name: tail
    vehicle_id: 3
    ego:
      start: {x_m: -22, y_m: 0, yaw_deg: 0}
      initial_speed_mps: 20
      profile:
        - {duration_s: 6.1, speed_mps: 20}                        # straight to x = 100
        - {duration_s: 23.9, speed_mps: 20, yaw_rate_dps: -2.864789}
    odometry: {speed_scale_error: 0.008, yaw_drift_deg_per_100m: 0.4}

world:
  polylines:
    # Left guardrail (0.75 m) 1 m beyond the left lane: straight, then along the bend (centre
    # of the bend at (100, -400)), broken by the turn-off 200 m into the bend.
    - {points: [[-50, 6.25], [100, 6.25]], height_m: 0.75, thickness_m: 0.3, rcs_dbsm: 5}
    - {arc: {center: [100, -400], radius_m: 406.25, start_deg: 90, end_deg: 62.5, step_deg: 0.5}, height_m: 0.75, thickness_m: 0.3, rcs_dbsm: 5}
    - {arc: {center: [100, -400], radius_m: 406.25, start_deg: 60.2, end_deg: -10, step_deg: 0.5}, height_m: 0.75, thickness_m: 0.3, rcs_dbsm: 5}
    # The side road (about 16 m wide at the mouth) leaves to the left, bordered by guardrails.
    - {points: [[287.59, -39.65], [301.65, 13.45]], height_m: 0.75, thickness_m: 0.3, rcs_dbsm: 5}
    - {points: [[301.90, -47.47], [318.08, 5.02]], height_m: 0.75, thickness_m: 0.3, rcs_dbsm: 5}
  circles:
    # A line of trees 12 m right of the car's lane: inside the bend, never in the beam near the car.
    - {center: [-40.00, -12.00], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [-20.00, -12.00], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [0.00, -12.00], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [20.00, -12.00], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [40.00, -12.00], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [60.00, -12.00], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [80.00, -12.00], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [100.00, -12.00], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [119.99, -12.52], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [139.93, -14.06], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [159.76, -16.63], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [179.43, -20.22], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [198.90, -24.82], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [218.10, -30.41], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [236.98, -36.98], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [255.50, -44.52], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [273.61, -53.01], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [291.26, -62.42], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [308.40, -72.72], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [324.99, -83.89], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [340.97, -95.90], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [356.32, -108.72], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [370.99, -122.32], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [384.94, -136.65], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [398.13, -151.68], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [410.53, -167.37], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [422.10, -183.68], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [432.82, -200.56], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [442.65, -217.97], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [451.57, -235.87], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [459.56, -254.20], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [466.60, -272.92], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [472.66, -291.98], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [477.73, -311.32], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [481.80, -330.90], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [484.85, -350.66], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [486.88, -370.56], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [487.88, -390.53], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [487.86, -410.53], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [486.80, -430.50], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    - {center: [484.71, -450.39], radius_m: 0.3, height_m: 10, rcs_dbsm: 5}
    # Trees behind the left guardrail.
    - {center: [-40.00, 14.00], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [-25.00, 14.00], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [-10.00, 14.00], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [5.00, 14.00], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [20.00, 14.00], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [35.00, 14.00], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [50.00, 14.00], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [65.00, 14.00], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [80.00, 14.00], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [95.00, 14.00], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [100.00, 14.00], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [115.00, 13.73], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [129.97, 12.91], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [144.91, 11.56], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [159.79, 9.66], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [174.59, 7.23], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [189.29, 4.26], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [203.88, 0.76], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [218.33, -3.27], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [232.62, -7.82], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [246.74, -12.88], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [260.67, -18.45], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [274.38, -24.52], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [326.78, -53.64], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [339.18, -62.08], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [351.26, -70.97], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [363.02, -80.28], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [374.43, -90.02], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [385.47, -100.17], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [396.15, -110.70], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [406.43, -121.62], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [416.32, -132.90], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [425.78, -144.54], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [434.82, -156.51], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [443.42, -168.80], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [451.57, -181.39], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [459.26, -194.27], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [466.48, -207.41], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [473.21, -220.82], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [479.46, -234.45], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [485.21, -248.31], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [490.45, -262.36], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [495.18, -276.59], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [499.39, -290.99], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [503.08, -305.53], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [506.23, -320.19], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [508.86, -334.96], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [510.95, -349.81], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [512.50, -364.73], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [513.50, -379.70], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [513.97, -394.69], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [513.89, -409.69], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [513.26, -424.68], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [512.10, -439.63], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [510.39, -454.53], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
    - {center: [508.15, -469.36], radius_m: 0.35, height_m: 10, rcs_dbsm: 5}
  movers:
    # Oncoming traffic in the left lane: a car, then a truck.
    - {path: [[497.37, -470.07], [499.57, -456.16], [501.29, -442.18], [502.52, -428.15], [503.25, -414.08], [503.50, -400.00], [503.25, -385.92], [502.52, -371.85], [501.29, -357.82], [499.57, -343.84], [497.37, -329.93], [494.68, -316.11], [491.51, -302.38], [487.87, -288.78], [483.75, -275.31], [479.17, -261.99], [474.12, -248.85], [468.62, -235.88], [462.66, -223.12], [456.27, -210.57], [449.44, -198.25], [442.19, -186.18], [434.52, -174.37], [426.44, -162.83], [417.96, -151.58], [409.10, -140.64], [399.86, -130.01], [390.25, -119.71], [380.29, -109.75], [369.99, -100.14], [359.36, -90.90], [348.42, -82.04], [337.17, -73.56], [325.63, -65.48], [313.82, -57.81], [301.75, -50.56], [289.43, -43.73], [276.88, -37.34], [264.12, -31.38], [251.15, -25.88], [238.01, -20.83], [224.69, -16.25], [211.22, -12.13], [197.62, -8.49], [183.89, -5.32], [170.07, -2.63], [156.16, -0.43], [142.18, 1.29], [128.15, 2.52], [114.08, 3.25], [100.00, 3.50], [-300.00, 3.50]], speed_mps: 22, length_m: 4.5, width_m: 1.8}
    - {path: [[497.37, -470.07], [499.57, -456.16], [501.29, -442.18], [502.52, -428.15], [503.25, -414.08], [503.50, -400.00], [503.25, -385.92], [502.52, -371.85], [501.29, -357.82], [499.57, -343.84], [497.37, -329.93], [494.68, -316.11], [491.51, -302.38], [487.87, -288.78], [483.75, -275.31], [479.17, -261.99], [474.12, -248.85], [468.62, -235.88], [462.66, -223.12], [456.27, -210.57], [449.44, -198.25], [442.19, -186.18], [434.52, -174.37], [426.44, -162.83], [417.96, -151.58], [409.10, -140.64], [399.86, -130.01], [390.25, -119.71], [380.29, -109.75], [369.99, -100.14], [359.36, -90.90], [348.42, -82.04], [337.17, -73.56], [325.63, -65.48], [313.82, -57.81], [301.75, -50.56], [289.43, -43.73], [276.88, -37.34], [264.12, -31.38], [251.15, -25.88], [238.01, -20.83], [224.69, -16.25], [211.22, -12.13], [197.62, -8.49], [183.89, -5.32], [170.07, -2.63], [156.16, -0.43], [142.18, 1.29], [128.15, 2.52], [114.08, 3.25], [100.00, 3.50], [-300.00, 3.50]], speed_mps: 20, start_time_s: 8, length_m: 12, width_m: 2.5, height_m: 3.5, rcs_dbsm: 20}
