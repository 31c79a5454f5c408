#include "pfs/sim/ground_truth.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace pfs::sim {

namespace {

constexpr int kShift = 3;  // sub-pixel bits for OpenCV drawing
constexpr double kOne = 1 << kShift;
constexpr double kMaxPx = 1.0e6;  // keeps far-away points inside int range after the shift

// Pixel coordinates (x = column, y = row) with OpenCV's pixel centres on integers.
cv::Point to_px(const Vec2& p_local, const Vec2& origin, double res) {
  const double x = std::clamp((p_local.x() - origin.x()) / res - 0.5, -kMaxPx, kMaxPx);
  const double y = std::clamp((p_local.y() - origin.y()) / res - 0.5, -kMaxPx, kMaxPx);
  return {static_cast<int>(std::lround(x * kOne)), static_cast<int>(std::lround(y * kOne))};
}

void check_grid(const GridGeometry& g) {
  if (g.width <= 0 || g.height <= 0 || g.width > 20000 || g.height > 20000)
    throw std::invalid_argument("ground truth: grid size must be within [1, 20000] cells");
  if (!(g.resolution_m > 0.0) || !std::isfinite(g.resolution_m) || !g.origin_m.allFinite() ||
      !is_finite(g.frame_in_world))
    throw std::invalid_argument("ground truth: grid resolution/origin/frame must be finite, res > 0");
}

}  // namespace

CoverageMap::CoverageMap(const Vec2& min_corner_m, const Vec2& max_corner_m, double resolution_m)
    : min_m_(min_corner_m), resolution_m_(resolution_m) {
  if (!(resolution_m > 0.0) || !std::isfinite(resolution_m) || !min_corner_m.allFinite() ||
      !max_corner_m.allFinite() || !(max_corner_m.x() > min_corner_m.x()) ||
      !(max_corner_m.y() > min_corner_m.y()))
    throw std::invalid_argument("coverage: need a finite box and a resolution > 0");
  const Vec2 extent = max_corner_m - min_corner_m;
  while ((extent.x() / resolution_m_) * (extent.y() / resolution_m_) > double(1 << 25)) resolution_m_ *= 2.0;
  const int cols = static_cast<int>(std::ceil(extent.x() / resolution_m_));
  const int rows = static_cast<int>(std::ceil(extent.y() / resolution_m_));
  cells_ = cv::Mat::zeros(rows, cols, CV_8U);
}

void CoverageMap::mark_fan(const Vec2& apex_m, std::span<const Vec2> ends_m) {
  // One triangle per pair of neighbouring rays, filled by scanline at cell centres. OpenCV's
  // polygon fills allocate per call; this runs per scan, so it is written out here.
  const auto cell = [&](const Vec2& p) { return Vec2((p - min_m_) / resolution_m_); };
  const Vec2 apex = cell(apex_m);
  for (std::size_t i = 0; i + 1 < ends_m.size(); ++i) fill_triangle(apex, cell(ends_m[i]), cell(ends_m[i + 1]));
}

void CoverageMap::mark_band(std::span<const Vec2> near_m, std::span<const Vec2> far_m) {
  const auto cell = [&](const Vec2& p) { return Vec2((p - min_m_) / resolution_m_); };
  const std::size_t n = std::min(near_m.size(), far_m.size());
  for (std::size_t i = 0; i + 1 < n; ++i) {
    if (!near_m[i].allFinite() || !far_m[i].allFinite() || !near_m[i + 1].allFinite() ||
        !far_m[i + 1].allFinite())
      continue;
    const Vec2 a = cell(near_m[i]), b = cell(far_m[i]), c = cell(far_m[i + 1]), d = cell(near_m[i + 1]);
    fill_triangle(a, b, c);
    fill_triangle(a, c, d);
  }
}

void CoverageMap::fill_triangle(const Vec2& a, const Vec2& b, const Vec2& c) {
  if (!a.allFinite() || !b.allFinite() || !c.allFinite()) return;
  const double y_lo = std::max(0.0, std::min({a.y(), b.y(), c.y()}));
  const double y_hi = std::min(static_cast<double>(cells_.rows), std::max({a.y(), b.y(), c.y()}));
  const int row_lo = static_cast<int>(std::ceil(y_lo - 0.5));
  const int row_hi = static_cast<int>(std::floor(y_hi - 0.5));
  const Vec2* v[3] = {&a, &b, &c};
  for (int row = std::max(0, row_lo); row <= std::min(cells_.rows - 1, row_hi); ++row) {
    const double y = row + 0.5;
    double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo;
    for (int e = 0; e < 3; ++e) {
      const Vec2& p = *v[e];
      const Vec2& q = *v[(e + 1) % 3];
      if ((y < p.y() && y < q.y()) || (y > p.y() && y > q.y())) continue;
      const double dy = q.y() - p.y();
      if (dy == 0.0) {
        x_lo = std::min({x_lo, p.x(), q.x()});
        x_hi = std::max({x_hi, p.x(), q.x()});
        continue;
      }
      const double x = p.x() + (y - p.y()) / dy * (q.x() - p.x());
      x_lo = std::min(x_lo, x);
      x_hi = std::max(x_hi, x);
    }
    if (!(x_hi >= x_lo)) continue;
    const int col_lo = std::max(0, static_cast<int>(std::ceil(std::max(-1.0, x_lo) - 0.5)));
    const int col_hi = std::min(cells_.cols - 1, static_cast<int>(std::floor(std::min(1e9, x_hi) - 0.5)));
    if (col_hi < col_lo) continue;
    std::uint8_t* out = cells_.ptr<std::uint8_t>(row);
    std::fill(out + col_lo, out + col_hi + 1, std::uint8_t{255});
  }
}

bool CoverageMap::covered(const Vec2& p_world_m) const {
  const double fx = std::floor((p_world_m.x() - min_m_.x()) / resolution_m_);
  const double fy = std::floor((p_world_m.y() - min_m_.y()) / resolution_m_);
  if (!(fx >= 0.0 && fy >= 0.0 && fx < cells_.cols && fy < cells_.rows)) return false;
  return cells_.at<std::uint8_t>(static_cast<int>(fy), static_cast<int>(fx)) != 0;
}

double CoverageMap::covered_area_m2() const {
  return static_cast<double>(cv::countNonZero(cells_)) * resolution_m_ * resolution_m_;
}

void occupancy_mask(const SceneGeometry& geometry_at_t, const GridGeometry& grid, cv::Mat& mask) {
  check_grid(grid);
  mask.create(grid.height, grid.width, CV_8U);
  mask.setTo(0);
  const World& world = geometry_at_t.world();
  const double res = grid.resolution_m;
  const auto px = [&](const Vec2& p_world) {
    return to_px(grid.frame_in_world.inverse_transform(p_world), grid.origin_m, res);
  };
  std::vector<cv::Point> pts;
  for (const auto& p : world.polylines) {
    pts.clear();
    for (const auto& q : p.points_m) pts.push_back(px(q));
    const int thickness = std::max(1, static_cast<int>(std::lround(p.thickness_m / res)));
    cv::polylines(mask, pts, p.closed, cv::Scalar(255), thickness, cv::LINE_8, kShift);
  }
  for (const auto& p : world.polygons) {
    pts.clear();
    for (const auto& q : p.vertices_m) pts.push_back(px(q));
    cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(255), cv::LINE_8, kShift);
  }
  for (const auto& c : world.circles) {
    const int r = static_cast<int>(std::lround(c.radius_m / res * kOne));
    cv::circle(mask, px(c.center_m), r, cv::Scalar(255), cv::FILLED, cv::LINE_8, kShift);
  }
  const auto fill_box = [&](const Vec2& center, double length, double width, double yaw) {
    Vec2 c[4];
    box_corners(center, length, width, yaw, c);
    const cv::Point q[4] = {px(c[0]), px(c[1]), px(c[2]), px(c[3])};
    cv::fillConvexPoly(mask, q, 4, cv::Scalar(255), cv::LINE_8, kShift);
  };
  for (const auto& b : world.boxes) fill_box(b.center_m, b.length_m, b.width_m, b.yaw_rad);
  for (std::size_t m = 0; m < world.movers.size(); ++m) {
    const Pose2& p = geometry_at_t.mover_states()[m].pose;
    fill_box(p.position(), world.movers[m].length_m, world.movers[m].width_m, p.yaw_rad);
  }
  for (std::size_t v = 0; v < geometry_at_t.vehicles().size(); ++v) {
    const Pose2& p = geometry_at_t.mover_states()[world.movers.size() + v].pose;
    const VehicleFootprint& f = geometry_at_t.vehicles()[v].footprint;
    fill_box(p.position(), f.length_m, f.width_m, p.yaw_rad);
  }
}

void reachable_free_space(const SceneGeometry& geometry_at_t, const CoverageMap& coverage,
                          const Pose2& ego_pose_in_world, const VehicleFootprint& vehicle,
                          const GroundTruthOptions& options, const GridGeometry& grid,
                          cv::Mat& mask) {
  check_grid(grid);
  if (!(options.vehicle_half_width_m >= 0.0) || !std::isfinite(options.vehicle_half_width_m))
    throw std::invalid_argument("ground truth: vehicle_half_width_m must be finite and >= 0");
  const double res = grid.resolution_m;

  cv::Mat free_space(grid.height, grid.width, CV_8U);
  for (int row = 0; row < grid.height; ++row) {
    auto* out = free_space.ptr<std::uint8_t>(row);
    for (int col = 0; col < grid.width; ++col) {
      const Vec2 local = grid.origin_m + Vec2((col + 0.5) * res, (row + 0.5) * res);
      out[col] = coverage.covered(grid.frame_in_world.transform(local)) ? 255 : 0;
    }
  }
  // The vehicle stands where it stands: its own footprint is free even though no sensor sees it.
  {
    Vec2 c[4];
    const double center_x = vehicle.length_m * 0.5 - vehicle.rear_overhang_m;
    box_corners(ego_pose_in_world.transform(Vec2(center_x, 0.0)), vehicle.length_m, vehicle.width_m,
                ego_pose_in_world.yaw_rad, c);
    cv::Point q[4];
    for (int i = 0; i < 4; ++i)
      q[i] = to_px(grid.frame_in_world.inverse_transform(c[i]), grid.origin_m, res);
    cv::fillConvexPoly(free_space, q, 4, cv::Scalar(255), cv::LINE_8, kShift);
  }
  cv::Mat occupied;
  occupancy_mask(geometry_at_t, grid, occupied);
  free_space.setTo(0, occupied);

  const int r_cells = static_cast<int>(std::lround(options.vehicle_half_width_m / res));
  const cv::Mat disc = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r_cells + 1, 2 * r_cells + 1));
  cv::Mat centres;
  cv::erode(free_space, centres, disc, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));

  mask.create(grid.height, grid.width, CV_8U);
  mask.setTo(0);
  // Seed: the first admissible disc centre along the vehicle's axis, rear axle to front bumper.
  const int n_probe = 16;
  for (int i = 0; i <= n_probe; ++i) {
    const double x = -vehicle.rear_overhang_m + vehicle.length_m * i / n_probe;
    const Vec2 local = grid.frame_in_world.inverse_transform(ego_pose_in_world.transform(Vec2(x, 0.0)));
    const int col = static_cast<int>(std::floor((local.x() - grid.origin_m.x()) / res));
    const int row = static_cast<int>(std::floor((local.y() - grid.origin_m.y()) / res));
    if (col < 0 || row < 0 || col >= grid.width || row >= grid.height) continue;
    if (centres.at<std::uint8_t>(row, col) != 255) continue;
    cv::floodFill(centres, cv::Point(col, row), cv::Scalar(128), nullptr, cv::Scalar(0), cv::Scalar(0), 8);
    cv::Mat reachable_centres = centres == 128;
    cv::dilate(reachable_centres, mask, disc, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    mask &= free_space;
    return;
  }
}

}  // namespace pfs::sim
