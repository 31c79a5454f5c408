// What the simulated sensors are like. Defaults: the paper's long-range radar (17 deg opening,
// 65 ms cycle), a small automotive stereo camera at 20 Hz, odometry at 100 Hz.
#pragma once

#include <cstdint>
#include <string>

#include "pfs/types.hpp"

namespace pfs::sim {

inline constexpr double kDegToRad = M_PI / 180.0;

struct RadarSimOptions {
  std::string name = "radar";
  MountingPose mounting{3.7, 0.0, 0.5, 0.0, 0.0, 0.0};  ///< front bumper, facing forward
  double fov_azimuth_rad = 17.0 * kDegToRad;            ///< full opening angle
  double fov_elevation_rad = 4.0 * kDegToRad;
  double range_min_m = 0.5;
  double range_max_m = 150.0;
  double range_sigma_m = 0.25;              ///< 1-sigma range noise
  double azimuth_sigma_rad = 0.1 * kDegToRad;  ///< 1-sigma azimuth noise
  double range_rate_sigma_mps = 0.1;        ///< 1-sigma Doppler noise
  double rcs_sigma_dbsm = 2.0;
  double ray_spacing_rad = 0.25 * kDegToRad;  ///< angular spacing of the cast rays
  double detection_probability = 0.9;         ///< per ray that hits a near or strong object
  /// Radar equation (SNR ~ RCS / R^4): a target of reference_rcs_dbsm is detected with
  /// detection_probability up to full_detection_range_fraction * range_max_m, and less beyond,
  /// linearly in SNR (dB) down to 0 at range_max_m. A target of RCS s behaves like the reference
  /// target at range R * 10^((reference_rcs_dbsm - s) / 40). 1 = no fall-off (within range).
  double full_detection_range_fraction = 0.3;
  double reference_rcs_dbsm = -10.0;  ///< a pedestrian-sized target
  double clutter_per_scan = 1.0;              ///< mean number of false detections (Poisson)
  double min_object_height_m = 0.1;           ///< lower objects give no echo and do not occlude
  int max_detections = 256;                   ///< a scan keeps at most this many (nearest first)
  std::int64_t period_ns = 65'000'000;
  std::int64_t phase_ns = 0;                  ///< stamp of the first scan after the start
};

struct StereoSimOptions {
  std::string name = "stereo";
  /// Left camera, body frame with +x the optical axis; pitched down 3 deg (positive pitch
  /// turns +x toward -z).
  MountingPose mounting{1.6, 0.15, 1.3, 0.0, 3.0 * kDegToRad, 0.0};
  std::uint32_t width_px = 320;
  std::uint32_t height_px = 240;
  double fx_px = 350.0;
  double fy_px = 350.0;
  double cx_px = 159.5;
  double cy_px = 119.5;
  double baseline_m = 0.3;
  double disparity_sigma_px = 0.25;   ///< 1-sigma noise added before quantisation
  double invalid_probability = 0.05;  ///< a pixel with no match (texture-less, occluded)
  double disparity_scale = 1.0 / 256.0;  ///< pixels per raw unit
  double max_range_m = 40.0;  ///< depth beyond which matching fails: invalid (and the sky)
  std::int64_t period_ns = 50'000'000;
  std::int64_t phase_ns = 0;
};

struct EgoMotionSimOptions {
  std::int64_t period_ns = 10'000'000;  ///< 100 Hz
  std::int64_t phase_ns = 0;
  double speed_sigma_mps = 0.02;
  double yaw_rate_sigma_radps = 0.002;
  double yaw_rate_bias_radps = 0.0;   ///< constant gyro offset
  double acceleration_sigma_mps2 = 0.05;
  bool has_acceleration = true;
  /// Odometry drift from the truth (0 = none). The speed reads (1 + speed_scale_error) times the
  /// true speed, so dead reckoning overshoots the distance by that fraction (0.01 = 1 % of the
  /// distance). yaw_drift_rad_per_m adds a yaw-rate bias of drift * true speed, so the heading
  /// drifts by that much per metre driven (0.5 deg per 100 m = 8.7e-5 rad/m); it stands still
  /// with the car, unlike yaw_rate_bias_radps.
  double speed_scale_error = 0.0;
  double yaw_drift_rad_per_m = 0.0;
};

/// A plain GNSS receiver: the pose of the vehicle frame (rear axle) in the shared frame, which is
/// the simulator's world frame (ENU). Each fix = truth + a slowly varying bias + white noise. The
/// bias is first-order Gauss-Markov (exponentially correlated over bias_correlation_time_s,
/// stationary sigma bias_sigma_*), as real GNSS errors (multipath, atmosphere) are correlated over
/// tens of seconds; default off. The reported covariance is the total:
/// var = sigma^2 + bias_sigma^2 (x and y independent, cov_xy = 0).
struct GlobalPoseSimOptions {
  bool enabled = false;                  ///< single-vehicle scenes have no GNSS unless asked
  std::int64_t period_ns = 100'000'000;  ///< 10 Hz
  std::int64_t phase_ns = 0;
  double sigma_xy_m = 0.5;               ///< white noise per axis (east, north)
  /// Heading noise: 0.5 deg, a dual-antenna automotive receiver's heading (course over ground
  /// would be worse at low speed and undefined standing still).
  double sigma_yaw_rad = 0.5 * kDegToRad;
  double bias_sigma_xy_m = 0.0;          ///< stationary sigma of the correlated bias per axis
  double bias_sigma_yaw_rad = 0.0;
  double bias_correlation_time_s = 30.0;  ///< > 0
};

}  // namespace pfs::sim
