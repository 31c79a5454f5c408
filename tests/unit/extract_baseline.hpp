// The issue's reference for extraction fidelity: "a straightforward least-squares spline fit
// with five enclosing circles" (said to reach a mean IoU of about 0.88 on the issue's real
// outdoor grids). Built here from the same relevant free space the extractor selects, so both
// are scored with the same metric on the same grids (docs/extraction.md, "Against the issue's
// reference"). Test code only: it allocates freely and knows nothing of tracking or pushes.
#pragma once

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "extract_test_grids.hpp"
#include "pfs/evaluation.hpp"
#include "pfs/pfs_map.hpp"

namespace pfs::baseline {

/// Outer contour of `relevant` (CV_8U, 255 = relevant) through cell centres, `samples` points
/// spread by arc length, one least-squares solve for `control_points` of a closed uniform
/// degree-2 B-spline (parameter = arc length); the `circles` largest holes of that contour as
/// their smallest enclosing circles (radius + half a cell diagonal, so whole cells are covered).
inline PfsMap least_squares_with_circles(const cv::Mat& relevant, const testgrids::TestGrid& g,
                                         int control_points = 70, int circles = 5,
                                         int samples = 600) {
  // The curve and the holes as the real-grid evaluator's baseline makes them (pfs/evaluation).
  eval::ContourSplineFit fit = eval::least_squares_contour_fit(relevant, g.view(), control_points,
                                                               samples);
  for (std::size_t q = 0; q < fit.holes.size() && static_cast<int>(q) < circles; ++q) {
    cv::Point2f centre;
    float radius = 0.0f;
    cv::minEnclosingCircle(fit.holes[q], centre, radius);
    fit.map.primitives.push_back(
        Primitive::circle(eval::cell_centre_m(g.view(), centre), (radius + 0.71) * g.res));
  }
  return std::move(fit.map);
}

}  // namespace pfs::baseline
