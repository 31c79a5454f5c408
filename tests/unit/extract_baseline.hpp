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

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "extract_test_grids.hpp"
#include "pfs/bspline.hpp"
#include "pfs/pfs_map.hpp"

namespace pfs::baseline {

/// Outer contour of `relevant` (CV_8U, 255 = relevant) through cell centres, `samples` points
/// spread by arc length, one least-squares solve for `control_points` of a closed uniform
/// degree-2 B-spline (parameter = arc length); the `circles` largest holes of that contour as
/// their smallest enclosing circles (radius + half a cell diagonal, so whole cells are covered).
inline PfsMap least_squares_with_circles(const cv::Mat& relevant, const testgrids::TestGrid& g,
                                         int control_points = 70, int circles = 5,
                                         int samples = 600) {
  PfsMap map;
  map.degree = 2;
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Vec4i> hierarchy;
  cv::Mat scratch = relevant.clone();
  cv::findContours(scratch, contours, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_NONE);
  int outer = -1;
  double outer_area = -1.0;
  for (std::size_t i = 0; i < contours.size(); ++i) {
    if (hierarchy[i][3] >= 0) continue;
    const double a = std::fabs(cv::contourArea(contours[i]));
    if (a > outer_area) outer_area = a, outer = static_cast<int>(i);
  }
  if (outer < 0) return map;
  auto metres = [&](cv::Point2f p) {
    return Vec2(g.origin.x() + (p.x + 0.5) * g.res, g.origin.y() + (p.y + 0.5) * g.res);
  };
  const std::vector<cv::Point>& c = contours[static_cast<std::size_t>(outer)];
  std::vector<double> arc(c.size() + 1, 0.0);
  for (std::size_t i = 1; i <= c.size(); ++i)
    arc[i] = arc[i - 1] + (metres(c[i % c.size()]) - metres(c[i - 1])).norm();
  const int n = control_points;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(samples, n);
  Eigen::MatrixXd b(samples, 2);
  std::size_t j = 0;
  for (int k = 0; k < samples; ++k) {
    const double s = arc.back() * k / samples;
    while (j + 2 < arc.size() && arc[j + 1] <= s) ++j;
    const double f = arc[j + 1] > arc[j] ? (s - arc[j]) / (arc[j + 1] - arc[j]) : 0.0;
    const Vec2 p = metres(c[j]) * (1 - f) + metres(c[(j + 1) % c.size()]) * f;
    const double t = static_cast<double>(n) * k / samples;
    const int seg = static_cast<int>(t);
    const auto w = uniform_bspline_basis(2, t - seg);
    for (int q = 0; q < 3; ++q) A(k, (seg + q) % n) += w[static_cast<std::size_t>(q)];
    b(k, 0) = p.x();
    b(k, 1) = p.y();
  }
  const Eigen::MatrixXd x = (A.transpose() * A).ldlt().solve(A.transpose() * b);
  for (int i = 0; i < n; ++i) {
    map.control_points.emplace_back(x(i, 0), x(i, 1));
    map.attributes.push_back(BoundaryAttribute::kObstacle);
  }
  std::vector<std::pair<double, std::size_t>> holes;  // (cells, contour index)
  for (std::size_t i = 0; i < contours.size(); ++i) {
    if (hierarchy[i][3] == outer)
      holes.emplace_back(std::fabs(cv::contourArea(contours[i])) +
                             static_cast<double>(contours[i].size()),
                         i);
  }
  std::sort(holes.rbegin(), holes.rend());
  for (std::size_t q = 0; q < holes.size() && static_cast<int>(q) < circles; ++q) {
    cv::Point2f centre;
    float radius = 0.0f;
    cv::minEnclosingCircle(contours[holes[q].second], centre, radius);
    map.primitives.push_back(Primitive::circle(metres(centre), (radius + 0.71) * g.res));
  }
  return map;
}

}  // namespace pfs::baseline
