// Inverse sensor model of a planar laser scanner (ROS sensor_msgs/LaserScan geometry): each beam
// with a return is free from range_min up to just before the return and occupied at the return's
// cell; a beam without a return (at or beyond range_max, NaN, +-inf, below range_min) says
// nothing. A laser has no Doppler: every return is an obstacle.
#pragma once

#include "pfs/mapping/occupancy_grid.hpp"
#include "pfs/sensor_data.hpp"

namespace pfs {

struct LaserModelOptions {
  double hit_probability = 0.7;   ///< occupancy probability of a return's cell, (0.5, 1)
  double miss_probability = 0.4;  ///< occupancy probability of a cell a beam crossed, (0, 0.5)
  /// Free evidence stops this far [m] before a return (along the beam), so range noise of a
  /// few centimetres does not clear the cell in front of the wall it hit. Within one scan
  /// occupied beats free anyway; the margin matters between scans.
  double free_margin_m = 0.1;
  /// Readings are used up to this range [m]: a return farther than it makes its beam free up to
  /// max_range_m and marks no occupied cell (the angular error of a far return spans several
  /// cells; bounds the ray length). Beyond the grid the ray is clipped anyway.
  double max_range_m = 60.0;
  /// false (default): a beam with no return (a reading at or beyond range_max, or +inf) changes
  /// nothing. true: such a beam is free up to min(range_max, max_range_m) with
  /// miss_probability, as for a sensor whose no-return means "nothing within range" (REP 117's
  /// +inf). NaN, -inf and readings below range_min never count.
  bool free_beyond_range = false;

  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// What one scan did, per beam. Every beam is counted in exactly one of the first four.
struct LaserUpdateStats {
  int beams_hit = 0;        ///< a return within max_range_m: free up to it, occupied at it
  int beams_far = 0;        ///< a return beyond max_range_m: free up to max_range_m only
  int beams_no_return = 0;  ///< at or beyond range_max, or +inf
  int beams_discarded = 0;  ///< NaN, -inf, or below range_min (negative readings included)
  int cells_changed = 0;
};

/// Laser inverse sensor model. The sensor pose is `ego_pose_in_world * mounting`; each beam lies
/// in the sensor's x-y plane and is projected onto the ground plane through the full mounting
/// rotation (an upside-down laser, roll = pi, mirrors the bearings; a pitched one foreshortens
/// them), so its ground point at range r is sensor_xy + r * M (cos a, sin a), M the upper 2x2 of
/// Rz(ego yaw) R(mounting). Free space along each beam's centre ray with an exact grid traversal
/// (each crossed cell once); a scan is one batch of the grid, so a cell crossed by many beams is
/// updated once per scan (occupied beats free). Holds no per-scan buffers: allocation-free.
/// Thread-compatible.
class LaserInverseModel {
 public:
  /// Throws std::invalid_argument for invalid options.
  explicit LaserInverseModel(const LaserModelOptions& options);

  /// Inserts a scan that passed validate_laser_scan(), seen from `ego_pose_in_world` at the
  /// scan's stamp. Allocation-free.
  LaserUpdateStats insert(const LaserScan& scan, const Pose2& ego_pose_in_world,
                          OccupancyGrid& grid) const;

  const LaserModelOptions& options() const { return options_; }

 private:
  LaserModelOptions options_;
  LogOdds hit_delta_ = 0;
  LogOdds miss_delta_ = 0;
};

}  // namespace pfs
