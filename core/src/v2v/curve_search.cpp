// Curve search (degree 2, closed): picks for every control point one of its kCand nearest
// lattice points so that the curve's largest deviation is as small as possible (ties: the
// smaller sum of squared deviations). Segment k blends P_k, P_k+1, P_k+2, so a Viterbi pass
// with state (choice of P_k-1, choice of P_k) is exact for an open chain; the closed curve is
// handled by fixing the first two choices (nearest points in the first pass) and a second pass
// rotated by n/2 that fixes two choices from the first and re-optimises the rest, the wrap
// included. The cost of a segment is sampled at t = 0, 1/4, 1/2, 3/4 (t = 1 is the next
// segment's 0); the reported error is computed exactly afterwards (curve_errors). Fixed-size
// scratch: no allocation.
#include "curve_search.hpp"

#include <algorithm>

namespace pfs::v2v_detail {
namespace {

struct PathCost {
  double max2 = 0.0;  // largest sampled squared deviation
  double sum2 = 0.0;  // sum of sampled squared deviations
};
bool better(const PathCost& a, const PathCost& b) {
  return a.max2 != b.max2 ? a.max2 < b.max2 : a.sum2 < b.sum2;
}
PathCost add_segment(PathCost c, const Vec2& e0, const Vec2& e1, const Vec2& e2) {
  // Uniform quadratic B-spline weights at t = 0, 1/4, 1/2, 3/4.
  const Vec2 d0 = 0.5 * (e0 + e1);
  const Vec2 d1 = 0.28125 * e0 + 0.6875 * e1 + 0.03125 * e2;
  const Vec2 d2 = 0.125 * (e0 + e2) + 0.75 * e1;
  const Vec2 d3 = 0.03125 * e0 + 0.6875 * e1 + 0.28125 * e2;
  const double s0 = d0.squaredNorm(), s1 = d1.squaredNorm(), s2 = d2.squaredNorm(),
               s3 = d3.squaredNorm();
  c.max2 = std::max({c.max2, s0, s1, s2, s3});
  c.sum2 += s0 + s1 + s2 + s3;
  return c;
}

void search_pass(SearchScratch& w, std::size_t n, std::size_t rot) {
  constexpr int kStates = kCand * kCand;
  const auto at = [&](std::size_t k) -> const Candidates& { return w.cand[(rot + k) % n]; };
  const int a = w.choice[rot % n], b = w.choice[(rot + 1) % n];
  std::array<PathCost, kStates> cost{}, next{};
  std::array<bool, kStates> valid{}, next_valid{};
  valid[static_cast<std::size_t>(a * kCand + b)] = true;
  for (std::size_t k = 2; k < n; ++k) {
    const Candidates& c0 = at(k - 2);
    const Candidates& c1 = at(k - 1);
    const Candidates& c2 = at(k);
    next_valid.fill(false);
    for (int s = 0; s < kStates; ++s) {
      if (!valid[static_cast<std::size_t>(s)]) continue;
      const int p = s / kCand, r = s % kCand;
      for (int c = 0; c < c2.count; ++c) {
        const PathCost pc = add_segment(cost[static_cast<std::size_t>(s)], c0.e[static_cast<std::size_t>(p)],
                                        c1.e[static_cast<std::size_t>(r)], c2.e[static_cast<std::size_t>(c)]);
        const auto t = static_cast<std::size_t>(r * kCand + c);
        if (!next_valid[t] || better(pc, next[t])) {
          next[t] = pc;
          next_valid[t] = true;
          w.back[k][t] = static_cast<std::uint8_t>(p);
        }
      }
    }
    cost = next;
    valid = next_valid;
  }
  // Close the loop: segments (n-2, n-1, 0) and (n-1, 0, 1) with the fixed first two choices.
  int best_state = -1;
  PathCost best{};
  for (int s = 0; s < kStates; ++s) {
    if (!valid[static_cast<std::size_t>(s)]) continue;
    const int p = s / kCand, r = s % kCand;
    PathCost pc = add_segment(cost[static_cast<std::size_t>(s)], at(n - 2).e[static_cast<std::size_t>(p)],
                              at(n - 1).e[static_cast<std::size_t>(r)], at(0).e[static_cast<std::size_t>(a)]);
    pc = add_segment(pc, at(n - 1).e[static_cast<std::size_t>(r)], at(0).e[static_cast<std::size_t>(a)],
                     at(1).e[static_cast<std::size_t>(b)]);
    if (best_state < 0 || better(pc, best)) best = pc, best_state = s;
  }
  int p = best_state / kCand, r = best_state % kCand;
  for (std::size_t k = n - 1; k >= 2; --k) {
    w.choice[(rot + k) % n] = static_cast<std::uint8_t>(r);
    const int prev = w.back[k][static_cast<std::size_t>(p * kCand + r)];
    r = p;
    p = prev;
  }
}

}  // namespace

void quantise_points_searched(const PfsMap& map, double step_m, Quantised& q, SearchScratch& w) {
  quantise_points_nearest(map, step_m, q);  // also validates the range of the nearest points
  const std::size_t n = q.n;
  if (map.degree != 2 || n < 4) return;  // degree 1: nearest is optimal; others: not searched
  for (std::size_t i = 0; i < n; ++i) {
    nearest_candidates(map.control_points[i], step_m, kCand, w.cand[i]);
    w.choice[i] = 0;
  }
  search_pass(w, n, 0);
  search_pass(w, n, n / 2);
  for (std::size_t i = 0; i < n; ++i) {
    q.x[i] = w.cand[i].i[w.choice[i]];
    q.y[i] = w.cand[i].j[w.choice[i]];
  }
}

}  // namespace pfs::v2v_detail
