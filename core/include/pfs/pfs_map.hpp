// The Parametric Free Space map: the product of the extractor, the input of the V2V codec and of
// the DDS conversions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "pfs/types.hpp"

namespace pfs {

/// What lies behind a stretch of the outer free-space boundary.
enum class BoundaryAttribute : std::uint8_t {
  kObstacle = 0,  ///< an occupied cell was found behind this span of the curve
  kUnknown = 1,   ///< no occupied cell within the ray length: unobserved environment
};

inline std::string_view to_string(BoundaryAttribute a) {
  return a == BoundaryAttribute::kObstacle ? "obstacle" : "unknown";
}

/// An object inside the free space, represented by a bounding geometric primitive.
struct Primitive {
  enum class Kind : std::uint8_t { kCircle = 0, kRectangle = 1 };
  Kind kind = Kind::kCircle;
  Vec2 center_m = Vec2::Zero();
  double radius_m = 0.0;  ///< circles only
  double length_m = 0.0;  ///< rectangles only: extent along the rectangle's own x axis (yaw)
  double width_m = 0.0;   ///< rectangles only: extent across it
  double yaw_rad = 0.0;   ///< rectangles only

  static Primitive circle(Vec2 c, double r) {
    Primitive p;
    p.kind = Kind::kCircle;
    p.center_m = c;
    p.radius_m = r;
    return p;
  }
  static Primitive rectangle(Vec2 c, double length, double width, double yaw) {
    Primitive p;
    p.kind = Kind::kRectangle;
    p.center_m = c;
    p.length_m = length;
    p.width_m = width;
    p.yaw_rad = yaw;
    return p;
  }
};

/// A PFS map. Geometry (control points, primitives) is expressed in the map's frame, whose pose in
/// the world frame is `map_pose_in_world`. For `pfs extract` on a grid file, the map frame is the
/// grid file's frame and `map_pose_in_world` is the identity.
///
/// The boundary is a closed uniform B-spline of degree `degree` with control points
/// P_0..P_{n-1}: segment k (k = 0..n-1) blends P_k..P_{k+degree} (indices mod n) with the
/// uniform B-spline basis. `attributes[k]` belongs to control point k.
struct PfsMap {
  StampNs stamp_ns = 0;
  Pose2 map_pose_in_world;
  int degree = 2;
  std::vector<Vec2> control_points;
  std::vector<BoundaryAttribute> attributes;
  std::vector<Primitive> primitives;

  /// True when no free segment was found ahead: no boundary, no primitives.
  bool empty() const { return control_points.empty(); }
};

/// `in`'s geometry moved by `pose` into `out`: control points and primitive centres
/// p -> pose.transform(p), rectangle yaws + pose.yaw_rad (wrapped to [-pi, pi)); circles have
/// no orientation and keep theirs. Everything else is copied. With pose = map_pose_in_world this
/// takes a map-frame map into the world frame; with pose.inverse() a world-frame map into the
/// frame of `pose`. `out`'s vectors keep their capacity (no allocation once warmed up); `out`
/// may be `in`.
inline void transform_map(const PfsMap& in, const Pose2& pose, PfsMap& out) {
  out.stamp_ns = in.stamp_ns;
  out.map_pose_in_world = in.map_pose_in_world;
  out.degree = in.degree;
  out.control_points.resize(in.control_points.size());
  for (std::size_t i = 0; i < in.control_points.size(); ++i)
    out.control_points[i] = pose.transform(in.control_points[i]);
  if (&out != &in) out.attributes.assign(in.attributes.begin(), in.attributes.end());
  out.primitives.resize(in.primitives.size());
  for (std::size_t i = 0; i < in.primitives.size(); ++i) {
    Primitive q = in.primitives[i];
    q.center_m = pose.transform(q.center_m);
    if (q.kind == Primitive::Kind::kRectangle) q.yaw_rad = Pose2::wrap_angle(q.yaw_rad + pose.yaw_rad);
    out.primitives[i] = q;
  }
}

/// Same, returning the moved copy.
inline PfsMap transformed(const PfsMap& map, const Pose2& pose) {
  PfsMap out;
  transform_map(map, pose, out);
  return out;
}

/// Parameters a reader needs to interpret a PFS map, carried with the full map on DDS.
struct PfsMapParameters {
  double attribution_ray_length_m = 0.0;  ///< how far behind the curve "obstacle" was looked for
  double grid_resolution_m = 0.0;         ///< cell size of the grid the map was extracted from
  double vehicle_radius_m = 0.0;          ///< structuring-element radius (half vehicle width)
  double free_threshold = 0.0;            ///< free-probability threshold used for free space
};

}  // namespace pfs
