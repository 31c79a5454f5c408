// Offline fidelity of the whole pipeline on a scene: Simulator -> MapPipeline, the class pfsd
// itself runs (measurements in stamp order once ego-motion covers them, a map per radar scan, the
// map placed with the odometry pose at its stamp) but with no DDS and as fast as the machine
// allows, scored against the simulator's ground truth exactly like the end-to-end
// test scores the maps it receives. For tuning sensor models and scenes in seconds.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include <opencv2/core.hpp>

#include "pfs/extract/extractor.hpp"
#include "pfs/grid_view.hpp"
#include "pfs/mapping/grid_mapper.hpp"
#include "pfs/pfs_map.hpp"
#include "pfs/sim/scenario.hpp"

namespace pfs::sim {

struct FidelityOptions {
  GridMapperOptions mapping;      ///< pfsd's defaults unless changed
  ExtractorOptions extractor;     ///< pfsd's defaults unless changed
  std::uint64_t seed = 1;         ///< the simulator's seed
  std::size_t vehicle_index = 0;  ///< the vehicle of a multi-vehicle scene that maps and is scored
  double max_ego_wait_s = 0.05;   ///< pfsd's pipeline.max_ego_wait_s (MapPipelineOptions)
  double scan_timeout_s = 0.5;    ///< pfsd's pipeline.radar_timeout_s (MapPipelineOptions)
  double max_map_rate_hz = 100.0; ///< pfsd's pipeline.max_map_rate_hz (MapPipelineOptions)
  double duration_s = 10.0;       ///< simulated time (capped at the scene's duration)
  /// Score the map of the last radar scan at or before each of these times [s]; the map of the
  /// last scan within duration_s is always scored (that is what the end-to-end test scores).
  std::vector<double> score_times_s;
  /// Scoring window: square, world-aligned, centred on the true ego position (the e2e test's).
  int window_cells = 500;
  double window_resolution_m = 0.16;
};

/// One scored map. Cells of the scoring window.
struct FidelityScore {
  double time_s = 0.0;               ///< scenario time of the map's radar scan
  double iou = 0.0;                  ///< |PFS ∩ truth| / |PFS ∪ truth|; 1 when both are empty
  std::int64_t both_cells = 0;       ///< free in the map and in the ground truth
  std::int64_t false_free_cells = 0; ///< free in the map, not in the ground truth
  std::int64_t missed_free_cells = 0;///< free in the ground truth, not in the map
  bool map_empty = false;            ///< the extractor found no segment ahead
};

/// What a scored frame looked like, for pictures and diagnosis. Valid during the callback only.
struct FidelityFrame {
  const FidelityScore& score;
  const cv::Mat& truth;        ///< CV_8U 255 = reachable free (ground truth), window layout
  const cv::Mat& pfs_free;     ///< CV_8U 255 = inside the PFS map, window layout
  const cv::Mat& grid_free;    ///< CV_32F free probability of the mapper's grid (its own layout)
  const GridView& grid_view;   ///< the grid's geometry (odometry world frame)
  const PfsMap& map_in_truth_world;  ///< the map placed in the simulator's world
  Vec2 window_origin_m;        ///< lower-left corner of the window in the simulator's world
};

struct FidelityResult {
  int radar_scans = 0;        ///< inserted
  int disparity_images = 0;   ///< inserted
  int maps = 0;               ///< extracted (one per radar scan, within max_map_rate_hz)
  int rejected = 0;           ///< measurements the mapper refused
  std::vector<FidelityScore> scores;  ///< in time order; the last one is the final map
  const FidelityScore& last() const { return scores.back(); }
  double mean_iou() const;
};

/// Runs the scene. Throws std::invalid_argument for invalid options or scene (as the simulator,
/// mapper and extractor do). `on_frame`, when set, sees each scored frame.
FidelityResult evaluate_scene(const Scenario& scenario, const FidelityOptions& options,
                              const std::function<void(const FidelityFrame&)>& on_frame = {});

/// The e2e test's score of one map: `map` is expressed in the ego frame at its stamp, which is
/// placed at `truth_ego_pose` in the simulator's world; `truth` is the ground truth on a window
/// of `window_cells` at `resolution_m` whose lower-left corner is `window_origin_m` (world
/// aligned). Writes the map's free raster into `pfs_free`.
FidelityScore score_map(const PfsMap& map_in_ego, const Pose2& truth_ego_pose,
                        const cv::Mat& truth, const Vec2& window_origin_m, double resolution_m,
                        cv::Mat& pfs_free, PfsMap& map_in_truth_world);

}  // namespace pfs::sim
