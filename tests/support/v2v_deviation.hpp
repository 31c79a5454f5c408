// How far a decoded V2V sample lies from the full map it was encoded from, measured without
// anything of the encoder: the boundary curve sampled densely at equal parameters, the control
// points, and the primitives' outlines (circles |dc| + |dr|, rectangles the largest corner
// shift). Shared by the codec's unit tests and the end-to-end test over DDS.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include "pfs/bspline.hpp"
#include "pfs/pfs_map.hpp"

namespace pfs_test {

/// The four corners of a primitive's rectangle (length along its yaw, width across).
inline std::array<pfs::Vec2, 4> corners(const pfs::Primitive& p) {
  const double c = std::cos(p.yaw_rad), s = std::sin(p.yaw_rad);
  std::array<pfs::Vec2, 4> out;
  std::size_t k = 0;
  for (const double sx : {-0.5, 0.5})
    for (const double sy : {-0.5, 0.5}) {
      const pfs::Vec2 u(sx * p.length_m, sy * p.width_m);
      out[k++] = p.center_m + pfs::Vec2(c * u.x() - s * u.y(), s * u.x() + c * u.y());
    }
  return out;
}

/// How far `decoded`'s outline lies from `original`'s, by the original's kind: circles
/// |dc| + |dr|, rectangles the largest corner shift.
inline double outline_deviation(const pfs::Primitive& original, const pfs::Primitive& decoded) {
  if (original.kind == pfs::Primitive::Kind::kCircle) {
    return (original.center_m - decoded.center_m).norm() +
           std::abs(original.radius_m - decoded.radius_m);
  }
  const auto a = corners(original), b = corners(decoded);
  double worst = 0.0;
  for (std::size_t k = 0; k < 4; ++k) worst = std::max(worst, (a[k] - b[k]).norm());
  return worst;
}

/// Largest distance between the two closed curves at equal parameters, sampled `per_segment`
/// times per segment.
inline double curve_deviation(const pfs::PfsMap& a, const pfs::PfsMap& b, int per_segment = 64) {
  std::vector<pfs::Vec2> sa, sb;
  pfs::sample_closed_bspline(a.control_points, a.degree, per_segment, sa);
  pfs::sample_closed_bspline(b.control_points, b.degree, per_segment, sb);
  double worst = 0.0;
  for (std::size_t i = 0; i < std::min(sa.size(), sb.size()); ++i)
    worst = std::max(worst, (sa[i] - sb[i]).norm());
  return worst;
}

/// The worst errors of a decoded sample against its map.
struct V2vDeviation {
  double curve_m = 0.0;      ///< max over dense t of |C_decoded(t) - C(t)|
  double point_m = 0.0;      ///< max control-point error
  double primitive_m = 0.0;  ///< max outline_deviation
};

/// Measures `decoded` against `map`. The curve and the control points are compared only when
/// both have the same (non-zero) number of control points; primitives pairwise, as many as both
/// have. The caller checks the counts.
inline V2vDeviation measure_v2v(const pfs::PfsMap& map, const pfs::PfsMap& decoded,
                                int per_segment) {
  V2vDeviation d;
  if (decoded.control_points.size() == map.control_points.size() &&
      !map.control_points.empty()) {
    d.curve_m = curve_deviation(map, decoded, per_segment);
    for (std::size_t i = 0; i < map.control_points.size(); ++i)
      d.point_m = std::max(d.point_m, (decoded.control_points[i] - map.control_points[i]).norm());
  }
  for (std::size_t i = 0; i < std::min(decoded.primitives.size(), map.primitives.size()); ++i)
    d.primitive_m = std::max(d.primitive_m, outline_deviation(map.primitives[i], decoded.primitives[i]));
  return d;
}

}  // namespace pfs_test
