#include "hull.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace pfs::extract_detail {
namespace {

double cross(const P2& o, const P2& a, const P2& b) {
  return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

Circle circle2(const P2& a, const P2& b) {
  const double cx = 0.5 * (a.x + b.x), cy = 0.5 * (a.y + b.y);
  return {cx, cy, std::hypot(a.x - cx, a.y - cy)};
}

Circle circle3(const P2& a, const P2& b, const P2& c) {
  const double bx = b.x - a.x, by = b.y - a.y, cx = c.x - a.x, cy = c.y - a.y;
  const double d = 2.0 * (bx * cy - by * cx);
  if (std::abs(d) < 1e-12) {  // collinear: the widest pair
    Circle c1 = circle2(a, b), c2 = circle2(a, c), c3 = circle2(b, c);
    if (c2.r > c1.r) c1 = c2;
    if (c3.r > c1.r) c1 = c3;
    return c1;
  }
  const double b2 = bx * bx + by * by, c2 = cx * cx + cy * cy;
  const double ux = (cy * b2 - by * c2) / d, uy = (bx * c2 - cx * b2) / d;
  return {a.x + ux, a.y + uy, std::hypot(ux, uy)};
}

bool inside(const Circle& c, const P2& p) {
  return std::hypot(p.x - c.cx, p.y - c.cy) <= c.r * (1.0 + 1e-12) + 1e-9;
}

}  // namespace

void convex_hull(std::vector<P2>& pts, std::vector<P2>& hull) {
  hull.clear();
  if (pts.empty()) return;
  std::sort(pts.begin(), pts.end(),
            [](const P2& a, const P2& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  const std::size_t n = pts.size();
  if (n < 3) {
    hull.assign(pts.begin(), pts.end());
    return;
  }
  hull.resize(2 * n);  // within reserved capacity (see caller)
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  for (std::size_t i = n - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], pts[i - 1]) <= 0) --k;
    hull[k++] = pts[i - 1];
  }
  hull.resize(k - 1);
}

Rect min_area_rect(const P2* hull, std::size_t n) {
  Rect best{0, 0, 0, 0, 0, 1e300};
  if (n == 0) return {0, 0, 0, 0, 0, 0};
  if (n == 1) return {hull[0].x, hull[0].y, 0, 0, 0, 0};
  for (std::size_t i = 0; i < n; ++i) {
    const P2& a = hull[i];
    const P2& b = hull[(i + 1) % n];
    double ex = b.x - a.x, ey = b.y - a.y;
    const double len = std::hypot(ex, ey);
    if (len < 1e-12) continue;
    ex /= len;
    ey /= len;
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
    for (std::size_t q = 0; q < n; ++q) {
      const P2& p = hull[q];
      const double u = (p.x - a.x) * ex + (p.y - a.y) * ey;
      const double v = -(p.x - a.x) * ey + (p.y - a.y) * ex;
      umin = std::min(umin, u);
      umax = std::max(umax, u);
      vmin = std::min(vmin, v);
      vmax = std::max(vmax, v);
    }
    const double area = (umax - umin) * (vmax - vmin);
    if (area < best.area) {
      const double uc = 0.5 * (umin + umax), vc = 0.5 * (vmin + vmax);
      best = {a.x + uc * ex - vc * ey, a.y + uc * ey + vc * ex, umax - umin, vmax - vmin,
              std::atan2(ey, ex), area};
    }
  }
  // Report the longer side as the length, yaw in (-pi/2, pi/2].
  if (best.width > best.length) {
    std::swap(best.width, best.length);
    best.yaw += M_PI / 2;
  }
  while (best.yaw > M_PI / 2) best.yaw -= M_PI;
  while (best.yaw <= -M_PI / 2) best.yaw += M_PI;
  return best;
}

Circle min_enclosing_circle(std::vector<P2>& pts) {
  const std::size_t n = pts.size();
  if (n == 0) return {0, 0, 0};
  // Deterministic shuffle (expected linear time of the incremental algorithm needs a random
  // order; a fixed seed keeps results reproducible).
  std::uint64_t s = 0x9E3779B97F4A7C15ull;
  for (std::size_t i = n - 1; i > 0; --i) {
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    std::swap(pts[i], pts[s % (i + 1)]);
  }
  Circle c{pts[0].x, pts[0].y, 0};
  for (std::size_t i = 1; i < n; ++i) {
    if (inside(c, pts[i])) continue;
    c = {pts[i].x, pts[i].y, 0};
    for (std::size_t j = 0; j < i; ++j) {
      if (inside(c, pts[j])) continue;
      c = circle2(pts[i], pts[j]);
      for (std::size_t k = 0; k < j; ++k) {
        if (!inside(c, pts[k])) c = circle3(pts[i], pts[j], pts[k]);
      }
    }
  }
  return c;
}

}  // namespace pfs::extract_detail
