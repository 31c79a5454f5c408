// Plain sensor data as core sees it. service/ converts DDS samples into these; the simulator
// produces them.
#pragma once

#include <cstdint>
#include <vector>

#include "pfs/types.hpp"

namespace pfs {

/// One radar detection, in the sensor's own frame (x along the boresight).
struct RadarDetection {
  double range_m = 0.0;
  double azimuth_rad = 0.0;    ///< counter-clockwise from the boresight
  double elevation_rad = 0.0;
  double range_rate_mps = 0.0;  ///< raw Doppler, positive = moving away (not ego-compensated)
  double rcs_dbsm = 0.0;
};

/// One radar scan (a detection list) with what is needed to interpret it.
struct RadarScan {
  StampNs stamp_ns = 0;
  MountingPose mounting;                ///< sensor pose in the vehicle frame
  double fov_azimuth_rad = 0.0;         ///< full horizontal opening angle, centred on boresight
  double fov_elevation_rad = 0.0;       ///< full vertical opening angle
  double range_min_m = 0.0;
  double range_max_m = 0.0;
  double range_accuracy_m = 0.0;        ///< 1-sigma
  double azimuth_accuracy_rad = 0.0;    ///< 1-sigma
  std::vector<RadarDetection> detections;
};

/// A disparity image from a rectified stereo pair. Disparity of pixel (u, v) in pixels is
/// data[v * width + u] * disparity_scale, unless the raw value equals invalid_value.
struct DisparityImage {
  StampNs stamp_ns = 0;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::vector<std::uint16_t> data;     ///< row-major, row 0 at the top of the image
  double disparity_scale = 1.0 / 256.0;  ///< pixels per raw unit
  std::uint16_t invalid_value = 0;
  double fx_px = 0.0;
  double fy_px = 0.0;
  double cx_px = 0.0;
  double cy_px = 0.0;
  double baseline_m = 0.0;
  /// Pose of the left camera's optical frame expressed as a body pose (x forward, y left, z up)
  /// in the vehicle frame; the optical axis is this frame's +x.
  MountingPose mounting;
};

/// One planar laser scan (the geometry of ROS 2's sensor_msgs/LaserScan), beams in the sensor's
/// own frame. Beam i has bearing angle_min_rad + i * angle_increment_rad, counter-clockwise from
/// the sensor's x axis (a negative increment scans clockwise). A LaserScan message carries no
/// mounting: it comes from configuration. The message's angle_max is implied (angle_min +
/// (n - 1) * increment) and its intensities are not used.
struct LaserScan {
  StampNs stamp_ns = 0;              ///< acquisition time of the first beam (ROS convention)
  MountingPose mounting;             ///< sensor pose in the vehicle frame (configured)
  double angle_min_rad = 0.0;
  double angle_increment_rad = 0.0;
  double time_increment_s = 0.0;     ///< between beams; carried, not used (no de-skewing yet)
  double scan_time_s = 0.0;          ///< between scans; carried, not used
  double range_min_m = 0.0;          ///< a reading below this is no measurement (discarded)
  double range_max_m = 0.0;          ///< a reading at or beyond this is no return
  /// Per beam [m]. NaN = erroneous, -inf = too close, +inf = no return (ROS REP 117).
  std::vector<float> ranges_m;
};

/// One ego-motion sample from the vehicle's odometry.
struct EgoMotion {
  StampNs stamp_ns = 0;
  double speed_mps = 0.0;         ///< longitudinal speed
  double yaw_rate_radps = 0.0;    ///< counter-clockwise positive
  bool has_acceleration = false;
  double acceleration_mps2 = 0.0;
};

/// One global pose sample (GNSS/INS): the vehicle frame's pose in the shared frame, a local ENU
/// plane around a configured origin (x east, y north, yaw counter-clockwise from east), with
/// the covariance of (x, y, yaw) in m^2 and rad^2. What the shared frame is and how the origin
/// is set: docs/v2v.md.
struct GlobalPose {
  StampNs stamp_ns = 0;
  Pose2 pose_in_shared;
  double var_x_m2 = 0.0;
  double cov_xy_m2 = 0.0;
  double var_y_m2 = 0.0;
  double var_yaw_rad2 = 0.0;
};

}  // namespace pfs
