// Basic geometric and time types shared by every core module.
// SI units everywhere: metres, seconds, radians; stamps in nanoseconds.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>

namespace pfs {

/// Time stamp in nanoseconds (since an arbitrary epoch shared by all streams).
using StampNs = std::int64_t;

/// A 2-D position or vector in metres.
using Vec2 = Eigen::Vector2d;

/// A planar pose: position in metres and heading (yaw) in radians, counter-clockwise from +x.
struct Pose2 {
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;

  Vec2 position() const { return {x_m, y_m}; }
  /// Maps a point given in this pose's frame into the parent frame.
  Vec2 transform(const Vec2& p_local) const {
    const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
    return {x_m + c * p_local.x() - s * p_local.y(), y_m + s * p_local.x() + c * p_local.y()};
  }
  /// Maps a point given in the parent frame into this pose's frame.
  Vec2 inverse_transform(const Vec2& p_parent) const {
    const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
    const double dx = p_parent.x() - x_m, dy = p_parent.y() - y_m;
    return {c * dx + s * dy, -s * dx + c * dy};
  }
  /// Composition: this * other (other expressed in this pose's frame).
  Pose2 compose(const Pose2& other) const {
    const Vec2 p = transform(other.position());
    return {p.x(), p.y(), wrap_angle(yaw_rad + other.yaw_rad)};
  }
  /// The inverse pose: the parent frame's pose in this pose's frame, so that
  /// inverse().transform(p) == inverse_transform(p).
  Pose2 inverse() const {
    const Vec2 p = inverse_transform(Vec2::Zero());
    return {p.x(), p.y(), wrap_angle(-yaw_rad)};
  }
  /// The pose of `other` (given in the parent frame) expressed in this pose's frame.
  Pose2 between(const Pose2& other) const {
    const Vec2 p = inverse_transform(other.position());
    return {p.x(), p.y(), wrap_angle(other.yaw_rad - yaw_rad)};
  }

  static double wrap_angle(double a) {
    a = std::fmod(a + M_PI, 2.0 * M_PI);
    if (a < 0) a += 2.0 * M_PI;
    return a - M_PI;
  }
};

/// A 3-D mounting pose of a sensor in the vehicle frame (x forward, y left, z up; origin on the
/// ground below the rear axle centre). Rotation is roll about x, then pitch about y, then yaw
/// about z (R = Rz(yaw) * Ry(pitch) * Rx(roll)), like ROS's RPY convention.
struct MountingPose {
  double x_m = 0.0;
  double y_m = 0.0;
  double z_m = 0.0;
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;
};

inline bool is_finite(const Pose2& p) {
  return std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.yaw_rad);
}
inline bool is_finite(const MountingPose& p) {
  return std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.z_m) &&
         std::isfinite(p.roll_rad) && std::isfinite(p.pitch_rad) && std::isfinite(p.yaw_rad);
}

}  // namespace pfs
