// The mapping front end: ego-motion buffer + occupancy grid + radar, stereo and laser inverse
// models.
// Every measurement is validated, placed with the ego pose at its own stamp, and fused into the
// same log-odds grid (independent evidence adds up: agreement strengthens, conflict cancels).
#pragma once

#include <cstdint>
#include <optional>

#include "pfs/mapping/ego_motion.hpp"
#include "pfs/mapping/ground_plane.hpp"
#include "pfs/mapping/laser_model.hpp"
#include "pfs/mapping/occupancy_grid.hpp"
#include "pfs/mapping/radar_model.hpp"
#include "pfs/mapping/sample_validation.hpp"
#include "pfs/mapping/stereo_model.hpp"

namespace pfs {

struct GridMapperOptions {
  OccupancyGridOptions grid;
  EgoMotionOptions ego_motion;
  RadarModelOptions radar;
  StereoModelOptions stereo;
  LaserModelOptions laser;
  SampleLimits limits;
  GroundPlaneOptions ground_plane;  ///< the stereo camera's road plane from its images

  /// Throws std::invalid_argument naming the field (prefixed with the section, e.g.
  /// "grid.resolution_m").
  void validate() const;
};

/// Result of one measurement update.
struct MapperUpdate {
  SampleError error = SampleError::kNone;  ///< kNone = inserted
  int cells_changed = 0;
  int detections_moving = 0;  ///< radar only
  int beams_no_return = 0;    ///< laser only: beams at or beyond range_max, or +inf
  int beams_discarded = 0;    ///< laser only: NaN, -inf or below range_min readings
  std::int64_t footprint_cells = 0;  ///< radar only: RadarUpdateStats::footprint_cells
  bool ok() const { return error == SampleError::kNone; }
};

/// Owns the grid and everything that writes to it. Call in stamp order (the daemon's
/// time-ordered queue); a measurement may be at most ego_motion.max_extrapolation_s newer than
/// the latest ego-motion sample (its pose is then extrapolated, see EgoMotionBuffer::pose_at).
/// The grid recentres on the ego pose of each measurement not older than the last one.
/// Allocation-free once warmed up (after the first image of the largest size).
/// Thread-compatible: one pipeline thread owns it.
class GridMapper {
 public:
  explicit GridMapper(const GridMapperOptions& options, const Pose2& start_pose = {});

  SampleError add_ego_motion(const EgoMotion& sample,
                             std::optional<StampNs> now_ns = std::nullopt);
  MapperUpdate insert_radar(const RadarScan& scan);
  MapperUpdate insert_disparity(const DisparityImage& image);
  MapperUpdate insert_laser(const LaserScan& scan);

  /// Per-reason counts of rejected samples (ego-motion, radar, stereo and laser together; the
  /// caller can count per topic from the return values).
  const SampleErrorCounts& rejected() const { return rejected_; }

  const OccupancyGrid& grid() const { return grid_; }
  OccupancyGrid& grid() { return grid_; }
  const EgoMotionBuffer& ego_motion() const { return ego_; }
  const GridMapperOptions& options() const { return options_; }
  /// The stereo camera's measured road plane (options.ground_plane).
  const GroundPlaneEstimator& ground_plane() const { return ground_; }

 private:
  /// Pose at the stamp, then recentring and decay; error when no pose.
  SampleError prepare(StampNs stamp_ns, EgoPoseResult& pose);
  SampleError reject(SampleError e);

  GridMapperOptions options_;
  EgoMotionBuffer ego_;
  OccupancyGrid grid_;
  RadarInverseModel radar_;
  StereoInverseModel stereo_;
  GroundPlaneEstimator ground_;
  LaserInverseModel laser_;
  SampleErrorCounts rejected_{};
  std::optional<StampNs> last_stamp_ns_;
  std::optional<StampNs> last_decay_stamp_ns_;
};

}  // namespace pfs
