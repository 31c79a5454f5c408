// PFS extraction: from an occupancy grid (free probabilities) to a Parametric Free Space map, the
// algorithm of Schreier, Willert, Adamy (IEEE IV 2013), section III-B and Fig. 3.
//
// CONTRACT shared with service/ (pfs extract, pfsd): field and function names below are used
// there. New options may be added; rename nothing without updating service/.
#pragma once

#include <array>
#include <memory>
#include <string>

#include <opencv2/core/mat.hpp>

#include "pfs/grid_view.hpp"
#include "pfs/pfs_map.hpp"
#include "pfs/types.hpp"

namespace pfs {

/// Typed options of the extractor. Defaults are the paper's Table II where it gives a value.
struct ExtractorOptions {
  int median_kernel = 3;             ///< median filter size in cells: 1 (off), 3 or 5
  double free_threshold = 0.7;       ///< a cell is free when its free probability >= this
  double vehicle_radius_m = 1.1;     ///< structuring-element (disc) radius: half vehicle width
  int control_points = 70;           ///< B-spline control points
  int degree = 2;                    ///< B-spline degree (the paper's "order 3")
  int max_primitives = 5;            ///< circles / oriented rectangles for inner objects
  double selection_ray_length_m = 15.0;   ///< virtual rays cast ahead to pick the segment
  double selection_ray_spread_rad = 0.6;  ///< full angular spread of those rays
  int selection_ray_count = 9;            ///< number of those rays
  double attribution_ray_length_m = 2.0;  ///< rays cast outward from the curve for attributes
  bool tracking = true;              ///< recursive estimation over frames (information filter)

  // --- Added by the extraction implementation (all have YAML keys of the same name). ---
  /// A cell is occupied when its free probability <= this: it blocks selection rays, makes a
  /// boundary span "obstacle" and is what the curve is pushed off (conservative fit).
  double occupied_threshold = 0.3;
  /// Consistency check: an eroded segment smaller than this (in m^2 of vehicle-centre positions)
  /// is not accepted as the segment ahead.
  double min_segment_area_m2 = 0.5;
  /// Share (0..1) of the control points placed by turning angle rather than by arc length.
  double spline_curvature_share = 0.5;
  /// Fit iterations (least squares + foot-point re-parameterisation + conservative push).
  int spline_fit_iterations = 4;
  /// Upper bound on the boundary samples used by the fit (the traced boundary is subsampled).
  int max_fit_samples = 600;
  /// Weight in (0, 1] of the previous frame's information after prediction (1 = no forgetting).
  double tracking_forgetting = 0.5;
  /// Objects surrounded by free space that get no primitive are folded into the outer boundary
  /// by a keyhole cut; those of at most this area (m^2: trees, posts, unobserved patches) are
  /// instead left inside the curve, smallest first, within `absorbed_occupied_fraction`
  /// (docs/extraction.md, "Absorbing small objects"). 0 keeps every object out.
  double max_absorbed_hole_area_m2 = 4.0;
  /// Budget of absorbed objects: their occupied cells at most this share of the relevant free
  /// space's cells (0 absorbs none, and so keeps every occupied cell of an object out).
  double absorbed_occupied_fraction = 0.0015;
  /// true: the curve is kept off cells the grid has not seen as free (neither free after the
  /// median nor occupied: unobserved cells, the gaps between sparse rays) as it is kept off
  /// occupied cells, so the map does not claim unknown space as free (issue #19: on the real
  /// campus windows unknown inside drops from 0.85 % to 0.40 % at worst, mean IoU -0.004).
  /// Off by default: on the simulated radar scenes, whose unknown edge is the sensors' coverage,
  /// it costs 0.012 IoU against the ground truth (docs/extraction.md, "Real validation set").
  bool keep_out_of_unknown = false;
};

/// Per-stage wall time of one extraction, in microseconds.
struct ExtractionTiming {
  enum Stage : int {
    kMedian = 0,
    kThreshold,
    kErosion,
    kComponents,
    kSelection,
    kDilation,
    kTracing,
    kPrimitives,
    kSpline,
    kAttribution,
    kStageCount
  };
  std::array<double, kStageCount> stage_us{};
  double total_us = 0.0;

  static const char* stage_name(int stage);  ///< "median", "threshold", ... (JSON keys)
};

/// Result of one extraction. `map` is expressed in the grid's frame (map_pose_in_world is left
/// as the identity; the caller sets stamp and pose when it knows them).
struct ExtractionResult {
  PfsMap map;
  ExtractionTiming timing;
  bool segment_found = false;  ///< false: no free segment ahead, `map` is empty
  std::string message;         ///< why the map is empty, or "" when it is not
};

/// Extracts PFS maps frame after frame. Buffers are sized on the first frame of a given grid
/// size and reused: once warmed up, extract() allocates nothing.
/// Thread-compatible: one instance per thread.
class Extractor {
 public:
  /// Throws std::invalid_argument naming the option when an option is out of range.
  explicit Extractor(const ExtractorOptions& options);
  ~Extractor();
  Extractor(const Extractor&) = delete;
  Extractor& operator=(const Extractor&) = delete;

  /// One frame. `ego_in_grid` is the vehicle pose (rear-axle centre, heading) in the grid's
  /// frame. With options.tracking, the spline is estimated recursively: the previous estimate is
  /// predicted by the ego motion since the previous call and updated with this frame's boundary.
  /// Throws std::invalid_argument for an invalid grid view (null data, non-positive size or
  /// resolution, stride < width) or an ego pose outside the grid.
  const ExtractionResult& extract(const GridView& grid, const Pose2& ego_in_grid);

  /// Same, for a grid frame that moved since the previous call: `previous_frame_in_current` is
  /// the pose of the previous call's grid frame expressed in this call's grid frame (e.g. the
  /// inverse of the vehicle's CTRV motion for a vehicle-fixed grid). The tracked control points
  /// are moved with it before the update. The two-argument overload assumes a frame in which the
  /// world is static (identity).
  const ExtractionResult& extract(const GridView& grid, const Pose2& ego_in_grid,
                                  const Pose2& previous_frame_in_current);

  /// The relevant free space of the last frame: CV_8U, grid.height x grid.width, row 0 = the
  /// grid's row 0, 255 = relevant free (the selected segment after dilation, within the free
  /// cells), 0 otherwise. Empty before the first frame. Built on demand (not in the timing).
  const cv::Mat& relevant_free_mask() const;

  /// Forgets the tracked state (the next frame starts from scratch).
  void reset();

  const ExtractorOptions& options() const;
  /// Replaces the options (e.g. on reload); resets tracking. Throws like the constructor.
  void set_options(const ExtractorOptions& options);
  /// Changes only `control_points`, from the next frame on (for a rate controller: pfsd's
  /// v2v.fit_to_sample). Only the fit's n-sized buffers are re-sized, and the tracked curve is
  /// forgotten (it has the old number of control points). Throws like validate().
  void set_control_points(int control_points);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Throws std::invalid_argument naming the first invalid option.
void validate(const ExtractorOptions& options);

/// Constant Turn Rate and Velocity motion of the vehicle over dt_s: the pose at the end
/// expressed in the vehicle frame at the start.
Pose2 ctrv_motion(double speed_mps, double yaw_rate_radps, double dt_s);

}  // namespace pfs
