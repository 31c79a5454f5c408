#include "pfs/cpm_region.hpp"

#include <cmath>
#include <stdexcept>

namespace pfs {

std::optional<CpmRegion> to_cpm_region(const MapQuery& query, const CpmRegionOptions& options) {
  if (options.max_vertices < 3 || options.max_vertices > 16) {
    throw std::invalid_argument("to_cpm_region: max_vertices outside 3..16");
  }
  if (options.confidence_percent < 1 || options.confidence_percent > 100) {
    throw std::invalid_argument("to_cpm_region: confidence outside 1..100");
  }
  // Edges of one attribute each when that fits, else edges across changes (unknown if any part is).
  auto poly = query.polygon_with_at_most(options.max_vertices, options.max_tolerance_m, false);
  if (!poly) poly = query.polygon_with_at_most(options.max_vertices, options.max_tolerance_m, false, false);
  if (!poly || poly->outer.vertices.size() < 3) return std::nullopt;
  CpmRegion r;
  r.confidence_percent = options.confidence_percent;
  for (std::size_t i = 0; i < poly->outer.vertices.size(); ++i) {
    const Vec2& v = poly->outer.vertices[i];
    r.polygon_cm.push_back({static_cast<std::int32_t>(std::lround(v.x() * 100.0)),
                            static_cast<std::int32_t>(std::lround(v.y() * 100.0))});
    r.edges.push_back(poly->outer.edges[i].source);
    r.shadowing_applies = r.shadowing_applies || poly->outer.edges[i].source == BoundarySource::kUnknown;
  }
  r.max_error_m = poly->tolerance_m + 0.005 * std::sqrt(2.0);
  return r;
}

}  // namespace pfs
