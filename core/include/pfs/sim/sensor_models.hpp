// The simulated sensors. Each model owns its random stream and reuses its output's storage, so
// after the first measurement a model allocates nothing. Thread-compatible.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "pfs/sensor_data.hpp"
#include "pfs/sim/ground_truth.hpp"
#include "pfs/sim/random.hpp"
#include "pfs/sim/scene_geometry.hpp"
#include "pfs/sim/sensor_options.hpp"
#include "pfs/sim/trajectory.hpp"

namespace pfs::sim {

/// Detection probability of a target of `rcs_dbsm` at `range_m` (see RadarSimOptions: flat up
/// to the full-detection range of the reference target, then linear in SNR dB to 0).
double radar_detection_probability(const RadarSimOptions& options, double range_m, double rcs_dbsm);

/// How far a beam that detected nothing vouches for free space [m]: the range up to which the
/// reference target would still be detected with probability >= 0.9 (or with the radar's
/// detection_probability, when that is lower: then the full-detection range). Beyond it a radar
/// that saw nothing cannot tell free space from an object it missed.
double radar_free_evidence_range_m(const RadarSimOptions& options);

/// Rotation of a mounting pose: R = Rz(yaw) * Ry(pitch) * Rx(roll) (sensor frame -> vehicle).
Eigen::Matrix3d rotation_of(const MountingPose& m);

/// Radar by ray casting: one ray every ray_spacing_rad across the opening angle (the fan shifted
/// by a random part of a spacing each scan), in the horizontal plane through the sensor. A ray that hits an object (at least
/// min_object_height_m tall) within [range_min, range_max] gives a detection with probability
/// radar_detection_probability (falling with range and rising with RCS), with Gaussian range/azimuth/Doppler/RCS noise; clutter (stationary
/// false targets, uniform in range and azimuth) is added per scan. range_rate is the raw
/// Doppler, (v_target - v_sensor) . line of sight, positive receding.
class RadarModel {
 public:
  /// Throws std::invalid_argument for options validate() would reject.
  RadarModel(const RadarSimOptions& options, std::uint64_t seed);

  /// Fills `scan` for the vehicle state `ego` (geometry already at the stamp's time). When
  /// `coverage` is given, marks what the rays saw: up to a detection, or else up to the nearer
  /// of the ray's first object and radar_free_evidence_range_m.
  void simulate(const SceneGeometry& geometry, const EgoState& ego, StampNs stamp_ns,
                RadarScan& scan, CoverageMap* coverage);
  const RadarSimOptions& options() const { return options_; }

 private:
  RadarSimOptions options_;
  SimRandom random_;
  std::vector<double> ray_azimuth_rad_;  // in the sensor frame
  std::vector<Vec2> ray_dir_vehicle_;    // horizontal unit directions in the vehicle frame
  std::vector<Vec2> fan_ends_;           // coverage scratch
  double free_evidence_range_m_ = 0.0;
};

/// Stereo camera by ray casting one ray per pixel against the ground plane and the objects,
/// disparity = fx * baseline / depth + noise, quantised to disparity_scale; invalid where the
/// ray meets nothing within max_range_m (sky, far field) and at random pixels.
class StereoModel {
 public:
  /// Throws std::invalid_argument for options validate() would reject.
  StereoModel(const StereoSimOptions& options, std::uint64_t seed);

  void simulate(const SceneGeometry& geometry, const EgoState& ego, StampNs stamp_ns,
                DisparityImage& image, CoverageMap* coverage);
  const StereoSimOptions& options() const { return options_; }

 private:
  struct Candidate {
    // Horizontal interval of bearings (relative to the camera's yaw) the object spans.
    double bearing_min_rad, bearing_max_rad;
    int index;       // into segments (>= 0) or circles (encoded as -1 - i)
  };
  StereoSimOptions options_;
  SimRandom random_;
  Eigen::Matrix3d rotation_;
  // Per-pixel ray direction in the vehicle frame with unit component along the optical axis,
  // so that the ray parameter at a hit is the depth.
  std::vector<float> ray_x_, ray_y_, ray_z_;
  // Per-column bearing interval of its pixels' rays (relative to the camera's yaw).
  std::vector<double> column_bearing_min_rad_, column_bearing_max_rad_;
  std::vector<Candidate> candidates_;
  std::vector<Candidate> column_candidates_;
  std::vector<Vec2> fan_ends_;
  std::vector<Vec2> band_near_, band_far_;  // coverage beyond a low object's ground shadow
};

/// Odometry: the true speed, yaw rate and acceleration plus Gaussian noise, a gyro bias and the
/// configured drift (EgoMotionSimOptions::speed_scale_error, yaw_drift_rad_per_m).
class EgoMotionModel {
 public:
  EgoMotionModel(const EgoMotionSimOptions& options, std::uint64_t seed);
  void simulate(const EgoState& ego, StampNs stamp_ns, EgoMotion& out);

 private:
  EgoMotionSimOptions options_;
  SimRandom random_;
};

/// GNSS: the true pose plus a Gauss-Markov bias and white noise (GlobalPoseSimOptions).
class GlobalPoseModel {
 public:
  /// Throws std::invalid_argument for a non-positive bias correlation time.
  GlobalPoseModel(const GlobalPoseSimOptions& options, std::uint64_t seed);
  void simulate(const EgoState& ego, StampNs stamp_ns, GlobalPose& out);

 private:
  using Vec3 = Eigen::Vector3d;
  GlobalPoseSimOptions options_;
  SimRandom random_;
  Vec3 bias_ = Vec3::Zero();  // x, y [m], yaw [rad]
  StampNs last_stamp_ns_ = 0;
  bool has_last_ = false;
};

}  // namespace pfs::sim
