// Queries on a PFS map for the processes that subscribe to it (a planner, ACC, parking): is a
// point free, how far is the boundary, how far can the vehicle drive along a ray or an arc and
// what stops it, the region as a polygon, the region rasterised into the caller's grid.
//
// The region is exactly what the map defines (pfs_map.hpp): the interior of the closed uniform
// B-spline (even-odd rule, so a keyhole's two sides cancel) minus every primitive (circles and
// oriented rectangles, closed). The curve is flattened once, on construction, into a polyline
// within `flatten_tolerance_m` of it (the bound is exact: the chord error of a piece of parameter
// length h is at most max|C''| h^2 / 8, and |C''| is bounded by the control points' second
// differences); primitives are clipped against it exactly (rectangles) or against an inscribed
// polygon within the same tolerance (circles). Every answer is exact for that polyline, so it is
// within flatten_tolerance_m of the map's own region. Geometry is in the map's frame
// (PfsMap::map_pose_in_world places it in the world).
//
// Thread-safety: a MapQuery is immutable after construction; any number of threads may query
// one at the same time. Queries allocate nothing (except the polygon builders, which return
// vectors).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "pfs/pfs_map.hpp"
#include "pfs/types.hpp"

namespace pfs {

/// What a stretch of the free region's boundary is.
enum class BoundarySource : std::uint8_t {
  kObstacle = 0,   ///< the curve, where its control point says "obstacle"
  kUnknown = 1,    ///< the curve, where its control point says "unknown" (unobserved beyond)
  kPrimitive = 2,  ///< the outline of a primitive (an object inside the free space)
};

std::string_view to_string(BoundarySource s);

/// Where on the map a boundary stretch comes from.
struct BoundaryRef {
  BoundarySource source = BoundarySource::kUnknown;
  /// kObstacle/kUnknown: the control point whose attribute colours the stretch (the one with the
  /// largest basis weight there, dominant_basis_offset); kPrimitive: index into map.primitives.
  std::uint32_t index = 0;
};

/// One straight piece of the free region's boundary (curve pieces not covered by a primitive,
/// primitive outline pieces inside the curve and in no other primitive).
struct BoundaryEdge {
  Vec2 a_m = Vec2::Zero();
  Vec2 b_m = Vec2::Zero();
  BoundaryRef ref;
};

struct MapQueryOptions {
  /// Largest distance between the map's exact boundary (curve, circles) and the polyline the
  /// queries use. In [1e-5, 0.1] m.
  double flatten_tolerance_m = 5e-4;
};

/// Result of a clearance query along a ray or an arc.
struct Clearance {
  /// Path length from the start to the first crossing of the region's boundary; max_length_m
  /// when there is none within it.
  double distance_m = 0.0;
  bool hit = false;         ///< a crossing within max_length_m
  bool start_free = false;  ///< is_free(start): when false, the crossing is where the path enters
  BoundaryRef limit;        ///< what is crossed (valid when hit)
  Vec2 point_m = Vec2::Zero();  ///< where (when hit), else the path's end
};

/// A closed ring of the region's polygon: edge i runs from vertices[i] to vertices[i + 1]
/// (the last one back to vertices[0]) and is what edges[i] says.
struct PolygonRing {
  std::vector<Vec2> vertices;
  std::vector<BoundaryRef> edges;
};

/// The region as polygons: inside `outer` (even-odd, like the curve) minus the union of `holes`
/// (one ring per primitive). Every point of the rings is within `tolerance_m` of the map's exact
/// boundary curve or primitive outline it stands for, and every point of those within
/// `tolerance_m` of its ring.
struct RegionPolygon {
  PolygonRing outer;
  std::vector<PolygonRing> holes;
  double tolerance_m = 0.0;
  std::size_t vertex_count() const;
};

/// Geometry of a caller-owned raster (GridView's convention): cell (col, row) covers
/// [origin + col*res, origin + (col+1)*res) x [origin + row*res, ...) in the map frame; row 0 is
/// the row at the origin, rows grow in +y. A cell is free when its centre is.
struct RasterGeometry {
  int width = 0;
  int height = 0;
  std::ptrdiff_t stride = 0;  ///< bytes between the starts of consecutive rows (>= width)
  double resolution_m = 0.0;
  Vec2 origin_m = Vec2::Zero();
};

class MapQuery {
 public:
  /// Precomputes the boundary and a uniform grid over it (cells holding the boundary edges that
  /// touch them, the inside/outside state of the others, a distance-to-boundary in cells for
  /// skipping open space). Throws std::invalid_argument for a degree outside 1..15, attributes
  /// not one per control point, non-finite coordinates or sizes, negative sizes, or bad options.
  /// An empty map gives a query for which nothing is free.
  explicit MapQuery(const PfsMap& map, const MapQueryOptions& options = {});

  const PfsMap& map() const { return map_; }
  const MapQueryOptions& options() const { return options_; }
  /// The free region's boundary as straight pieces (map frame).
  std::span<const BoundaryEdge> boundary() const { return edges_; }

  /// True when `p_m` (map frame) is in the free region.
  bool is_free(const Vec2& p_m) const;

  /// Distance from `p_m` to the region's boundary, positive inside the free region, negative
  /// outside. `nearest`, when given, receives what the nearest boundary point belongs to
  /// (untouched for an empty map, whose distance is -infinity).
  double signed_distance(const Vec2& p_m, BoundaryRef* nearest = nullptr) const;

  /// Clearance along the straight ray from `origin_m` with heading `heading_rad`, up to
  /// `max_length_m` (>= 0, finite).
  Clearance ray_clearance(const Vec2& origin_m, double heading_rad, double max_length_m) const;

  /// Clearance along the arc a vehicle drives from `start` (position and heading) with constant
  /// curvature `curvature_1pm` (1/m, positive turning left), up to path length `max_length_m`.
  /// Curvature 0 is the ray. At most one full turn is searched.
  Clearance arc_clearance(const Pose2& start, double curvature_1pm, double max_length_m) const;

  /// The region as polygons within `tolerance_m` of the exact boundary (> flatten tolerance):
  /// the flattened curve simplified (Douglas-Peucker, never across a change of attribute, so
  /// every edge has one), primitives as their own rings (rectangles exactly, circles as the
  /// fewest-sided polygon within the tolerance). `with_primitives` = false leaves the holes out.
  /// `split_at_attributes` = false lets an edge span a change of attribute (fewer vertices when
  /// attributes change often); such an edge is kUnknown when any of its stretch is.
  RegionPolygon polygon(double tolerance_m, bool with_primitives = true,
                        bool split_at_attributes = true) const;

  /// The polygon with at most `max_vertices` vertices (all rings together) at the smallest
  /// tolerance that allows it (bisection to 1 %, up to `max_tolerance_m`). nullopt when even
  /// max_tolerance_m needs more (with split_at_attributes every attribute change costs a
  /// vertex; a circle 3, a rectangle 4) or for an empty map.
  std::optional<RegionPolygon> polygon_with_at_most(std::size_t max_vertices,
                                                    double max_tolerance_m,
                                                    bool with_primitives = true,
                                                    bool split_at_attributes = true) const;

  /// Writes `free_value` into every cell of `cells` whose centre is free, `other_value` into the
  /// rest: the same answer as is_free at each centre, by scanlines. `cells` must hold
  /// (height - 1) * stride + width bytes. Throws std::invalid_argument for a bad geometry or a
  /// too small span.
  void rasterize(const RasterGeometry& geometry, std::span<std::uint8_t> cells,
                 std::uint8_t free_value = 255, std::uint8_t other_value = 0) const;

 private:
  enum : std::uint8_t { kOutside = 0, kInside = 1, kBoundaryCell = 2 };

  void build_grid();
  bool parity_in_cell(int i, int j, const Vec2& p) const;
  /// Sorted x of the crossings of the line y (inside grid row `row`) with the boundary pieces.
  void row_crossings(int row, double y, std::vector<double>& xs) const;
  template <class Path>
  Clearance trace(const Path& path, double max_length_m) const;

  PfsMap map_;
  MapQueryOptions options_;
  std::vector<Vec2> curve_;             ///< flattened curve, closed (last vertex joins the first)
  std::vector<BoundaryRef> curve_ref_;  ///< per curve piece
  std::vector<BoundaryEdge> edges_;     ///< the region's boundary

  // The uniform grid.
  Vec2 lo_m_ = Vec2::Zero();
  double cell_m_ = 1.0;
  double inv_cell_ = 1.0;
  int nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> cell_start_;  ///< CSR: edges of cell c are cell_edges_[start[c]..start[c+1])
  std::vector<std::uint32_t> cell_edges_;
  std::vector<std::uint8_t> cell_state_;      ///< kOutside / kInside / kBoundaryCell
  std::vector<std::uint8_t> corner_parity_;   ///< (nx+1) x (ny+1): free at the lower-left corners
  std::vector<std::uint8_t> cell_gap_;        ///< Chebyshev cells to the nearest boundary cell
};

}  // namespace pfs
