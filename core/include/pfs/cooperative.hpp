// The cooperative map (issue #20, docs/v2v.md "Fusion"): maps received from other vehicles,
// placed in the ego's odometry frame, enter a copy of the ego grid as a weaker, ageing
// measurement, and the extractor makes a second PFS map from it beside the ego map (which stays
// ego-only).
//
// Per received map, with weight w = exp(-age / age_time_constant_s) / (1 + (sigma / sigma_ref)^2)
// (0 beyond max_age_s or max_sigma_m):
// - free: cells whose centre is inside the received free region by at least
//   margin_sigmas * (sigma_position + sigma_yaw * r) (r: the map's extent, so a heading error
//   cannot push the region over a wall) gain w * free_log_odds;
// - obstacle: cells on the region's obstacle stretches gain w * obstacle_log_odds of occupied
//   evidence, also where the ego grid sees them free (occupied evidence only makes the
//   cooperative map more cautious: it never touches the ego map);
// - unknown stretches and primitives (often moving vehicles, the ego among them) add nothing,
//   nor does anything within ego_clearance_m of the ego.
// A cell the ego grid sees as occupied (free probability below ego_occupied_below) is never
// changed by a received map: received free space never overrides the ego's own obstacle. And a
// free cell inside neither the ego map nor a received region is made unknown in the fused grid:
// the cooperative map covers at most the union of the maps, so received space cannot join it to
// free space both maps left out (a plaza the ego sees across bollards it cannot pass).
//
// core/: no DDS, no files. Thread-compatible: one instance per thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "pfs/extract/extractor.hpp"
#include "pfs/grid_view.hpp"
#include "pfs/pfs_map.hpp"

namespace pfs {

struct CooperativeOptions {
  /// Log-odds a fresh, exactly placed received free cell adds: 1.4 makes an unknown cell 0.80
  /// free, 0.75 at a placement sigma of 0.5 m and still 0.72 (above the extractor's 0.7) at an
  /// age of 0.3 s, so one received map of a plain GNSS vehicle opens space the ego has not seen.
  double free_log_odds = 1.4;
  /// Log-odds of occupied evidence a fresh received obstacle cell adds.
  double obstacle_log_odds = 1.4;
  double age_time_constant_s = 2.0;   ///< the weight halves every 1.4 s at the default
  double max_age_s = 1.0;             ///< older received maps add nothing
  double sigma_reference_m = 1.0;     ///< the weight halves at this placement uncertainty
  double max_sigma_m = 2.0;           ///< more uncertain placements add nothing
  double margin_sigmas = 2.0;         ///< the free region is shrunk by this many sigmas
  double ego_occupied_below = 0.45;   ///< ego free probability below which a cell is protected
  double ego_clearance_m = 3.0;       ///< nothing received is written this close to the ego
  /// Upper bound of the received maps used per update (the freshest first).
  std::size_t max_maps = 16;
};

/// One received map placed in the ego's odometry frame (its map_pose_in_world there).
struct CooperativeInput {
  std::uint32_t vehicle_id = 0;
  const PfsMap* map = nullptr;
  double age_s = 0.0;
  double sigma_position_m = 0.0;  ///< placement, 1 sigma
  double sigma_yaw_rad = 0.0;
};

struct CooperativeReport {
  std::size_t maps_used = 0;
  std::size_t maps_too_old = 0;
  std::size_t maps_too_uncertain = 0;
  std::size_t cells_free_evidence = 0;      ///< cells that gained free evidence
  std::size_t cells_obstacle_evidence = 0;  ///< cells that gained occupied evidence
  std::size_t cells_protected = 0;  ///< received free, ego occupied: left as the ego has them
  bool extracted = false;           ///< false: no map contributed, the ego map was copied
  double fuse_ms = 0.0;
  double extract_ms = 0.0;
};

class CooperativeMapper {
 public:
  /// Throws std::invalid_argument naming a bad option (non-finite, negative, max_maps 0).
  CooperativeMapper(const CooperativeOptions& options, const ExtractorOptions& extractor);

  /// The cooperative map of one ego cycle: `ego_grid` is the grid the ego map was extracted from
  /// (odometry frame), `ego_map` that map (map frame, its stamp and map_pose_in_world = the ego
  /// pose). Returns the cooperative map in the same map frame, with the same stamp and pose;
  /// when no received map contributes it is a copy of `ego_map`.
  const PfsMap& update(const GridView& ego_grid, const PfsMap& ego_map,
                       std::span<const CooperativeInput> received,
                       CooperativeReport* report = nullptr);

  /// The fused grid of the last update (odometry frame); empty before the first.
  GridView fused() const;
  const CooperativeOptions& options() const { return options_; }

 private:
  bool fuse(const GridView& ego, const PfsMap& ego_map, const Pose2& ego_pose,
            std::span<const CooperativeInput> received, CooperativeReport& report);

  CooperativeOptions options_;
  Extractor extractor_;
  cv::Mat fused_;     // CV_32F free probabilities
  cv::Mat log_odds_;  // CV_32F evidence added by received maps
  cv::Mat mask_;      // CV_8U scratch
  cv::Mat union_;     // CV_8U: inside the ego map or a received region (255)
  PfsMap ego_in_odom_;
  std::vector<const CooperativeInput*> order_;
  cv::Mat dist_;      // CV_32F scratch
  GridView fused_view_;
  PfsMap out_;
};

}  // namespace pfs
