// The encoder's side of the lattice (private to core/src/v2v): nearest lattice points of a
// position, the few nearest as candidates for the curve search, and the achieved error of a
// curve whose control points were moved onto the lattice.
#pragma once

#include <array>
#include <stdexcept>
#include <string>

#include "format.hpp"
#include "pfs/pfs_map.hpp"

namespace pfs::v2v_detail {

// An input the encoder refuses: std::invalid_argument naming encode_v2v.
inline void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("encode_v2v: ") + what);
}

// Control points at their nearest lattice points (the map fits at the requested step: every
// point within step / sqrt(3)); sets q.n, q.x, q.y and q.attr.
void quantise_points_nearest(const PfsMap& map, double step_m, Quantised& q);

// The k nearest lattice points of p, nearest first (ties by lattice order, so encoder runs are
// deterministic).
inline constexpr int kCand = kV2vSearchCandidates;
struct Candidates {
  int count = 0;
  std::array<std::int64_t, kCand> i{}, j{};
  std::array<Vec2, kCand> e{};  // lattice point - p
};
void nearest_candidates(const Vec2& p, double step_m, int k, Candidates& c);

// Achieved errors of the quantised control points against the map's: the curve's (degree 2:
// exact per segment; otherwise the largest control-point error, an upper bound, since every
// curve point is a convex combination of control points) and the control points' own.
void curve_errors(const PfsMap& map, const Quantised& q, double step_m, double& curve_m,
                  double& point_m);

}  // namespace pfs::v2v_detail
