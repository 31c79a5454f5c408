// The PFS region in the shape of an ETSI Collective Perception Message perception region
// (ETSI TS 103 324: PerceptionRegion with a polygonal Shape of 3..16 Cartesian positions in
// centimetres, a confidence and shadowingApplies), so a CPM consumer can use the map directly.
// The JSON form is service/include/pfsd/formats/cpm_json.hpp; docs/consumers.md compares its size
// and region error with the V2V sample's.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "pfs/map_query.hpp"

namespace pfs {

struct CpmRegionOptions {
  std::size_t max_vertices = 16;   ///< the CPM polygon's limit (3..16)
  double max_tolerance_m = 50.0;   ///< give up (nullopt) when even this needs more vertices
  std::uint8_t confidence_percent = 95;  ///< perceptionRegionConfidence, 1..100 (the sender's)
};

struct CpmRegion {
  /// Vertices in the map frame, centimetres (CartesianPosition3d x, y; z omitted), in the
  /// curve's order. Edge i runs from vertex i to vertex i + 1 (the last back to the first).
  std::vector<std::array<std::int32_t, 2>> polygon_cm;
  /// What each edge is (not part of the CPM; kept in the JSON as an extension).
  std::vector<BoundarySource> edges;
  std::uint8_t confidence_percent = 0;
  /// True when any edge borders unknown space: objects may hide beyond the region there.
  bool shadowing_applies = false;
  /// Largest distance between the polygon and the map's boundary curve: the simplification's
  /// tolerance plus the centimetre rounding (0.71 cm).
  double max_error_m = 0.0;
};

/// The outer free-space curve as one CPM perception region: the polygon with at most
/// max_vertices vertices at the smallest tolerance (MapQuery::polygon_with_at_most: edges of one
/// attribute each when that fits, else edges across changes, unknown when any part is), rounded
/// to centimetres. Primitives are not cut out (a CPM region has no holes; they are the CPM's
/// perceived objects). nullopt for an empty map or when it does not fit. Throws
/// std::invalid_argument for max_vertices outside 3..16 or a confidence outside 1..100.
std::optional<CpmRegion> to_cpm_region(const MapQuery& query, const CpmRegionOptions& options = {});

}  // namespace pfs
