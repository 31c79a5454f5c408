// Offline evaluation of V2V maps on a multi-vehicle scene (issue #20 part 6): every vehicle runs
// the pipeline pfsd runs (Simulator -> MapPipeline with its global pose), sends each map as a V2V
// sample of format 5 (at most max_rate_hz per vehicle, its shared-frame pose in WGS84), and the
// ego (vehicle 0) decodes, places (place_received_map) and fuses (CooperativeMapper) them, as
// pfsd does, without DDS and as fast as the machine allows. Scored against the simulator's truth:
//
// - placement error of each received map: the largest distance, over its control points, between
//   where the ego placed them and where they truly are (the sender's true pose at the map stamp,
//   brought into the ego's odometry frame through the ego's true pose and odometry pose);
// - the ego map and the cooperative map against the ground truth of all vehicles (the union of
//   each vehicle's reachable free space, seen by its own sensors): IoU, coverage, and the area
//   wrongly inside (free in the map, not free in that truth); and the ego map against the ego's
//   own truth.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include <opencv2/core.hpp>

#include "pfs/cooperative.hpp"
#include "pfs/geo.hpp"
#include "pfs/pipeline/map_pipeline.hpp"
#include "pfs/sim/scenario.hpp"
#include "pfs/v2v_placement.hpp"

namespace pfs::sim {

struct CooperativeEvalOptions {
  MapPipelineOptions pipeline;        ///< every vehicle's (pfsd's defaults unless changed)
  CooperativeOptions cooperative;
  PlacementLimits placement;
  std::uint64_t seed = 1;
  double duration_s = 1e9;            ///< capped at the scene's
  double max_rate_hz = 10.0;          ///< V2V samples per vehicle and second (pfsd's default)
  double score_period_s = 0.5;        ///< the ego's maps are scored at most this often
  int window_cells = 500;             ///< scoring window, square, world aligned, on the ego
  double window_resolution_m = 0.16;
};

struct MapScore {
  double iou = 0.0;
  double coverage = 0.0;              ///< |map ∩ truth| / |truth|
  double wrong_inside_m2 = 0.0;       ///< free in the map, not in the truth
};

struct CooperativeFrameScore {
  double time_s = 0.0;
  MapScore ego_vs_own;                ///< the ego map against the ego's own truth
  MapScore ego_vs_all;                ///< the ego map against every vehicle's truth
  MapScore cooperative_vs_all;
  int received_maps = 0;              ///< placed maps that entered the fusion
  /// Ego cells the ego grid sees occupied (below ego_occupied_below) that the fused grid has
  /// freer than the ego grid: must be 0.
  std::int64_t ego_occupied_freed = 0;
};

struct CooperativeEvalResult {
  std::vector<CooperativeFrameScore> frames;
  std::vector<double> placement_errors_m;  ///< one per placed sample
  std::vector<double> placement_sigmas_m;  ///< the placement's own 1-sigma, same order
  std::int64_t samples_sent = 0;
  std::int64_t samples_placed = 0;
  std::int64_t samples_refused = 0;       ///< by place_received_map (reasons in refusals)
  std::vector<std::int64_t> refusals;     ///< per SampleError value (kSampleErrorCount)
  double placement_p50_m() const;
  double placement_p95_m() const;
};

/// One scored frame, for pictures. Valid during the callback only.
struct CooperativeFrame {
  const CooperativeFrameScore& score;
  const cv::Mat& truth_all;         ///< CV_8U, 255 = free in some vehicle's truth (window)
  const cv::Mat& ego_free;          ///< CV_8U raster of the ego map (window)
  const cv::Mat& cooperative_free;  ///< CV_8U raster of the cooperative map (window)
  /// Placed received maps in the simulator's world frame (for drawing).
  const std::vector<PfsMap>& received_in_world;
  const PfsMap& ego_in_world;
  const PfsMap& cooperative_in_world;
  Vec2 window_origin_m;
  double resolution_m;
  /// The fused grid (the ego's odometry frame; the ego grid when nothing was fused) and the
  /// cooperative map in that frame.
  const GridView& fused_grid;
  const PfsMap& cooperative_in_odom;
};

/// Runs the scene (at least two vehicles, with global poses and a shared_frame origin). Throws
/// std::invalid_argument for a scene that has not.
CooperativeEvalResult evaluate_cooperative(
    const Scenario& scenario, const CooperativeEvalOptions& options,
    const std::function<void(const CooperativeFrame&)>& on_frame = {});

}  // namespace pfs::sim
