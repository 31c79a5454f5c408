// An evaluator of PFS maps written apart from the extractor (issue #19): the paper's relevant
// free space computed with OpenCV's own morphology, and the region a map claims scored against
// it and against what the grid calls unknown or occupied. The extractor's own
// relevant_free_mask() is not used, so a flaw in its morphology cannot hide in its score.
// Test and tool code (allocates freely); not for the pipeline thread.
#pragma once

#include <vector>

#include <opencv2/core/mat.hpp>

#include "pfs/grid_view.hpp"
#include "pfs/pfs_map.hpp"
#include "pfs/types.hpp"

namespace pfs::eval {

/// The paper's definition of the relevant free space (section III-B): the values of the
/// extractor's defaults, taken separately so the evaluator does not follow a changed default.
struct RelevantFreeSpaceOptions {
  int median_kernel = 3;            ///< 3 x 3 median of the free probabilities
  double free_threshold = 0.7;      ///< free when the median >= this
  double occupied_threshold = 0.3;  ///< occupied when the raw free probability <= this
  double vehicle_radius_m = 1.1;    ///< erosion / dilation by a true disc of this radius
  double ahead_search_m = 15.0;     ///< the component ahead: first eroded cell along the heading
};

/// Cells whose centre lies within radius_cells of the centre cell (dx^2 + dy^2 <= r^2): CV_8U,
/// (2 floor(r) + 1)^2, 1 inside. A true disc, not OpenCV's MORPH_ELLIPSE.
cv::Mat disc_kernel(double radius_cells);

/// The relevant free space of `grid` for a vehicle at `ego` (grid frame): 3 x 3 median,
/// threshold, erosion by the disc (outside the grid is not free), the component that holds the
/// vehicle's cell or else the first one met straight ahead, dilation by the same disc, within
/// the free cells. `out`: CV_8U, grid.height x grid.width, row 0 = grid row 0, 255 = relevant.
/// `free_median` (optional) receives the thresholded median (255 = free). Empty region when no
/// component is found.
void relevant_free_space(const GridView& grid, const Pose2& ego,
                         const RelevantFreeSpaceOptions& options, cv::Mat& out,
                         cv::Mat* free_median = nullptr);

/// A map's region (rasterize_pfs_free: inside the curve minus the primitives, by cell centre)
/// against the relevant free space and the grid.
struct RegionScore {
  double iou = 0.0;  ///< |region ∩ relevant| / |region ∪ relevant|
  double unknown_inside =
      0.0;  ///< region cells neither free (median) nor occupied (raw) / region cells
  double occupied_inside =
      0.0;  ///< region cells occupied (raw <= occupied_threshold) / region cells
  long long region_cells = 0;
  long long relevant_cells = 0;
  long long unknown_cells = 0;
  long long occupied_cells = 0;
};

/// Scores `map` (in the grid's frame). Unknown: the 3 x 3 median is below free_threshold and the
/// raw value above occupied_threshold, i.e. what the paper's thresholding calls not free and the
/// grid does not call occupied (unobserved cells, the gaps between sparse rays).
RegionScore score_region(const PfsMap& map, const GridView& grid, const cv::Mat& relevant,
                         const RelevantFreeSpaceOptions& options);

/// The centre of `cell` (grid column and row, OpenCV's x and y) in the grid's frame [m].
Vec2 cell_centre_m(const GridView& grid, cv::Point2f cell);

/// What the least-squares baselines share: the outer contour of `relevant` through cell
/// centres, `samples` points by arc length, one least-squares solve for a closed uniform
/// degree-2 B-spline of `control_points` (parameter = arc length, every stretch "obstacle"), and
/// the outer contour's holes, largest first (area plus perimeter in cells).
struct ContourSplineFit {
  PfsMap map;
  std::vector<std::vector<cv::Point>> holes;
};
ContourSplineFit least_squares_contour_fit(const cv::Mat& relevant, const GridView& grid,
                                           int control_points, int samples);

/// The bar: the outer contour of `relevant` through cell centres, `samples` points by
/// arc length, one least-squares solve for a closed uniform degree-2 B-spline of
/// `control_points` (parameter = arc length), and the `primitives` largest holes of that contour
/// as minimum-area rectangles of their contours (the region's cells around the hole, so every
/// hole cell lies strictly inside).
PfsMap least_squares_baseline(const cv::Mat& relevant, const GridView& grid,
                              int control_points = 70, int primitives = 5, int samples = 600);

}  // namespace pfs::eval
