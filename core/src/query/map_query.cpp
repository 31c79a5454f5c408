// MapQuery: the free region's boundary as straight pieces in a uniform grid of cells.
//
// Inside/outside is the crossing parity H(p) of the horizontal half-line {y = p.y, x < p.x}
// with the boundary pieces, a piece crossing the line y = c when (a.y > c) != (b.y > c) (so a
// vertex on the line counts as below it and no crossing is counted twice). H is stored at every
// grid corner; a query walks from its cell's lower-left corner up the cell's left side and then
// right to the point, so it tests only the pieces of its own cell. The rasteriser counts the
// same crossings along its rows, so it agrees with is_free at every cell centre.
#include "pfs/map_query.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "pfs/bspline.hpp"

namespace pfs {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxPiecesPerSegment = 1024;
constexpr int kMaxCellsPerAxis = 4096;
constexpr int kMaxCircleSides = 4096;

double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// A primitive as the convex polygon the queries use (counter-clockwise): a rectangle's corners,
// or a circle's inscribed regular polygon whose sides stay within the flattening tolerance.
struct ConvexOutline {
  std::vector<Vec2> v;
  Vec2 lo = Vec2::Zero(), hi = Vec2::Zero();
};

ConvexOutline outline_of(const Primitive& p, double tol) {
  ConvexOutline o;
  if (p.kind == Primitive::Kind::kCircle) {
    if (!(p.radius_m > 0.0)) return o;
    // Chord sag r (1 - cos(pi / m)) <= tol.
    const double c = std::clamp(1.0 - tol / p.radius_m, -1.0, 1.0);
    const double half = std::acos(c);
    int m = half > 0.0 ? static_cast<int>(std::ceil(M_PI / half)) : kMaxCircleSides;
    m = std::clamp(m, 8, kMaxCircleSides);
    o.v.reserve(static_cast<std::size_t>(m));
    for (int k = 0; k < m; ++k) {
      const double a = 2.0 * M_PI * k / m;
      o.v.push_back(p.center_m + p.radius_m * Vec2(std::cos(a), std::sin(a)));
    }
  } else {
    if (!(p.length_m > 0.0) || !(p.width_m > 0.0)) return o;
    const Vec2 ax(std::cos(p.yaw_rad), std::sin(p.yaw_rad)), ay(-ax.y(), ax.x());
    const Vec2 hx = 0.5 * p.length_m * ax, hy = 0.5 * p.width_m * ay;
    o.v = {p.center_m - hx - hy, p.center_m + hx - hy, p.center_m + hx + hy,
           p.center_m - hx + hy};
  }
  o.lo = o.hi = o.v[0];
  for (const Vec2& q : o.v) {
    o.lo = o.lo.cwiseMin(q);
    o.hi = o.hi.cwiseMax(q);
  }
  return o;
}

// Parameter interval [u0, u1] of segment a + u (b - a), u in [0, 1], inside the closed convex
// polygon (Cyrus-Beck). False when the segment misses it.
bool clip_to_convex(const ConvexOutline& o, const Vec2& a, const Vec2& b, double& u0, double& u1) {
  u0 = 0.0;
  u1 = 1.0;
  const Vec2 d = b - a;
  const std::size_t m = o.v.size();
  for (std::size_t k = 0; k < m; ++k) {
    const Vec2& p = o.v[k];
    const Vec2 e = o.v[(k + 1) % m] - p;
    // Inside: cross(e, q - p) >= 0.
    const double num = cross(e, a - p);
    const double den = cross(e, d);
    if (den == 0.0) {
      if (num < 0.0) return false;
      continue;
    }
    const double u = -num / den;
    if (den > 0.0) {
      u0 = std::max(u0, u);
    } else {
      u1 = std::min(u1, u);
    }
    if (u0 > u1) return false;
  }
  return true;
}

bool boxes_overlap(const Vec2& lo1, const Vec2& hi1, const Vec2& lo2, const Vec2& hi2) {
  return lo1.x() <= hi2.x() && lo2.x() <= hi1.x() && lo1.y() <= hi2.y() && lo2.y() <= hi1.y();
}

// Removes from `keep` (sorted disjoint intervals of [0, 1]) the interval [c0, c1].
void subtract_interval(std::vector<std::array<double, 2>>& keep, double c0, double c1,
                       std::vector<std::array<double, 2>>& scratch) {
  scratch.clear();
  for (const auto& k : keep) {
    if (c1 <= k[0] || c0 >= k[1]) {
      scratch.push_back(k);
      continue;
    }
    if (c0 > k[0]) scratch.push_back({k[0], c0});
    if (c1 < k[1]) scratch.push_back({c1, k[1]});
  }
  keep.swap(scratch);
}

double point_segment_sq(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 d = b - a;
  const double len2 = d.squaredNorm();
  double u = len2 > 0.0 ? (p - a).dot(d) / len2 : 0.0;
  u = std::clamp(u, 0.0, 1.0);
  return (a + u * d - p).squaredNorm();
}

// The straight path origin + s * dir.
struct RayPath {
  Vec2 o, d;
  Vec2 point(double s) const { return o + s * d; }
  void bbox(double s0, double s1, Vec2& lo, Vec2& hi) const {
    const Vec2 p = point(s0), q = point(s1);
    lo = p.cwiseMin(q);
    hi = p.cwiseMax(q);
  }
  double hit(const Vec2& a, const Vec2& b) const {
    const Vec2 e = b - a;
    const double den = cross(d, e);
    if (den == 0.0) return kInf;  // parallel: a collinear overlap has no crossing of its own
    const Vec2 w = a - o;
    const double s = cross(w, e) / den;
    const double u = cross(w, d) / den;
    if (u < 0.0 || u > 1.0 || s < 0.0) return kInf;
    return s;
  }
  bool leaving(const Vec2& p, const Vec2& lo, const Vec2& hi) const {
    const Vec2 c = p.cwiseMax(lo).cwiseMin(hi);
    return d.dot(p - c) >= 0.0;
  }
};

// The arc from pose (p0, psi) with curvature k: position c + (sin(psi + k s), -cos(psi + k s)) / k.
struct ArcPath {
  Vec2 c;
  double psi, k, r;
  Vec2 point(double s) const {
    const double phi = psi + k * s;
    return c + Vec2(std::sin(phi), -std::cos(phi)) / k;
  }
  void bbox(double s0, double s1, Vec2& lo, Vec2& hi) const {
    const Vec2 p = point(s0), q = point(s1);
    const double len = s1 - s0;
    const double bulge = len <= M_PI * r ? len * len / (8.0 * r) : 2.0 * r;
    lo = p.cwiseMin(q) - Vec2::Constant(bulge);
    hi = p.cwiseMax(q) + Vec2::Constant(bulge);
  }
  double length_at(const Vec2& q) const {
    const Vec2 w = q - c;
    const double phi = std::atan2(k * w.x(), -k * w.y());
    double turn = k > 0.0 ? phi - psi : psi - phi;
    turn = std::fmod(turn, 2.0 * M_PI);
    if (turn < 0.0) turn += 2.0 * M_PI;
    return turn * r;
  }
  double hit(const Vec2& a, const Vec2& b) const {
    const Vec2 d = b - a, w = a - c;
    const double qa = d.squaredNorm();
    if (qa == 0.0) return kInf;
    const double qb = 2.0 * d.dot(w), qc = w.squaredNorm() - r * r;
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc < 0.0) return kInf;
    const double sq = std::sqrt(disc);
    double best = kInf;
    for (const double u : {(-qb - sq) / (2.0 * qa), (-qb + sq) / (2.0 * qa)}) {
      if (u < 0.0 || u > 1.0) continue;
      best = std::min(best, length_at(a + u * d));
    }
    return best;
  }
  bool leaving(const Vec2&, const Vec2&, const Vec2&) const { return false; }
};

void check_finite(const Vec2& v, const char* what) {
  if (!std::isfinite(v.x()) || !std::isfinite(v.y())) {
    throw std::invalid_argument(std::string("MapQuery: non-finite ") + what);
  }
}

// Douglas-Peucker on pts[first..last] (indices into a closed ring, last may exceed size):
// marks the vertices to keep in `keep`.
void douglas_peucker(const std::vector<Vec2>& pts, std::size_t first, std::size_t last,
                     double tol_sq, std::vector<std::uint8_t>& keep) {
  const std::size_t n = pts.size();
  std::vector<std::array<std::size_t, 2>> stack{{first, last}};
  while (!stack.empty()) {
    const auto [f, l] = stack.back();
    stack.pop_back();
    if (l <= f + 1) continue;
    const Vec2& a = pts[f % n];
    const Vec2& b = pts[l % n];
    double worst = -1.0;
    std::size_t at = f;
    for (std::size_t i = f + 1; i < l; ++i) {
      const double d = point_segment_sq(pts[i % n], a, b);
      if (d > worst) {
        worst = d;
        at = i;
      }
    }
    if (worst > tol_sq) {
      keep[at % n] = 1;
      stack.push_back({f, at});
      stack.push_back({at, l});
    }
  }
}

}  // namespace

std::string_view to_string(BoundarySource s) {
  switch (s) {
    case BoundarySource::kObstacle: return "obstacle";
    case BoundarySource::kUnknown: return "unknown";
    case BoundarySource::kPrimitive: return "primitive";
  }
  return "?";
}

std::size_t RegionPolygon::vertex_count() const {
  std::size_t n = outer.vertices.size();
  for (const PolygonRing& h : holes) n += h.vertices.size();
  return n;
}

MapQuery::MapQuery(const PfsMap& map, const MapQueryOptions& options)
    : map_(map), options_(options) {
  const double tol = options.flatten_tolerance_m;
  if (!(tol >= 1e-5 && tol <= 0.1)) {
    throw std::invalid_argument("MapQuery: flatten_tolerance_m outside [1e-5, 0.1]");
  }
  if (map.empty()) return;
  const int p = map.degree;
  if (p < 1 || p > kMaxBsplineDegree) {
    throw std::invalid_argument("MapQuery: degree " + std::to_string(p) + " outside [1, " +
                                std::to_string(kMaxBsplineDegree) + "]");
  }
  const std::size_t n = map.control_points.size();
  if (map.attributes.size() != n) {
    throw std::invalid_argument("MapQuery: attributes are not one per control point");
  }
  for (const Vec2& c : map.control_points) check_finite(c, "control point");
  for (const Primitive& q : map.primitives) {
    check_finite(q.center_m, "primitive centre");
    const double sizes[] = {q.radius_m, q.length_m, q.width_m, q.yaw_rad};
    for (double s : sizes) {
      if (!std::isfinite(s)) throw std::invalid_argument("MapQuery: non-finite primitive size");
    }
    if (q.radius_m < 0.0 || q.length_m < 0.0 || q.width_m < 0.0) {
      throw std::invalid_argument("MapQuery: negative primitive size");
    }
  }

  // 1. The curve, flattened: m pieces per segment, m from the chord-error bound.
  const auto& cp = map.control_points;
  for (std::size_t k = 0; k < n; ++k) {
    double second = 0.0;
    for (int i = 0; i + 2 <= p; ++i) {
      const Vec2 d2 = cp[(k + i) % n] - 2.0 * cp[(k + i + 1) % n] + cp[(k + i + 2) % n];
      second = std::max(second, d2.norm());
    }
    int m = 1;
    if (p >= 2) {
      m = static_cast<int>(std::ceil(std::sqrt(second / (8.0 * tol))));
      m = std::clamp(m, 1, kMaxPiecesPerSegment);
      // Odd degrees change the dominant control point at t = 1/2: a piece boundary there keeps
      // each piece's attribute single.
      if (p >= 3 && m % 2 == 1) ++m;
    }
    for (int i = 0; i < m; ++i) {
      curve_.push_back(evaluate_closed_bspline(cp, p, static_cast<int>(k), double(i) / m));
      const int owner = static_cast<int>((k + static_cast<std::size_t>(dominant_basis_offset(
                                                     p, (i + 0.5) / m))) % n);
      const BoundaryAttribute a = map.attributes[static_cast<std::size_t>(owner)];
      curve_ref_.push_back({a == BoundaryAttribute::kObstacle ? BoundarySource::kObstacle
                                                              : BoundarySource::kUnknown,
                            static_cast<std::uint32_t>(owner)});
    }
  }

  // 2. The curve alone in the grid, to tell which parts of the primitives' outlines lie inside it.
  const std::size_t nc = curve_.size();
  edges_.reserve(nc);
  for (std::size_t i = 0; i < nc; ++i) edges_.push_back({curve_[i], curve_[(i + 1) % nc], curve_ref_[i]});
  std::vector<ConvexOutline> outlines;
  outlines.reserve(map.primitives.size());
  for (const Primitive& q : map.primitives) outlines.push_back(outline_of(q, tol));
  if (outlines.empty()) {
    build_grid();
    return;
  }
  build_grid();

  std::vector<BoundaryEdge> region;
  std::vector<std::array<double, 2>> keep, scratch;
  // 2a. Curve pieces outside every primitive.
  for (const BoundaryEdge& e : edges_) {
    const Vec2 lo = e.a_m.cwiseMin(e.b_m), hi = e.a_m.cwiseMax(e.b_m);
    keep.assign(1, {0.0, 1.0});
    for (const ConvexOutline& o : outlines) {
      if (o.v.empty() || !boxes_overlap(lo, hi, o.lo, o.hi)) continue;
      double u0 = 0.0, u1 = 0.0;
      if (clip_to_convex(o, e.a_m, e.b_m, u0, u1)) subtract_interval(keep, u0, u1, scratch);
      if (keep.empty()) break;
    }
    const Vec2 d = e.b_m - e.a_m;
    for (const auto& k : keep) {
      region.push_back({k[0] == 0.0 ? e.a_m : Vec2(e.a_m + k[0] * d),
                        k[1] == 1.0 ? e.b_m : Vec2(e.a_m + k[1] * d), e.ref});
    }
  }
  // 2b. Primitive outline pieces inside the curve and in no other primitive.
  std::vector<double> cuts;
  for (std::size_t pi = 0; pi < outlines.size(); ++pi) {
    const ConvexOutline& o = outlines[pi];
    const std::size_t m = o.v.size();
    for (std::size_t k = 0; k < m; ++k) {
      const Vec2 a = o.v[k], b = o.v[(k + 1) % m], d = b - a;
      const Vec2 lo = a.cwiseMin(b), hi = a.cwiseMax(b);
      keep.assign(1, {0.0, 1.0});
      for (std::size_t pj = 0; pj < outlines.size() && !keep.empty(); ++pj) {
        if (pj == pi || outlines[pj].v.empty() || !boxes_overlap(lo, hi, outlines[pj].lo, outlines[pj].hi))
          continue;
        double u0 = 0.0, u1 = 0.0;
        if (clip_to_convex(outlines[pj], a, b, u0, u1)) subtract_interval(keep, u0, u1, scratch);
      }
      if (keep.empty()) continue;
      // Where the curve crosses this side.
      cuts.clear();
      const int i0 = std::clamp(static_cast<int>(std::floor((lo.x() - lo_m_.x()) * inv_cell_)), 0, nx_ - 1);
      const int i1 = std::clamp(static_cast<int>(std::floor((hi.x() - lo_m_.x()) * inv_cell_)), 0, nx_ - 1);
      const int j0 = std::clamp(static_cast<int>(std::floor((lo.y() - lo_m_.y()) * inv_cell_)), 0, ny_ - 1);
      const int j1 = std::clamp(static_cast<int>(std::floor((hi.y() - lo_m_.y()) * inv_cell_)), 0, ny_ - 1);
      for (int j = j0; j <= j1; ++j) {
        for (int i = i0; i <= i1; ++i) {
          const std::size_t c = static_cast<std::size_t>(j) * nx_ + i;
          for (std::uint32_t s = cell_start_[c]; s < cell_start_[c + 1]; ++s) {
            const BoundaryEdge& ce = edges_[cell_edges_[s]];
            const Vec2 e = ce.b_m - ce.a_m;
            const double den = cross(d, e);
            if (den == 0.0) continue;
            const Vec2 w = ce.a_m - a;
            const double u = cross(w, e) / den, v = cross(w, d) / den;
            if (u > 0.0 && u < 1.0 && v >= 0.0 && v <= 1.0) cuts.push_back(u);
          }
        }
      }
      std::sort(cuts.begin(), cuts.end());
      for (const auto& kk : keep) {
        double u = kk[0];
        auto it = std::upper_bound(cuts.begin(), cuts.end(), u);
        while (u < kk[1]) {
          const double next = (it != cuts.end() && *it < kk[1]) ? *it : kk[1];
          if (next > u) {
            const Vec2 pa = u == 0.0 ? a : Vec2(a + u * d);
            const Vec2 pb = next == 1.0 ? b : Vec2(a + next * d);
            if (is_free(0.5 * (pa + pb))) {
              region.push_back({pa, pb, {BoundarySource::kPrimitive, static_cast<std::uint32_t>(pi)}});
            }
          }
          u = next;
          if (it != cuts.end() && *it <= u) ++it;
        }
      }
    }
  }
  edges_.swap(region);
  build_grid();
}

void MapQuery::build_grid() {
  cell_start_.clear();
  cell_edges_.clear();
  cell_state_.clear();
  corner_parity_.clear();
  cell_gap_.clear();
  nx_ = ny_ = 0;
  if (edges_.empty()) return;
  Vec2 lo = edges_[0].a_m, hi = lo;
  double total = 0.0;
  for (const BoundaryEdge& e : edges_) {
    lo = lo.cwiseMin(e.a_m).cwiseMin(e.b_m);
    hi = hi.cwiseMax(e.a_m).cwiseMax(e.b_m);
    total += (e.b_m - e.a_m).norm();
  }
  const Vec2 ext = hi - lo;
  const double span = std::max({ext.x(), ext.y(), 1e-3});
  // Cells of a few mean edge lengths: a boundary cell holds a handful of pieces.
  double h = 3.0 * total / static_cast<double>(edges_.size());
  h = std::clamp(h, span / (kMaxCellsPerAxis - 2), span / 8.0);
  cell_m_ = h;
  inv_cell_ = 1.0 / h;
  // One empty cell of margin on every side: the outside border is known to be outside.
  lo_m_ = lo - Vec2::Constant(h);
  nx_ = static_cast<int>(std::floor(ext.x() * inv_cell_)) + 3;
  ny_ = static_cast<int>(std::floor(ext.y() * inv_cell_)) + 3;
  const std::size_t cells = static_cast<std::size_t>(nx_) * ny_;
  const double eps = 1e-9 * h;

  // Cells touched by each edge (closed cells, with a margin of eps): twice, count then fill.
  cell_start_.assign(cells + 1, 0);
  auto for_cells = [&](const BoundaryEdge& e, auto&& fn) {
    const Vec2 elo = e.a_m.cwiseMin(e.b_m), ehi = e.a_m.cwiseMax(e.b_m);
    const int i0 = std::max(0, static_cast<int>(std::floor((elo.x() - eps - lo_m_.x()) * inv_cell_)));
    const int i1 = std::min(nx_ - 1, static_cast<int>(std::floor((ehi.x() + eps - lo_m_.x()) * inv_cell_)));
    const int j0 = std::max(0, static_cast<int>(std::floor((elo.y() - eps - lo_m_.y()) * inv_cell_)));
    const int j1 = std::min(ny_ - 1, static_cast<int>(std::floor((ehi.y() + eps - lo_m_.y()) * inv_cell_)));
    const Vec2 d = e.b_m - e.a_m;
    const double len = d.norm();
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        if (len > 0.0 && (i1 > i0 || j1 > j0)) {
          // Separating axis along the edge's normal.
          const double x0 = lo_m_.x() + i * h - eps, y0 = lo_m_.y() + j * h - eps;
          const double x1 = x0 + h + 2 * eps, y1 = y0 + h + 2 * eps;
          double smin = kInf, smax = -kInf;
          for (const Vec2& q : {Vec2(x0, y0), Vec2(x1, y0), Vec2(x0, y1), Vec2(x1, y1)}) {
            const double s = cross(d, q - e.a_m);
            smin = std::min(smin, s);
            smax = std::max(smax, s);
          }
          if (smin > 0.0 || smax < 0.0) continue;
        }
        fn(static_cast<std::size_t>(j) * nx_ + i);
      }
    }
  };
  for (const BoundaryEdge& e : edges_) for_cells(e, [&](std::size_t c) { ++cell_start_[c + 1]; });
  for (std::size_t c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_edges_.resize(cell_start_[cells]);
  {
    std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t ei = 0; ei < edges_.size(); ++ei) {
      for_cells(edges_[ei], [&](std::size_t c) { cell_edges_[fill[c]++] = static_cast<std::uint32_t>(ei); });
    }
  }

  // H at the corners, row line by row line: the crossings of y = y_j, each claimed by the cell
  // whose x range holds it (the cells of row j hold every piece touching their bottom side).
  const int cx = nx_ + 1;
  corner_parity_.assign(static_cast<std::size_t>(cx) * (ny_ + 1), 0);
  std::vector<double> xs;
  for (int j = 0; j <= ny_; ++j) {
    row_crossings(std::min(j, ny_ - 1), lo_m_.y() + j * h, xs);
    std::size_t below = 0;
    for (int i = 0; i <= nx_; ++i) {
      const double x = lo_m_.x() + i * h;
      while (below < xs.size() && xs[below] < x) ++below;
      corner_parity_[static_cast<std::size_t>(j) * cx + i] = static_cast<std::uint8_t>(below & 1u);
    }
  }

  // Cell states and the Chebyshev distance (in cells) to the nearest boundary cell.
  cell_state_.resize(cells);
  cell_gap_.assign(cells, 255);
  for (int j = 0; j < ny_; ++j) {
    for (int i = 0; i < nx_; ++i) {
      const std::size_t c = static_cast<std::size_t>(j) * nx_ + i;
      if (cell_start_[c + 1] > cell_start_[c]) {
        cell_state_[c] = kBoundaryCell;
        cell_gap_[c] = 0;
      } else {
        cell_state_[c] = corner_parity_[static_cast<std::size_t>(j) * cx + i] ? kInside : kOutside;
      }
    }
  }
  auto relax = [&](int i, int j, int di, int dj) {
    const int a = i + di, b = j + dj;
    if (a < 0 || b < 0 || a >= nx_ || b >= ny_) return;
    std::uint8_t& g = cell_gap_[static_cast<std::size_t>(j) * nx_ + i];
    const int v = cell_gap_[static_cast<std::size_t>(b) * nx_ + a] + 1;
    if (v < g) g = static_cast<std::uint8_t>(v);
  };
  for (int j = 0; j < ny_; ++j) {
    for (int i = 0; i < nx_; ++i) {
      relax(i, j, -1, 0);
      relax(i, j, -1, -1);
      relax(i, j, 0, -1);
      relax(i, j, 1, -1);
    }
  }
  for (int j = ny_ - 1; j >= 0; --j) {
    for (int i = nx_ - 1; i >= 0; --i) {
      relax(i, j, 1, 0);
      relax(i, j, 1, 1);
      relax(i, j, 0, 1);
      relax(i, j, -1, 1);
    }
  }
}

void MapQuery::row_crossings(int row, double y, std::vector<double>& xs) const {
  xs.clear();
  for (int i = 0; i < nx_; ++i) {
    const double xa = lo_m_.x() + i * cell_m_, xb = i + 1 < nx_ ? xa + cell_m_ : kInf;
    const std::size_t c = static_cast<std::size_t>(row) * nx_ + i;
    for (std::uint32_t s = cell_start_[c]; s < cell_start_[c + 1]; ++s) {
      const BoundaryEdge& e = edges_[cell_edges_[s]];
      if ((e.a_m.y() > y) == (e.b_m.y() > y)) continue;
      const double x = e.a_m.x() + (y - e.a_m.y()) * (e.b_m.x() - e.a_m.x()) / (e.b_m.y() - e.a_m.y());
      // A piece spans several cells: the one whose x range holds the crossing claims it.
      if (x >= xa && x < xb) xs.push_back(x);
    }
  }
  std::sort(xs.begin(), xs.end());
}

bool MapQuery::parity_in_cell(int i, int j, const Vec2& p) const {
  const double x0 = lo_m_.x() + i * cell_m_, y0 = lo_m_.y() + j * cell_m_;
  const double px = p.x(), py = p.y();
  unsigned par = corner_parity_[static_cast<std::size_t>(j) * (nx_ + 1) + i];
  const std::size_t c = static_cast<std::size_t>(j) * nx_ + i;
  for (std::uint32_t s = cell_start_[c]; s < cell_start_[c + 1]; ++s) {
    const BoundaryEdge& e = edges_[cell_edges_[s]];
    const double ax = e.a_m.x(), ay = e.a_m.y(), bx = e.b_m.x(), by = e.b_m.y();
    // Up the cell's left side (just left of x0), from y0 to py.
    if ((ax < x0) != (bx < x0)) {
      const double y = ay + (x0 - ax) * (by - ay) / (bx - ax);
      par ^= static_cast<unsigned>(y > y0 && y <= py);
    }
    // Then right along y = py to the point.
    if ((ay > py) != (by > py)) {
      const double x = ax + (py - ay) * (bx - ax) / (by - ay);
      par ^= static_cast<unsigned>(x >= x0 && x < px);
    }
  }
  return par != 0;
}

bool MapQuery::is_free(const Vec2& p_m) const {
  const double fx = (p_m.x() - lo_m_.x()) * inv_cell_, fy = (p_m.y() - lo_m_.y()) * inv_cell_;
  // Also false for NaN and for an empty map (nx_ = 0).
  if (!(fx >= 0.0 && fy >= 0.0 && fx < nx_ && fy < ny_)) return false;
  const int i = static_cast<int>(fx), j = static_cast<int>(fy);
  const std::uint8_t s = cell_state_[static_cast<std::size_t>(j) * nx_ + i];
  if (s != kBoundaryCell) return s == kInside;
  return parity_in_cell(i, j, p_m);
}

double MapQuery::signed_distance(const Vec2& p_m, BoundaryRef* nearest) const {
  if (edges_.empty()) return -kInf;
  const Vec2 hi = lo_m_ + cell_m_ * Vec2(nx_, ny_);
  const Vec2 q = p_m.cwiseMax(lo_m_).cwiseMin(hi);
  const int ci = std::clamp(static_cast<int>((q.x() - lo_m_.x()) * inv_cell_), 0, nx_ - 1);
  const int cj = std::clamp(static_cast<int>((q.y() - lo_m_.y()) * inv_cell_), 0, ny_ - 1);
  double best = kInf;
  std::uint32_t best_edge = 0;
  const int rings = std::max(nx_, ny_);
  for (int r = cell_gap_[static_cast<std::size_t>(cj) * nx_ + ci]; r <= rings; ++r) {
    const int j0 = std::max(0, cj - r), j1 = std::min(ny_ - 1, cj + r);
    for (int j = j0; j <= j1; ++j) {
      const bool edge_row = j == cj - r || j == cj + r;
      const int step = edge_row ? 1 : std::max(1, 2 * r);
      for (int i = ci - r; i <= ci + r; i += step) {
        if (i < 0 || i >= nx_) continue;
        const std::size_t c = static_cast<std::size_t>(j) * nx_ + i;
        for (std::uint32_t s = cell_start_[c]; s < cell_start_[c + 1]; ++s) {
          const BoundaryEdge& e = edges_[cell_edges_[s]];
          const double d = point_segment_sq(p_m, e.a_m, e.b_m);
          if (d < best) {
            best = d;
            best_edge = cell_edges_[s];
          }
        }
      }
    }
    // Cells beyond ring r are at least r cells from q's cell, and p is no nearer than q to them.
    if (best < kInf && std::sqrt(best) <= r * cell_m_) break;
  }
  if (nearest) *nearest = edges_[best_edge].ref;
  const double d = std::sqrt(best);
  return is_free(p_m) ? d : -d;
}

template <class Path>
Clearance MapQuery::trace(const Path& path, double max_length_m) const {
  Clearance out;
  out.start_free = is_free(path.point(0.0));
  out.distance_m = max_length_m;
  out.point_m = path.point(max_length_m);
  if (edges_.empty()) return out;
  const Vec2 glo = lo_m_, ghi = lo_m_ + cell_m_ * Vec2(nx_, ny_);
  const double eps = 1e-9 * cell_m_;
  double best = kInf;
  std::uint32_t best_edge = 0;
  double s = 0.0;
  while (s < max_length_m) {
    const Vec2 p = path.point(s);
    const double fx = (p.x() - glo.x()) * inv_cell_, fy = (p.y() - glo.y()) * inv_cell_;
    if (!(fx >= 0.0 && fy >= 0.0 && fx < nx_ && fy < ny_)) {
      if (path.leaving(p, glo, ghi)) break;
      const Vec2 c = p.cwiseMax(glo).cwiseMin(ghi);
      // The border cells are empty, so a quarter cell into the grid is still safe.
      s += std::max((p - c).norm(), 0.25 * cell_m_);
      continue;
    }
    const int ci = static_cast<int>(fx), cj = static_cast<int>(fy);
    const int gap = cell_gap_[static_cast<std::size_t>(cj) * nx_ + ci];
    if (gap >= 2) {
      s += (gap - 1) * cell_m_;
      continue;
    }
    const double s1 = std::min(s + cell_m_, max_length_m);
    Vec2 blo, bhi;
    path.bbox(s, s1, blo, bhi);
    const int i0 = std::max(0, static_cast<int>(std::floor((blo.x() - eps - glo.x()) * inv_cell_)));
    const int i1 = std::min(nx_ - 1, static_cast<int>(std::floor((bhi.x() + eps - glo.x()) * inv_cell_)));
    const int j0 = std::max(0, static_cast<int>(std::floor((blo.y() - eps - glo.y()) * inv_cell_)));
    const int j1 = std::min(ny_ - 1, static_cast<int>(std::floor((bhi.y() + eps - glo.y()) * inv_cell_)));
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const std::size_t c = static_cast<std::size_t>(j) * nx_ + i;
        for (std::uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
          const BoundaryEdge& e = edges_[cell_edges_[k]];
          const double t = path.hit(e.a_m, e.b_m);
          if (t < best) {
            best = t;
            best_edge = cell_edges_[k];
          }
        }
      }
    }
    if (best <= s1) break;
    s = s1;
  }
  if (best <= max_length_m) {
    out.hit = true;
    out.distance_m = best;
    out.limit = edges_[best_edge].ref;
    out.point_m = path.point(best);
  }
  return out;
}

Clearance MapQuery::ray_clearance(const Vec2& origin_m, double heading_rad,
                                  double max_length_m) const {
  if (!(max_length_m >= 0.0) || !std::isfinite(max_length_m) || !std::isfinite(heading_rad)) {
    throw std::invalid_argument("MapQuery: ray length or heading not finite and >= 0");
  }
  return trace(RayPath{origin_m, Vec2(std::cos(heading_rad), std::sin(heading_rad))}, max_length_m);
}

Clearance MapQuery::arc_clearance(const Pose2& start, double curvature_1pm,
                                  double max_length_m) const {
  if (!(max_length_m >= 0.0) || !std::isfinite(max_length_m) || !is_finite(start) ||
      !std::isfinite(curvature_1pm)) {
    throw std::invalid_argument("MapQuery: arc start, curvature or length not finite");
  }
  // Below this a turn's deviation over 10 km is under 0.5 mm: the ray.
  if (std::abs(curvature_1pm) < 1e-11) return ray_clearance(start.position(), start.yaw_rad, max_length_m);
  const double k = curvature_1pm, r = 1.0 / std::abs(k);
  const Vec2 c = start.position() + Vec2(-std::sin(start.yaw_rad), std::cos(start.yaw_rad)) / k;
  return trace(ArcPath{c, start.yaw_rad, k, r}, std::min(max_length_m, 2.0 * M_PI * r));
}

RegionPolygon MapQuery::polygon(double tolerance_m, bool with_primitives,
                                bool split_at_attributes) const {
  const double tol = options_.flatten_tolerance_m;
  if (!(tolerance_m > tol) || !std::isfinite(tolerance_m)) {
    throw std::invalid_argument("MapQuery: polygon tolerance must exceed the flatten tolerance");
  }
  RegionPolygon out;
  out.tolerance_m = tolerance_m;
  if (curve_.empty()) return out;
  const std::size_t n = curve_.size();
  const double dp_sq = (tolerance_m - tol) * (tolerance_m - tol);
  std::vector<std::uint8_t> keep(n, 0);
  std::vector<std::size_t> breaks;
  for (std::size_t i = 0; split_at_attributes && i < n; ++i) {
    if (curve_ref_[i].source != curve_ref_[(i + n - 1) % n].source) breaks.push_back(i);
  }
  if (breaks.empty()) {
    std::size_t far = 0;
    for (std::size_t i = 1; i < n; ++i) {
      if ((curve_[i] - curve_[0]).squaredNorm() > (curve_[far] - curve_[0]).squaredNorm()) far = i;
    }
    breaks.push_back(0);
    if (far != 0) breaks.push_back(far);
  }
  for (std::size_t b = 0; b < breaks.size(); ++b) {
    const std::size_t f = breaks[b];
    const std::size_t l = b + 1 < breaks.size() ? breaks[b + 1] : breaks[0] + n;
    keep[f] = 1;
    douglas_peucker(curve_, f, l, dp_sq, keep);
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!keep[i]) continue;
    out.outer.vertices.push_back(curve_[i]);
    BoundaryRef ref = curve_ref_[i];
    // The edge spans pieces i .. up to the next kept vertex: unknown if any of them is.
    for (std::size_t k = (i + 1) % n; !keep[k] && ref.source != BoundarySource::kUnknown; k = (k + 1) % n) {
      if (curve_ref_[k].source == BoundarySource::kUnknown) ref = curve_ref_[k];
    }
    out.outer.edges.push_back(ref);
  }
  if (!with_primitives) return out;
  for (std::size_t pi = 0; pi < map_.primitives.size(); ++pi) {
    const Primitive& q = map_.primitives[pi];
    PolygonRing ring;
    const BoundaryRef ref{BoundarySource::kPrimitive, static_cast<std::uint32_t>(pi)};
    if (q.kind == Primitive::Kind::kRectangle) {
      if (!(q.length_m > 0.0 && q.width_m > 0.0)) continue;
      ring.vertices = outline_of(q, tol).v;
    } else {
      if (!(q.radius_m > 0.0)) continue;
      // Vertices at r + tol, sides' midpoints at (r + tol) cos(pi / m) >= r - tol.
      const double r = q.radius_m, rv = r + tolerance_m;
      const double c = (r - tolerance_m) / rv;
      int m = c <= 0.5 ? 3 : static_cast<int>(std::ceil(M_PI / std::acos(c)));
      m = std::clamp(m, 3, kMaxCircleSides);
      for (int k = 0; k < m; ++k) {
        const double a = 2.0 * M_PI * k / m;
        ring.vertices.push_back(q.center_m + rv * Vec2(std::cos(a), std::sin(a)));
      }
    }
    ring.edges.assign(ring.vertices.size(), ref);
    out.holes.push_back(std::move(ring));
  }
  return out;
}

std::optional<RegionPolygon> MapQuery::polygon_with_at_most(std::size_t max_vertices,
                                                            double max_tolerance_m,
                                                            bool with_primitives,
                                                            bool split_at_attributes) const {
  if (curve_.empty()) return std::nullopt;
  RegionPolygon best = polygon(max_tolerance_m, with_primitives, split_at_attributes);
  if (best.vertex_count() > max_vertices) return std::nullopt;
  double lo = options_.flatten_tolerance_m * 1.01, hi = max_tolerance_m;
  {
    RegionPolygon fine = polygon(lo, with_primitives, split_at_attributes);
    if (fine.vertex_count() <= max_vertices) return fine;
  }
  while (hi > lo * 1.01) {
    const double mid = std::sqrt(lo * hi);
    RegionPolygon p = polygon(mid, with_primitives, split_at_attributes);
    if (p.vertex_count() <= max_vertices) {
      hi = mid;
      best = std::move(p);
    } else {
      lo = mid;
    }
  }
  return best;
}

void MapQuery::rasterize(const RasterGeometry& g, std::span<std::uint8_t> cells,
                         std::uint8_t free_value, std::uint8_t other_value) const {
  if (g.width <= 0 || g.height <= 0 || g.stride < g.width || !(g.resolution_m > 0.0) ||
      !std::isfinite(g.resolution_m) || !std::isfinite(g.origin_m.x()) ||
      !std::isfinite(g.origin_m.y())) {
    throw std::invalid_argument("MapQuery: invalid raster geometry");
  }
  const std::size_t need = static_cast<std::size_t>(g.height - 1) * static_cast<std::size_t>(g.stride) +
                           static_cast<std::size_t>(g.width);
  if (cells.size() < need) throw std::invalid_argument("MapQuery: raster span too small");
  std::vector<double> xs;
  for (int row = 0; row < g.height; ++row) {
    std::uint8_t* dst = cells.data() + static_cast<std::ptrdiff_t>(row) * g.stride;
    std::fill(dst, dst + g.width, other_value);
    const double y = g.origin_m.y() + (row + 0.5) * g.resolution_m;
    const double fy = (y - lo_m_.y()) * inv_cell_;
    if (!(fy >= 0.0 && fy < ny_)) continue;
    row_crossings(static_cast<int>(fy), y, xs);
    // Cells whose centre has an odd number of crossings to its left.
    for (std::size_t k = 0; k + 1 < xs.size(); k += 2) {
      const double c0 = (xs[k] - g.origin_m.x()) / g.resolution_m - 0.5;
      const double c1 = (xs[k + 1] - g.origin_m.x()) / g.resolution_m - 0.5;
      // Centres x with xs[k] < x <= xs[k+1]: columns in (c0, c1].
      const double first = std::max(0.0, std::floor(c0) + 1.0);
      const double last = std::min(static_cast<double>(g.width - 1), std::floor(c1));
      for (double col = first; col <= last; col += 1.0) dst[static_cast<std::size_t>(col)] = free_value;
    }
  }
}

}  // namespace pfs
