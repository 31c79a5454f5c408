// Curve search (private to core/src/v2v): control points on the lattice chosen so that the
// decoded curve, not each point, stays closest to the map's.
#pragma once

#include <array>
#include <cstdint>

#include "format.hpp"
#include "lattice.hpp"
#include "pfs/pfs_map.hpp"

namespace pfs::v2v_detail {

// Fixed-size scratch of the search, so it allocates nothing (the caller keeps one).
struct SearchScratch {
  std::array<Candidates, kV2vMaxControlPoints> cand;
  std::array<std::array<std::uint8_t, kCand * kCand>, kV2vMaxControlPoints> back;
  std::array<std::uint8_t, kV2vMaxControlPoints> choice;
};

// Control points of `map` on the lattice of step_m: for a closed degree-2 curve of 4 or more
// points the searched choice among each point's kCand nearest, otherwise the nearest points.
void quantise_points_searched(const PfsMap& map, double step_m, Quantised& q, SearchScratch& w);

}  // namespace pfs::v2v_detail
