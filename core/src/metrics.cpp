#include "pfs/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "pfs/bspline.hpp"

namespace pfs {
namespace {

void check_grid(const GridView& g) {
  if (g.width <= 0 || g.height <= 0 || !(g.resolution_m > 0.0) || !std::isfinite(g.resolution_m)) {
    throw std::invalid_argument("metrics: invalid grid geometry");
  }
}

bool in_primitive(const Primitive& p, const Vec2& q) {
  const Vec2 d = q - p.center_m;
  if (p.kind == Primitive::Kind::kCircle) return d.norm() <= p.radius_m;
  const double c = std::cos(p.yaw_rad), s = std::sin(p.yaw_rad);
  const double u = c * d.x() + s * d.y(), v = -s * d.x() + c * d.y();
  return std::abs(u) <= 0.5 * p.length_m && std::abs(v) <= 0.5 * p.width_m;
}

// Points along the boundary of the PFS free region, spaced below `step_m`: the curve where no
// primitive covers its inner side, and the primitive outlines whose outer side is free (inside
// the curve, as `curve_inside` says per cell, and in no primitive). An outline inside another
// primitive (the shared side of an object split in two) or outside the curve bounds no free
// space, so it is not part of the boundary the distances compare.
void pfs_boundary_points(const PfsMap& map, const GridView& grid, const cv::Mat& curve_inside,
                         double step_m, std::vector<Vec2>& out) {
  out.clear();
  if (map.empty()) return;
  const double probe_m = 2.0 * step_m;
  auto in_no_primitive = [&](const Vec2& q) {
    for (const Primitive& p : map.primitives)
      if (in_primitive(p, q)) return false;
    return true;
  };
  auto free_at = [&](const Vec2& q) {
    const Vec2 c = (q - grid.origin_m) / grid.resolution_m;
    const int x = static_cast<int>(std::floor(c.x())), y = static_cast<int>(std::floor(c.y()));
    if (x < 0 || y < 0 || x >= grid.width || y >= grid.height) return false;
    return curve_inside.at<std::uint8_t>(y, x) != 0 && in_no_primitive(q);
  };
  std::vector<Vec2> poly;
  sample_closed_bspline(map.control_points, map.degree, 16, poly);
  double area2 = 0.0;  // twice the signed area: > 0 counter-clockwise (interior on the left)
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vec2& a = poly[i];
    const Vec2& b = poly[(i + 1) % poly.size()];
    area2 += a.x() * b.y() - b.x() * a.y();
  }
  const double side = area2 >= 0.0 ? 1.0 : -1.0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vec2& a = poly[i];
    const Vec2& b = poly[(i + 1) % poly.size()];
    const double len = (b - a).norm();
    if (len <= 0.0) continue;
    const Vec2 inward = side * Vec2(-(b - a).y(), (b - a).x()) / len;
    const int k = std::max(1, static_cast<int>(std::ceil(len / step_m)));
    for (int j = 0; j < k; ++j) {
      const Vec2 q = a + (b - a) * (double(j) / k);
      if (in_no_primitive(q + probe_m * inward)) out.push_back(q);
    }
  }
  for (const Primitive& p : map.primitives) {
    if (p.kind == Primitive::Kind::kCircle) {
      const int k = std::max(8, static_cast<int>(std::ceil(2 * M_PI * p.radius_m / step_m)));
      for (int j = 0; j < k; ++j) {
        const double a = 2 * M_PI * j / k;
        const Vec2 n(std::cos(a), std::sin(a));
        const Vec2 q = p.center_m + p.radius_m * n;
        if (free_at(q + probe_m * n)) out.push_back(q);
      }
    } else {
      const double c = std::cos(p.yaw_rad), s = std::sin(p.yaw_rad);
      const Vec2 ax(c, s), ay(-s, c);
      // Counter-clockwise, so the outward normal of edge a -> b is on its right.
      const Vec2 corners[4] = {p.center_m + 0.5 * p.length_m * ax + 0.5 * p.width_m * ay,
                               p.center_m - 0.5 * p.length_m * ax + 0.5 * p.width_m * ay,
                               p.center_m - 0.5 * p.length_m * ax - 0.5 * p.width_m * ay,
                               p.center_m + 0.5 * p.length_m * ax - 0.5 * p.width_m * ay};
      for (int e = 0; e < 4; ++e) {
        const Vec2& a = corners[e];
        const Vec2& b = corners[(e + 1) % 4];
        const double len = (b - a).norm();
        if (len <= 0.0) continue;
        const Vec2 outward = Vec2((b - a).y(), -(b - a).x()) / len;
        const int k = std::max(1, static_cast<int>(std::ceil(len / step_m)));
        for (int j = 0; j < k; ++j) {
          const Vec2 q = a + (b - a) * (double(j) / k);
          if (free_at(q + probe_m * outward)) out.push_back(q);
        }
      }
    }
  }
}

// Nearest-point queries on a bucket grid.
class PointIndex {
 public:
  PointIndex(const std::vector<Vec2>& pts, double bucket_m) : pts_(pts), b_(bucket_m) {
    if (pts.empty()) return;
    lo_ = hi_ = pts[0];
    for (const Vec2& p : pts) {
      lo_ = lo_.cwiseMin(p);
      hi_ = hi_.cwiseMax(p);
    }
    nx_ = static_cast<int>((hi_.x() - lo_.x()) / b_) + 1;
    ny_ = static_cast<int>((hi_.y() - lo_.y()) / b_) + 1;
    start_.assign(static_cast<std::size_t>(nx_) * ny_ + 1, 0);
    for (const Vec2& p : pts) ++start_[cell(p) + 1];
    for (std::size_t i = 1; i < start_.size(); ++i) start_[i] += start_[i - 1];
    order_.resize(pts.size());
    std::vector<std::size_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < pts.size(); ++i) order_[fill[cell(pts[i])]++] = i;
  }
  double nearest(const Vec2& q) const {
    if (pts_.empty()) return 0.0;
    const int cx = std::clamp(static_cast<int>((q.x() - lo_.x()) / b_), 0, nx_ - 1);
    const int cy = std::clamp(static_cast<int>((q.y() - lo_.y()) / b_), 0, ny_ - 1);
    double best = 1e300;
    for (int ring = 0; ring < std::max(nx_, ny_) + 1; ++ring) {
      for (int y = cy - ring; y <= cy + ring; ++y) {
        for (int x = cx - ring; x <= cx + ring; ++x) {
          if (std::max(std::abs(x - cx), std::abs(y - cy)) != ring) continue;
          if (x < 0 || y < 0 || x >= nx_ || y >= ny_) continue;
          const std::size_t c = static_cast<std::size_t>(y) * nx_ + x;
          for (std::size_t k = start_[c]; k < start_[c + 1]; ++k) {
            best = std::min(best, (pts_[order_[k]] - q).squaredNorm());
          }
        }
      }
      // Everything beyond this ring is at least ring * b_ away from q's bucket border.
      if (best < 1e299 && std::sqrt(best) <= ring * b_) break;
    }
    return std::sqrt(best);
  }

 private:
  std::size_t cell(const Vec2& p) const {
    const int x = std::clamp(static_cast<int>((p.x() - lo_.x()) / b_), 0, nx_ - 1);
    const int y = std::clamp(static_cast<int>((p.y() - lo_.y()) / b_), 0, ny_ - 1);
    return static_cast<std::size_t>(y) * nx_ + x;
  }
  const std::vector<Vec2>& pts_;
  double b_;
  Vec2 lo_ = Vec2::Zero(), hi_ = Vec2::Zero();
  int nx_ = 1, ny_ = 1;
  std::vector<std::size_t> start_, order_;
};

}  // namespace

void rasterize_pfs_free(const PfsMap& map, const GridView& grid, cv::Mat& out,
                        int samples_per_segment) {
  check_grid(grid);
  out.create(grid.height, grid.width, CV_8U);
  out.setTo(0);
  if (map.empty()) return;
  std::vector<Vec2> poly;
  sample_closed_bspline(map.control_points, map.degree, samples_per_segment, poly);
  const double res = grid.resolution_m;
  for (Vec2& p : poly) p = (p - grid.origin_m) / res;  // cell units: centre of (c, r) = (c+.5, r+.5)
  std::vector<double> xs;
  const std::size_t n = poly.size();
  for (int row = 0; row < grid.height; ++row) {
    const double yc = row + 0.5;
    xs.clear();
    for (std::size_t i = 0; i < n; ++i) {
      const Vec2& a = poly[i];
      const Vec2& b = poly[(i + 1) % n];
      if ((a.y() <= yc) == (b.y() <= yc)) continue;  // half-open rule: no double counting
      xs.push_back(a.x() + (yc - a.y()) / (b.y() - a.y()) * (b.x() - a.x()));
    }
    std::sort(xs.begin(), xs.end());
    std::uint8_t* dst = out.ptr<std::uint8_t>(row);
    for (std::size_t k = 0; k + 1 < xs.size(); k += 2) {
      // cells with centre c + 0.5 in [xs[k], xs[k+1])
      const int c0 = std::max(0, static_cast<int>(std::ceil(xs[k] - 0.5)));
      const int c1 = std::min(grid.width - 1, static_cast<int>(std::ceil(xs[k + 1] - 0.5)) - 1);
      for (int c = c0; c <= c1; ++c) dst[c] = 255;
    }
  }
  for (const Primitive& p : map.primitives) {
    const double reach = p.kind == Primitive::Kind::kCircle
                             ? p.radius_m
                             : 0.5 * std::hypot(p.length_m, p.width_m);
    const Vec2 c = (p.center_m - grid.origin_m) / res;
    const double rc = reach / res + 1.0;
    const int x0 = std::max(0, static_cast<int>(std::floor(c.x() - rc)));
    const int x1 = std::min(grid.width - 1, static_cast<int>(std::ceil(c.x() + rc)));
    const int y0 = std::max(0, static_cast<int>(std::floor(c.y() - rc)));
    const int y1 = std::min(grid.height - 1, static_cast<int>(std::ceil(c.y() + rc)));
    for (int y = y0; y <= y1; ++y) {
      std::uint8_t* dst = out.ptr<std::uint8_t>(y);
      for (int x = x0; x <= x1; ++x) {
        if (dst[x] && in_primitive(p, grid.cell_center(x, y))) dst[x] = 0;
      }
    }
  }
}

FidelityMetrics evaluate_fidelity(const PfsMap& map, const GridView& grid,
                                  const cv::Mat& relevant_mask, double occupied_threshold) {
  check_grid(grid);
  if (relevant_mask.type() != CV_8U || relevant_mask.rows != grid.height ||
      relevant_mask.cols != grid.width) {
    throw std::invalid_argument("metrics: relevant mask does not match the grid");
  }
  FidelityMetrics m;
  cv::Mat pfs;
  rasterize_pfs_free(map, grid, pfs);
  const bool have_probs = grid.free_probability != nullptr && grid.stride >= grid.width;
  for (int y = 0; y < grid.height; ++y) {
    const std::uint8_t* a = pfs.ptr<std::uint8_t>(y);
    const std::uint8_t* b = relevant_mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < grid.width; ++x) {
      const bool in_a = a[x] != 0, in_b = b[x] != 0;
      m.pfs_cells += in_a;
      m.relevant_cells += in_b;
      m.intersection_cells += in_a && in_b;
      if (in_a && have_probs && grid.at(x, y) <= occupied_threshold) ++m.occupied_cells;
    }
  }
  const long long uni = m.pfs_cells + m.relevant_cells - m.intersection_cells;
  m.iou = uni == 0 ? 1.0 : static_cast<double>(m.intersection_cells) / static_cast<double>(uni);
  m.occupied_fraction =
      m.pfs_cells == 0 ? 0.0 : static_cast<double>(m.occupied_cells) / static_cast<double>(m.pfs_cells);

  // Boundary distances.
  const double res = grid.resolution_m;
  std::vector<Vec2> rel_pts, pfs_pts;
  auto relevant_at = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < grid.width && y < grid.height &&
           relevant_mask.at<std::uint8_t>(y, x) != 0;
  };
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      if (!relevant_at(x, y)) continue;
      const Vec2 c = grid.cell_center(x, y);
      // Each boundary crack edge as kPerEdge points, so that distances to the edge itself are
      // found within res / (2 kPerEdge).
      constexpr int kPerEdge = 4;
      auto edge = [&](const Vec2& mid, const Vec2& along) {
        for (int k = 0; k < kPerEdge; ++k) {
          rel_pts.push_back(mid + along * ((k + 0.5) / kPerEdge - 0.5));
        }
      };
      if (!relevant_at(x - 1, y)) edge(c + Vec2(-0.5 * res, 0), Vec2(0, res));
      if (!relevant_at(x + 1, y)) edge(c + Vec2(0.5 * res, 0), Vec2(0, res));
      if (!relevant_at(x, y - 1)) edge(c + Vec2(0, -0.5 * res), Vec2(res, 0));
      if (!relevant_at(x, y + 1)) edge(c + Vec2(0, 0.5 * res), Vec2(res, 0));
    }
  }
  cv::Mat curve_inside;
  {
    PfsMap curve_only;
    curve_only.degree = map.degree;
    curve_only.control_points = map.control_points;
    rasterize_pfs_free(curve_only, grid, curve_inside);
  }
  pfs_boundary_points(map, grid, curve_inside, 0.125 * res, pfs_pts);
  const Vec2 lo = grid.origin_m, hi = grid.origin_m + Vec2(grid.width * res, grid.height * res);
  std::vector<double> d;
  if (!rel_pts.empty() && !pfs_pts.empty()) {
    PointIndex to_pfs(pfs_pts, 4 * res), to_rel(rel_pts, 4 * res);
    for (const Vec2& p : rel_pts) d.push_back(to_pfs.nearest(p));
    for (const Vec2& p : pfs_pts) {
      if (p.x() < lo.x() || p.y() < lo.y() || p.x() > hi.x() || p.y() > hi.y()) continue;
      d.push_back(to_rel.nearest(p));
    }
  }
  if (!d.empty()) {
    double sum = 0.0;
    for (double v : d) sum += v;
    m.boundary_mean_m = sum / static_cast<double>(d.size());
    const std::size_t k = std::min(d.size() - 1, static_cast<std::size_t>(0.95 * static_cast<double>(d.size())));
    std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(k), d.end());
    m.boundary_p95_m = d[k];
  }
  return m;
}

}  // namespace pfs
