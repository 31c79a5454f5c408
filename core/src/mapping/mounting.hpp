// Internal helpers shared by the inverse sensor models.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <stdexcept>
#include <string>

#include "pfs/types.hpp"

namespace pfs::mapping_detail {

/// R = Rz(yaw) * Ry(pitch) * Rx(roll) (the MountingPose convention).
inline Eigen::Matrix3d rotation_matrix(const MountingPose& m) {
  const double cr = std::cos(m.roll_rad), sr = std::sin(m.roll_rad);
  const double cp = std::cos(m.pitch_rad), sp = std::sin(m.pitch_rad);
  const double cy = std::cos(m.yaw_rad), sy = std::sin(m.yaw_rad);
  Eigen::Matrix3d r;
  r << cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,  //
      sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,   //
      -sp, cp * sr, cp * cr;
  return r;
}

inline void require(bool ok, const char* field, const char* what) {
  if (!ok) throw std::invalid_argument(std::string(field) + ": " + what);
}

inline bool in_open_interval(double v, double lo, double hi) {
  return std::isfinite(v) && v > lo && v < hi;
}

}  // namespace pfs::mapping_detail
