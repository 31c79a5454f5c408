#include "pfs/mapping/laser_model.hpp"

#include <algorithm>
#include <cmath>

#include "mounting.hpp"

namespace pfs {

using mapping_detail::in_open_interval;
using mapping_detail::require;

void LaserModelOptions::validate() const {
  require(in_open_interval(hit_probability, 0.5, 1.0), "hit_probability", "must be in (0.5, 1)");
  require(in_open_interval(miss_probability, 0.0, 0.5), "miss_probability", "must be in (0, 0.5)");
  require(std::isfinite(free_margin_m) && free_margin_m >= 0.0 && free_margin_m <= 10.0,
          "free_margin_m", "must be in [0, 10]");
  require(in_open_interval(max_range_m, 0.0, 1000.0), "max_range_m", "must be in (0, 1000)");
}

LaserInverseModel::LaserInverseModel(const LaserModelOptions& options) : options_(options) {
  options_.validate();
  hit_delta_ = log_odds_from_probability(options_.hit_probability);
  miss_delta_ = log_odds_from_probability(options_.miss_probability);
}

LaserUpdateStats LaserInverseModel::insert(const LaserScan& scan, const Pose2& ego_pose_in_world,
                                           OccupancyGrid& grid) const {
  LaserUpdateStats stats;
  const MountingPose& m = scan.mounting;
  const Vec2 s = ego_pose_in_world.compose({m.x_m, m.y_m, 0.0}).position();
  // Ground projection of a beam direction (cos a, sin a, 0) of the sensor frame, in the world:
  // the upper 2x2 of Rz(ego yaw) * R(mounting). Exact for any roll and pitch.
  const Eigen::Matrix3d r_mount = mapping_detail::rotation_matrix(m);
  const double cy = std::cos(ego_pose_in_world.yaw_rad), sy = std::sin(ego_pose_in_world.yaw_rad);
  const double m00 = cy * r_mount(0, 0) - sy * r_mount(1, 0);
  const double m01 = cy * r_mount(0, 1) - sy * r_mount(1, 1);
  const double m10 = sy * r_mount(0, 0) + cy * r_mount(1, 0);
  const double m11 = sy * r_mount(0, 1) + cy * r_mount(1, 1);

  const double range_min = scan.range_min_m;
  const double range_max = scan.range_max_m;
  const double max_range = options_.max_range_m;
  const double no_return_free = std::min(range_max, max_range);
  const double margin = options_.free_margin_m;

  // Beam bearings by rotation recurrence: two sin/cos per scan instead of two per beam (the
  // drift over 4096 beams is ~1e-12 rad).
  double c = std::cos(scan.angle_min_rad), sn = std::sin(scan.angle_min_rad);
  const double ci = std::cos(scan.angle_increment_rad), si = std::sin(scan.angle_increment_rad);

  for (const float reading : scan.ranges_m) {
    const double wx = m00 * c + m01 * sn;  // world offset per metre of range
    const double wy = m10 * c + m11 * sn;
    const double nc = c * ci - sn * si;
    sn = c * si + sn * ci;
    c = nc;

    const double r = reading;
    // NaN: an erroneous reading; -inf: too close to measure; below range_min: no measurement
    // (the message's own rule, which covers negative readings).
    if (std::isnan(r) || r < range_min) {
      ++stats.beams_discarded;
      continue;
    }
    if (r >= range_max) {  // +inf too: nothing within range (REP 117)
      ++stats.beams_no_return;
      if (options_.free_beyond_range && no_return_free > range_min) {
        grid.stage_segment({s.x() + range_min * wx, s.y() + range_min * wy},
                           {s.x() + no_return_free * wx, s.y() + no_return_free * wy}, miss_delta_);
      }
      continue;
    }
    if (r > max_range) {
      ++stats.beams_far;
      if (max_range > range_min) {
        grid.stage_segment({s.x() + range_min * wx, s.y() + range_min * wy},
                           {s.x() + max_range * wx, s.y() + max_range * wy}, miss_delta_);
      }
      continue;
    }
    ++stats.beams_hit;
    const double free_end = r - margin;
    if (free_end > range_min) {
      grid.stage_segment({s.x() + range_min * wx, s.y() + range_min * wy},
                         {s.x() + free_end * wx, s.y() + free_end * wy}, miss_delta_);
    }
    const std::int32_t hit = grid.storage_index(s.x() + r * wx, s.y() + r * wy);
    if (hit >= 0) grid.stage(hit, hit_delta_);
  }
  stats.cells_changed = grid.commit();
  return stats;
}

}  // namespace pfs
