// The ego vehicle's true motion: a start pose and a profile of speed and yaw rate over time,
// integrated once into a finely sampled track of poses.
#pragma once

#include <vector>

#include "pfs/types.hpp"

namespace pfs::sim {

/// A vehicle's outline in its own frame (x forward from the rear axle).
struct VehicleFootprint {
  double length_m = 4.6;
  double width_m = 1.85;
  double rear_overhang_m = 1.0;  ///< from the rear axle back to the rear bumper
};

/// One piece of the profile. Over `duration_s` the speed ramps linearly from the previous
/// segment's end speed (or the initial speed) to `speed_mps`; the yaw rate is constant.
struct EgoProfileSegment {
  double duration_s = 1.0;      ///< > 0
  double speed_mps = 10.0;      ///< speed at the end of the segment, >= 0
  double yaw_rate_radps = 0.0;  ///< counter-clockwise positive
};

struct EgoTrajectorySpec {
  Pose2 start_pose_in_world;  ///< pose of the vehicle frame (rear axle) at t = 0
  double initial_speed_mps = 10.0;
  std::vector<EgoProfileSegment> segments;  ///< at least one; after the last, the vehicle stops
};

/// The true state of the vehicle frame at one instant.
struct EgoState {
  Pose2 pose_in_world;
  double speed_mps = 0.0;
  double yaw_rate_radps = 0.0;
  double acceleration_mps2 = 0.0;
};

/// The integrated track. Immutable after construction, so it may be shared between threads.
class EgoTrajectory {
 public:
  /// Integrates `spec` (1 ms midpoint steps, stored every 5 ms). Throws std::invalid_argument
  /// for an empty profile, non-finite values, a non-positive duration, a negative speed, or a
  /// total duration above one hour.
  explicit EgoTrajectory(const EgoTrajectorySpec& spec);

  /// Sum of the segment durations [s].
  double duration_s() const { return duration_s_; }
  /// State at `t_s`, clamped to [0, duration]; after the profile ends the vehicle stands still.
  EgoState state_at(double t_s) const;
  /// Axis-aligned bounds of the track's positions: {min, max}.
  std::pair<Vec2, Vec2> bounds() const { return {min_m_, max_m_}; }

 private:
  struct Sample {
    double x_m, y_m, yaw_rad;  // yaw unwrapped so that interpolation is continuous
  };
  EgoTrajectorySpec spec_;
  std::vector<double> segment_start_s_;
  std::vector<double> segment_start_speed_mps_;
  std::vector<Sample> samples_;
  double duration_s_ = 0.0;
  Vec2 min_m_ = Vec2::Zero(), max_m_ = Vec2::Zero();
};

}  // namespace pfs::sim
