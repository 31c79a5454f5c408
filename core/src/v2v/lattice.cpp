// Nearest lattice points and the exact error of a quantised curve (lattice.hpp).
#include "lattice.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pfs::v2v_detail {
namespace {

// Largest |A t^2 + B t + C| over t in [0, 1]: the squared norm is a quartic whose extrema are
// the ends and the real roots of its cubic derivative; the roots are bracketed by the roots of
// the cubic's own derivative (a quadratic), then bisected. Exact to rounding.
double max_norm_quadratic(const Vec2& a, const Vec2& b, const Vec2& c) {
  const auto f = [&](double t) { return ((a * t + b) * t + c).squaredNorm(); };
  // g = f' / 2 = 2|A|^2 t^3 + 3 A.B t^2 + (|B|^2 + 2 A.C) t + B.C
  const double g3 = 2.0 * a.squaredNorm(), g2 = 3.0 * a.dot(b), g1 = b.squaredNorm() + 2.0 * a.dot(c),
               g0 = b.dot(c);
  const auto g = [&](double t) { return ((g3 * t + g2) * t + g1) * t + g0; };
  std::array<double, 4> knots{0.0, 1.0, 1.0, 1.0};
  int nk = 1;
  // g' = 3 g3 t^2 + 2 g2 t + g1
  const double qa = 3.0 * g3, qb = 2.0 * g2, qc = g1;
  if (qa != 0.0) {
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc > 0.0) {
      const double sq = std::sqrt(disc);
      for (const double r : {(-qb - sq) / (2.0 * qa), (-qb + sq) / (2.0 * qa)})
        if (r > 0.0 && r < 1.0) knots[static_cast<std::size_t>(nk++)] = r;
    }
  } else if (qb != 0.0) {
    const double r = -qc / qb;
    if (r > 0.0 && r < 1.0) knots[static_cast<std::size_t>(nk++)] = r;
  }
  std::sort(knots.begin(), knots.begin() + nk);
  knots[static_cast<std::size_t>(nk++)] = 1.0;
  double best = std::max(f(0.0), f(1.0));
  for (int s = 0; s + 1 < nk; ++s) {
    double lo = knots[static_cast<std::size_t>(s)], hi = knots[static_cast<std::size_t>(s + 1)];
    double glo = g(lo);
    if ((glo > 0.0) == (g(hi) > 0.0)) continue;  // monotone piece without a root
    for (int it = 0; it < 48; ++it) {  // 2^-48 of the parameter: far below rounding of the norm
      const double mid = 0.5 * (lo + hi);
      const double gm = g(mid);
      if ((gm > 0.0) == (glo > 0.0)) lo = mid, glo = gm;
      else hi = mid;
    }
    best = std::max(best, f(0.5 * (lo + hi)));
  }
  return std::sqrt(best);
}

// Largest deviation of a degree-2 uniform B-spline segment whose three control points are off
// by e0, e1, e2: the segment is the quadratic Bezier curve with points (e0+e1)/2, e1, (e1+e2)/2.
double segment_error(const Vec2& e0, const Vec2& e1, const Vec2& e2) {
  const Vec2 b0 = 0.5 * (e0 + e1), b2 = 0.5 * (e1 + e2);
  return max_norm_quadratic(b0 - 2.0 * e1 + b2, 2.0 * (e1 - b0), b0);
}

// The nearest lattice point (i, j) of p; throws when it is beyond 100 km. It lies in one of the
// two rows around p (the cell reaches only a/sqrt(3) < a*sqrt(3)/2 above and below its point),
// and within a row at the rounded i.
void quantise_point(const Vec2& p, double step_m, std::int64_t& i, std::int64_t& j) {
  const auto j0 = static_cast<std::int64_t>(std::floor(p.y() / (kRowHeight * step_m)));
  double best = std::numeric_limits<double>::infinity();
  for (std::int64_t jj = j0; jj <= j0 + 1; ++jj) {
    const std::int64_t ii = std::llround(p.x() / step_m - 0.5 * static_cast<double>(jj));
    const double d = (lattice_point(ii, jj, step_m) - p).squaredNorm();
    if (d < best) best = d, i = ii, j = jj;
  }
  require(lattice_point_in_range(i, j, step_m), "coordinate beyond 100 km after quantisation");
}

}  // namespace

void quantise_points_nearest(const PfsMap& map, double step_m, Quantised& q) {
  q.n = map.control_points.size();
  for (std::size_t i = 0; i < q.n; ++i) {
    quantise_point(map.control_points[i], step_m, q.x[i], q.y[i]);
    q.attr[i] = static_cast<std::uint8_t>(map.attributes[i]);
  }
}

// They lie within two rows of p's and two columns of its rounded position.
void nearest_candidates(const Vec2& p, double step_m, int k, Candidates& c) {
  const auto j0 = static_cast<std::int64_t>(std::floor(p.y() / (kRowHeight * step_m)));
  std::array<std::int64_t, 24> ii{}, jj{};
  std::array<double, 24> d2{};
  int m = 0;
  for (std::int64_t j = j0 - 1; j <= j0 + 2; ++j) {
    const std::int64_t i0 = std::llround(p.x() / step_m - 0.5 * static_cast<double>(j));
    for (std::int64_t i = i0 - 2; i <= i0 + 2; ++i) {
      if (!lattice_point_in_range(i, j, step_m)) continue;
      ii[static_cast<std::size_t>(m)] = i;
      jj[static_cast<std::size_t>(m)] = j;
      d2[static_cast<std::size_t>(m)] = (lattice_point(i, j, step_m) - p).squaredNorm();
      ++m;
    }
  }
  std::array<int, 24> order{};
  for (int t = 0; t < m; ++t) order[static_cast<std::size_t>(t)] = t;
  const int take = std::min(k, m);
  std::partial_sort(order.begin(), order.begin() + take, order.begin() + m, [&](int l, int r) {
    const double a = d2[static_cast<std::size_t>(l)], b = d2[static_cast<std::size_t>(r)];
    return a != b ? a < b : l < r;
  });
  c.count = take;
  for (int t = 0; t < take; ++t) {
    const auto o = static_cast<std::size_t>(order[static_cast<std::size_t>(t)]);
    c.i[static_cast<std::size_t>(t)] = ii[o];
    c.j[static_cast<std::size_t>(t)] = jj[o];
    c.e[static_cast<std::size_t>(t)] = lattice_point(ii[o], jj[o], step_m) - p;
  }
  require(take > 0, "coordinate beyond 100 km after quantisation");
}

void curve_errors(const PfsMap& map, const Quantised& q, double step_m, double& curve_m,
                  double& point_m) {
  curve_m = point_m = 0.0;
  const std::size_t n = q.n;
  if (n == 0) return;
  std::array<Vec2, kV2vMaxControlPoints> e;
  for (std::size_t i = 0; i < n; ++i) {
    e[i] = lattice_point(q.x[i], q.y[i], step_m) - map.control_points[i];
    point_m = std::max(point_m, e[i].norm());
  }
  if (map.degree != 2) {
    curve_m = point_m;
    return;
  }
  // Cheap lower bound first (knots and mid-segment points), then the exact maximum only where
  // the segment's convex hull (its Bezier points (e0+e1)/2, e1, (e1+e2)/2) could exceed it.
  double worst2 = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2& e0 = e[k];
    const Vec2& e1 = e[(k + 1) % n];
    const Vec2& e2 = e[(k + 2) % n];
    worst2 = std::max({worst2, (0.5 * (e0 + e1)).squaredNorm(),
                       (0.125 * (e0 + e2) + 0.75 * e1).squaredNorm()});
  }
  curve_m = std::sqrt(worst2);
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2& e0 = e[k];
    const Vec2& e1 = e[(k + 1) % n];
    const Vec2& e2 = e[(k + 2) % n];
    const double hull2 = std::max({(0.5 * (e0 + e1)).squaredNorm(), e1.squaredNorm(),
                                   (0.5 * (e1 + e2)).squaredNorm()});
    if (hull2 > curve_m * curve_m) curve_m = std::max(curve_m, segment_error(e0, e1, e2));
  }
}

}  // namespace pfs::v2v_detail
