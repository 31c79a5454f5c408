// Convex hull, minimum-area enclosing rectangle and minimum enclosing circle of point sets, on
// caller-owned buffers (no allocation once they have capacity): the bounding primitives of
// objects surrounded by free space.
#pragma once

#include <cstddef>
#include <vector>

namespace pfs::extract_detail {

struct P2 {
  double x, y;
};

/// Convex hull (counter-clockwise, no repeated first point) of pts, which is sorted in place.
/// `hull` needs capacity pts.size() + 1.
void convex_hull(std::vector<P2>& pts, std::vector<P2>& hull);

struct Rect {
  double cx, cy, length, width, yaw, area;
};
/// Minimum-area rectangle around a convex polygon (rotating calipers over the hull's edges).
Rect min_area_rect(const P2* hull, std::size_t n);
inline Rect min_area_rect(const std::vector<P2>& hull) { return min_area_rect(hull.data(), hull.size()); }

struct Circle {
  double cx, cy, r;
};
/// Smallest enclosing circle (Welzl's incremental algorithm after a deterministic shuffle of
/// `pts`, which is reordered).
Circle min_enclosing_circle(std::vector<P2>& pts);

}  // namespace pfs::extract_detail
