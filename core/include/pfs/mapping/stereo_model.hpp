// Inverse sensor model of a stereo camera: disparity -> 3-D points in the vehicle frame; points
// in a height band are obstacles, ground points are free, and each image column's ray is free
// up to its first obstacle.
#pragma once

#include <cstdint>
#include <vector>

#include "pfs/mapping/occupancy_grid.hpp"
#include "pfs/sensor_data.hpp"

namespace pfs {

struct StereoModelOptions {
  double hit_probability = 0.7;    ///< occupancy probability of an obstacle cell, (0.5, 1)
  double miss_probability = 0.4;   ///< occupancy probability of a free cell, (0, 0.5)
  double ground_tolerance_m = 0.15;    ///< |height| <= this: ground
  double obstacle_min_height_m = 0.25; ///< heights in [min, max]: obstacle
  double obstacle_max_height_m = 2.5;  ///< above: overhanging (bridges, branches), ignored
  double min_depth_m = 0.5;        ///< points nearer along the optical axis are skipped
  double max_depth_m = 40.0;       ///< points farther are skipped (depth too uncertain)
  double disparity_sigma_px = 0.25;   ///< 1-sigma disparity noise -> sigma_z = z^2/(f b) sigma_d
  double free_margin_sigma = 2.0;  ///< a column's free ray stops this many sigma_z before
                                   ///< its first obstacle
  int pixel_step = 1;              ///< use every n-th pixel in u and v (1 = all)

  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

struct StereoUpdateStats {
  int points_valid = 0;       ///< valid disparities within the depth limits
  int points_obstacle = 0;
  int points_ground = 0;
  int columns_with_obstacle = 0;
  int cells_changed = 0;
};

/// Stereo inverse sensor model. The per-row and per-column ray directions are rebuilt per image
/// from small tables (O(width + height)); the per-pixel work is one division and a few
/// multiply-adds. Buffers grow to the largest image seen, then stay. Thread-compatible.
class StereoInverseModel {
 public:
  StereoInverseModel(const StereoModelOptions& options, const OccupancyGrid& grid);

  /// Inserts an image that passed validate_disparity_image(), taken at `ego_pose_in_world`.
  /// Allocation-free once the buffers fit the image size.
  StereoUpdateStats insert(const DisparityImage& image, const Pose2& ego_pose_in_world,
                           OccupancyGrid& grid) {
    return insert(image, image.mounting, ego_pose_in_world, grid);
  }
  /// The same with the camera at `mounting` instead of the image's own (a measured ground
  /// plane: GroundPlaneEstimator).
  StereoUpdateStats insert(const DisparityImage& image, const MountingPose& mounting,
                           const Pose2& ego_pose_in_world, OccupancyGrid& grid);

  const StereoModelOptions& options() const { return options_; }

 private:
  struct ColumnState {
    float obstacle_dist2 = 0.0f;  ///< squared horizontal distance from the camera, 0 = none
    float obstacle_x = 0.0f, obstacle_y = 0.0f, obstacle_depth = 0.0f;
    float ground_near_dist2 = 0.0f, ground_near_x = 0.0f, ground_near_y = 0.0f;
    float ground_far_dist2 = 0.0f, ground_far_x = 0.0f, ground_far_y = 0.0f;
  };
  void build_hit_lut(double focal_baseline_px_m, double resolution_m);

  StereoModelOptions options_;
  LogOdds miss_delta_ = 0;
  std::vector<float> row_dir_;   ///< per image row: 3 floats (x, y, z) in the world frame
  std::vector<float> col_dir_;   ///< per image column: 3 floats
  std::vector<ColumnState> columns_;
  std::vector<LogOdds> hit_by_depth_;  ///< occupied log-odds by depth bucket
  double hit_lut_focal_baseline_ = -1.0;
  double hit_lut_depth_scale_ = 0.0;   ///< buckets per metre
};

}  // namespace pfs
