// The ACC examples' shared part: the demo road and the lane-ahead query (header only).
#pragma once

#include <pfs/map_query.hpp>

#include <cstdio>

namespace acc {

/// A 7 m wide road 80 m ahead: kerbs ("obstacle"), the sensor range ("unknown") at its end,
/// a car 30 m ahead, a little left of the lane centre.
inline pfs::PfsMap demo_road() {
  pfs::PfsMap m;
  m.degree = 2;
  auto add = [&](double x, double y, pfs::BoundaryAttribute a) {
    m.control_points.emplace_back(x, y);
    m.attributes.push_back(a);
  };
  for (double x = -5.0; x <= 80.0; x += 5.0) add(x, -3.5, pfs::BoundaryAttribute::kObstacle);
  add(80.0, 0.0, pfs::BoundaryAttribute::kUnknown);
  for (double x = 80.0; x >= -5.0; x -= 5.0) add(x, 3.5, pfs::BoundaryAttribute::kObstacle);
  m.attributes[16] = m.attributes[17] = m.attributes[18] = pfs::BoundaryAttribute::kUnknown;
  m.primitives.push_back(pfs::Primitive::rectangle({32.25, 0.3}, 4.5, 1.8, 0.02));
  return m;
}

inline const char* describe(const pfs::Clearance& c) {
  if (!c.hit) return "nothing within range";
  switch (c.limit.source) {
    case pfs::BoundarySource::kObstacle: return "an obstacle (the free-space boundary)";
    case pfs::BoundarySource::kUnknown: return "unknown space (unobserved beyond)";
    case pfs::BoundarySource::kPrimitive: return "an object (primitive)";
  }
  return "?";
}

/// The ego vehicle stands at the map frame's origin heading +x (pfsd's maps are in the ego
/// frame), 1.8 m wide; the lane ahead is the path of constant `curvature` swept by its left
/// edge, centre and right edge. Prints each and returns the free distance along the centre.
inline double print_lane_ahead(const pfs::MapQuery& query, double curvature) {
  constexpr double kHalfWidth_m = 0.9, kRange_m = 150.0;
  double free_m = kRange_m;
  pfs::Clearance limit;
  for (const double offset : {kHalfWidth_m, 0.0, -kHalfWidth_m}) {
    // The edge's path is concentric with the centre's: curvature k / (1 - k offset); its length
    // scales by the same factor back to the centre's path length.
    const double scale = 1.0 - curvature * offset;
    const pfs::Clearance c = query.arc_clearance({0.0, offset, 0.0}, curvature / scale, kRange_m * scale);
    const double along_centre_m = c.distance_m / scale;
    std::printf("  %-6s %7.2f m  %s\n", offset > 0 ? "left" : offset < 0 ? "right" : "centre",
                along_centre_m, describe(c));
    if (c.hit && along_centre_m < free_m) {
      free_m = along_centre_m;
      limit = c;
    }
  }
  std::printf("free distance along the lane ahead: %.2f m, limited by %s\n", free_m, describe(limit));
  return free_m;
}

}  // namespace acc
