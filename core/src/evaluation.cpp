#include "pfs/evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "pfs/bspline.hpp"
#include "pfs/metrics.hpp"

namespace pfs::eval {

cv::Mat disc_kernel(double radius_cells) {
  const int r = static_cast<int>(std::floor(radius_cells + 1e-9));
  cv::Mat k(2 * r + 1, 2 * r + 1, CV_8U, cv::Scalar(0));
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx)
      if (dx * dx + dy * dy <= radius_cells * radius_cells + 1e-9)
        k.at<std::uint8_t>(dy + r, dx + r) = 1;
  return k;
}

namespace {

cv::Mat as_mat(const GridView& g) {
  if (g.free_probability == nullptr || g.width <= 0 || g.height <= 0 || g.stride < g.width ||
      g.resolution_m <= 0.0)
    throw std::invalid_argument("eval: invalid grid view");
  return cv::Mat(g.height, g.width, CV_32F, const_cast<float*>(g.free_probability),
                 static_cast<std::size_t>(g.stride) * sizeof(float));
}

void median_free(const GridView& grid, const RelevantFreeSpaceOptions& o, cv::Mat& free) {
  const cv::Mat raw = as_mat(grid);
  cv::Mat med;
  if (o.median_kernel > 1)
    cv::medianBlur(raw, med, o.median_kernel);
  else
    med = raw;
  free = med >= static_cast<float>(o.free_threshold);  // 255 / 0
}

}  // namespace

void relevant_free_space(const GridView& grid, const Pose2& ego, const RelevantFreeSpaceOptions& o,
                         cv::Mat& out, cv::Mat* free_median) {
  cv::Mat free;
  median_free(grid, o, free);
  if (free_median != nullptr) *free_median = free;
  const cv::Mat disc = disc_kernel(o.vehicle_radius_m / grid.resolution_m);
  cv::Mat eroded;
  // Outside the grid is not free: the vehicle's centre cannot stand where the disc leaves it.
  cv::erode(free, eroded, disc, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::Mat labels;
  cv::connectedComponents(eroded, labels, 4, CV_32S);
  int label = 0;
  const Vec2 dir(std::cos(ego.yaw_rad), std::sin(ego.yaw_rad));
  const double step = 0.5 * grid.resolution_m;
  for (double s = 0.0; s <= o.ahead_search_m && label == 0; s += step) {
    const Vec2 p = ego.position() + s * dir - grid.origin_m;
    const int c = static_cast<int>(std::floor(p.x() / grid.resolution_m));
    const int r = static_cast<int>(std::floor(p.y() / grid.resolution_m));
    if (!grid.contains_cell(c, r)) break;
    label = labels.at<int>(r, c);
  }
  out = cv::Mat(grid.height, grid.width, CV_8U, cv::Scalar(0));
  if (label == 0) return;
  const cv::Mat segment = labels == label;
  cv::Mat dilated;
  cv::dilate(segment, dilated, disc, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::bitwise_and(dilated, free, out);
}

RegionScore score_region(const PfsMap& map, const GridView& grid, const cv::Mat& relevant,
                         const RelevantFreeSpaceOptions& o) {
  if (relevant.rows != grid.height || relevant.cols != grid.width || relevant.type() != CV_8U)
    throw std::invalid_argument("eval: relevant mask does not match the grid");
  cv::Mat region;
  rasterize_pfs_free(map, grid, region);
  cv::Mat free;
  median_free(grid, o, free);
  const cv::Mat raw = as_mat(grid);
  RegionScore s;
  long long both = 0, either = 0;
  for (int r = 0; r < grid.height; ++r) {
    const std::uint8_t* in = region.ptr<std::uint8_t>(r);
    const std::uint8_t* rel = relevant.ptr<std::uint8_t>(r);
    const std::uint8_t* fr = free.ptr<std::uint8_t>(r);
    const float* v = raw.ptr<float>(r);
    for (int c = 0; c < grid.width; ++c) {
      const bool a = in[c] != 0, b = rel[c] != 0;
      both += a && b;
      either += a || b;
      s.relevant_cells += b;
      if (!a) continue;
      ++s.region_cells;
      const bool occupied = v[c] <= static_cast<float>(o.occupied_threshold);
      s.occupied_cells += occupied;
      s.unknown_cells += !occupied && fr[c] == 0;
    }
  }
  s.iou = either == 0 ? 1.0 : static_cast<double>(both) / static_cast<double>(either);
  const double n = static_cast<double>(std::max(1LL, s.region_cells));
  s.unknown_inside = static_cast<double>(s.unknown_cells) / n;
  s.occupied_inside = static_cast<double>(s.occupied_cells) / n;
  return s;
}

Vec2 cell_centre_m(const GridView& grid, cv::Point2f cell) {
  return Vec2(grid.origin_m.x() + (cell.x + 0.5) * grid.resolution_m,
              grid.origin_m.y() + (cell.y + 0.5) * grid.resolution_m);
}

ContourSplineFit least_squares_contour_fit(const cv::Mat& relevant, const GridView& grid,
                                           int control_points, int samples) {
  ContourSplineFit fit;
  PfsMap& map = fit.map;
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
  if (outer < 0) return fit;
  auto metres = [&](cv::Point2f p) { return cell_centre_m(grid, p); };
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
  std::vector<std::pair<double, std::size_t>> holes;  // (area in cells, contour index)
  for (std::size_t i = 0; i < contours.size(); ++i)
    if (hierarchy[i][3] == outer)
      holes.emplace_back(
          std::fabs(cv::contourArea(contours[i])) + static_cast<double>(contours[i].size()), i);
  std::sort(holes.rbegin(), holes.rend());
  for (const auto& h : holes) fit.holes.push_back(std::move(contours[h.second]));
  return fit;
}

PfsMap least_squares_baseline(const cv::Mat& relevant, const GridView& grid, int control_points,
                              int primitives, int samples) {
  ContourSplineFit fit = least_squares_contour_fit(relevant, grid, control_points, samples);
  const double res = grid.resolution_m;
  for (std::size_t q = 0; q < fit.holes.size() && static_cast<int>(q) < primitives; ++q) {
    const cv::RotatedRect rr = cv::minAreaRect(fit.holes[q]);
    fit.map.primitives.push_back(Primitive::rectangle(cell_centre_m(grid, rr.center),
                                                      rr.size.width * res, rr.size.height * res,
                                                      rr.angle * M_PI / 180.0));
  }
  return std::move(fit.map);
}

}  // namespace pfs::eval
