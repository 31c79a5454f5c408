// Ground truth for scoring maps: which part of the world the sensors have seen so far, and from
// that the free space the vehicle can actually reach, rasterised onto a caller's grid window.
#pragma once

#include <opencv2/core.hpp>
#include <span>

#include "pfs/sim/scenario.hpp"
#include "pfs/sim/scene_geometry.hpp"
#include "pfs/types.hpp"

namespace pfs::sim {

/// A grid window, laid out like GridView: cell (col, row) covers
/// [origin + col*res, origin + (col+1)*res) x [origin + row*res, origin + (row+1)*res) in the
/// grid's frame, whose pose in the world is frame_in_world; row 0 is at the origin, rows grow +y.
struct GridGeometry {
  int width = 0;
  int height = 0;
  double resolution_m = 0.16;
  Vec2 origin_m = Vec2::Zero();
  Pose2 frame_in_world;
};

/// Cells of the world seen by at least one sensor so far (up to the first obstacle along each
/// ray, or the sensor's range). A world-frame raster; thread-compatible.
class CoverageMap {
 public:
  /// Covers [min_corner, max_corner] at `resolution_m`; the resolution is doubled until the
  /// raster has at most 2^25 cells, so a long route cannot exhaust memory. Throws
  /// std::invalid_argument for a non-positive resolution or an empty or non-finite box.
  CoverageMap(const Vec2& min_corner_m, const Vec2& max_corner_m, double resolution_m);

  /// Marks the fan from `apex` through consecutive `ends` (a star-shaped polygon) as seen.
  /// Points outside the raster are clipped. Allocates nothing.
  void mark_fan(const Vec2& apex_m, std::span<const Vec2> ends_m);
  /// Marks the band between neighbouring rays' stretches [near_i, far_i]: for rays i and i + 1
  /// the quad near_i, far_i, far_i+1, near_i+1. A ray without a stretch has non-finite points
  /// and bounds no quad. Allocates nothing.
  void mark_band(std::span<const Vec2> near_m, std::span<const Vec2> far_m);
  bool covered(const Vec2& p_world_m) const;
  double resolution_m() const { return resolution_m_; }
  /// Seen area [m^2].
  double covered_area_m2() const;
  void clear() { cells_.setTo(0); }

 private:
  void fill_triangle(const Vec2& a_cells, const Vec2& b_cells, const Vec2& c_cells);

  cv::Mat cells_;  // CV_8U, row 0 at min y, 255 = seen
  Vec2 min_m_;
  double resolution_m_;
};

/// Options of the reachable-free-space ground truth.
struct GroundTruthOptions {
  double vehicle_half_width_m = 0.925;  ///< radius of the disc the vehicle is modelled as
};

/// Rasterises, into `mask` (resized to geometry.height x geometry.width, CV_8U, rows in +y like
/// GridView), 255 for every cell that is (a) seen by a sensor, (b) not covered by any object's
/// footprint at time t_s, and (c) reachable from the vehicle: inside the union of discs of
/// vehicle_half_width_m whose centres lie in free space and connect to the vehicle's position
/// through such discs (erosion by the disc, the connected part holding the vehicle, dilation
/// back, intersected with free space). The vehicle's own footprint counts as seen and free.
/// Cells outside the window count as not free. Throws std::invalid_argument for a bad geometry.
void reachable_free_space(const SceneGeometry& geometry_at_t, const CoverageMap& coverage,
                          const Pose2& ego_pose_in_world, const VehicleFootprint& vehicle,
                          const GroundTruthOptions& options, const GridGeometry& grid,
                          cv::Mat& mask);

/// Rasterises the footprints of all objects (moving ones at geometry_at_t's time) into `mask`
/// (CV_8U, 255 = occupied), same layout as reachable_free_space.
void occupancy_mask(const SceneGeometry& geometry_at_t, const GridGeometry& grid, cv::Mat& mask);

}  // namespace pfs::sim
