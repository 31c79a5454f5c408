// MapQuery against hand-drawn answers and against a dense reference (the curve sampled at 256
// points per segment, even-odd; primitives exact) on random maps (stars and road junctions, 70
// control points, 5 primitives) and real extractor maps (Willow office windows, city grids).
// Tolerances: the query's flattening tolerance is 0.5 mm, so is_free may differ from the
// reference only within 1.5 mm of the boundary, distances within 1.5 mm, clearances within the
// reference's 4 mm march step.
#include "pfs/map_query.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "pfs/bspline.hpp"
#include "v2v_real_maps.hpp"
#include "v2v_test_maps.hpp"

namespace pfs {
namespace {

PfsMap square_map(double side, BoundaryAttribute a = BoundaryAttribute::kObstacle) {
  PfsMap m;
  m.degree = 1;
  m.control_points = {{0, 0}, {side, 0}, {side, side}, {0, side}};
  m.attributes.assign(4, a);
  return m;
}

TEST(MapQuery, SquareWithCircleKnownAnswers) {
  PfsMap m = square_map(10.0);
  // Degree 1: segment k runs from P_k to P_k+1 and belongs to P_k (the tie at t = 1/2 goes to
  // the lower index), so the side x = 10 is "unknown".
  m.attributes[1] = BoundaryAttribute::kUnknown;
  m.primitives.push_back(Primitive::circle({5.5, 5.0}, 1.0));
  const MapQuery q(m);
  EXPECT_TRUE(q.is_free({1.0, 1.0}));
  EXPECT_FALSE(q.is_free({5.5, 5.0}));   // in the circle
  EXPECT_FALSE(q.is_free({11.0, 5.0}));  // beyond the curve
  EXPECT_FALSE(q.is_free({-1e9, 5.0}));
  EXPECT_FALSE(q.is_free({NAN, 5.0}));
  EXPECT_NEAR(q.signed_distance({2.0, 5.0}), 2.0, 1e-9);
  EXPECT_NEAR(q.signed_distance({3.5, 5.0}), 1.0, 1e-3);  // to the circle
  EXPECT_NEAR(q.signed_distance({12.0, 5.0}), -2.0, 1e-9);
  BoundaryRef ref;
  EXPECT_NEAR(q.signed_distance({4.0, 5.0}, &ref), 0.5, 1e-3);
  EXPECT_EQ(ref.source, BoundarySource::kPrimitive);
  EXPECT_NEAR(q.signed_distance({9.0, 5.0}, &ref), 1.0, 1e-9);
  EXPECT_EQ(ref.source, BoundarySource::kUnknown);
  EXPECT_EQ(ref.index, 1u);

  // Along +x from (2, 5): the circle's left side at x = 4.5.
  Clearance c = q.ray_clearance({2.0, 5.0}, 0.0, 50.0);
  ASSERT_TRUE(c.hit);
  EXPECT_TRUE(c.start_free);
  EXPECT_NEAR(c.distance_m, 2.5, 1e-3);
  EXPECT_EQ(c.limit.source, BoundarySource::kPrimitive);
  EXPECT_EQ(c.limit.index, 0u);
  // Along -y from (2, 5): the side y = 0, P_0's.
  c = q.ray_clearance({2.0, 5.0}, -M_PI / 2, 50.0);
  ASSERT_TRUE(c.hit);
  EXPECT_NEAR(c.distance_m, 5.0, 1e-9);
  EXPECT_EQ(c.limit.source, BoundarySource::kObstacle);
  EXPECT_EQ(c.limit.index, 0u);
  // Along +x from (2, 8): the unknown side x = 10.
  c = q.ray_clearance({2.0, 8.0}, 0.0, 50.0);
  EXPECT_NEAR(c.distance_m, 8.0, 1e-9);
  EXPECT_EQ(c.limit.source, BoundarySource::kUnknown);
  // Too short to reach anything.
  c = q.ray_clearance({2.0, 5.0}, 0.0, 2.0);
  EXPECT_FALSE(c.hit);
  EXPECT_DOUBLE_EQ(c.distance_m, 2.0);

  // A left turn of radius 3 from (2, 2) heading +x (centre (2, 5)) meets the circle where
  // |p - (2, 5)| = 3 and |p - (5.5, 5)| = 1: x = 2 + 20.25/7, after the turn phi with
  // sin(phi) = (x - 2) / 3 and phi < pi / 2: path length 3 phi.
  c = q.arc_clearance({2.0, 2.0, 0.0}, 1.0 / 3.0, 50.0);
  ASSERT_TRUE(c.hit);
  EXPECT_NEAR(c.distance_m, 3.0 * std::asin((20.25 / 7.0) / 3.0), 2e-3);
  EXPECT_EQ(c.limit.source, BoundarySource::kPrimitive);
  // A right turn of radius 1 from (5, 2) heading +y (centre (6, 2)) stays clear of the square's
  // sides and of the circle: no hit within one full turn.
  c = q.arc_clearance({5.0, 2.0, M_PI / 2}, -1.0, 50.0);
  EXPECT_FALSE(c.hit);
  EXPECT_NEAR(c.distance_m, 2.0 * M_PI, 1e-9);
  EXPECT_NEAR((c.point_m - Vec2(5.0, 2.0)).norm(), 0.0, 1e-9);
}

TEST(MapQuery, EmptyMapHasNothingFree) {
  const MapQuery q{PfsMap{}};
  EXPECT_FALSE(q.is_free({0, 0}));
  EXPECT_FALSE(q.ray_clearance({0, 0}, 0.0, 10.0).hit);
  EXPECT_EQ(q.signed_distance({0, 0}), -std::numeric_limits<double>::infinity());
  EXPECT_FALSE(q.polygon_with_at_most(16, 1.0).has_value());
}

TEST(MapQuery, RejectsBadMaps) {
  PfsMap m = square_map(4.0);
  m.attributes.pop_back();
  EXPECT_THROW(MapQuery{m}, std::invalid_argument);
  m = square_map(4.0);
  m.degree = 0;
  EXPECT_THROW(MapQuery{m}, std::invalid_argument);
  m = square_map(4.0);
  m.control_points[2].x() = NAN;
  EXPECT_THROW(MapQuery{m}, std::invalid_argument);
  m = square_map(4.0);
  m.primitives.push_back(Primitive::circle({1, 1}, -1.0));
  EXPECT_THROW(MapQuery{m}, std::invalid_argument);
  EXPECT_THROW((MapQuery{square_map(4.0), MapQueryOptions{0.0}}), std::invalid_argument);
}

// ---- The dense reference ------------------------------------------------------------------

bool in_primitive(const Primitive& p, const Vec2& q) {
  const Vec2 d = q - p.center_m;
  if (p.kind == Primitive::Kind::kCircle) return d.norm() <= p.radius_m;
  const double c = std::cos(p.yaw_rad), s = std::sin(p.yaw_rad);
  return std::abs(c * d.x() + s * d.y()) <= 0.5 * p.length_m &&
         std::abs(-s * d.x() + c * d.y()) <= 0.5 * p.width_m;
}

double seg_dist(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 d = b - a;
  const double u = std::clamp(d.squaredNorm() > 0 ? (p - a).dot(d) / d.squaredNorm() : 0.0, 0.0, 1.0);
  return (a + u * d - p).norm();
}

double primitive_outline_dist(const Primitive& p, const Vec2& q) {
  if (p.kind == Primitive::Kind::kCircle) return std::abs((q - p.center_m).norm() - p.radius_m);
  const Vec2 ax(std::cos(p.yaw_rad), std::sin(p.yaw_rad)), ay(-ax.y(), ax.x());
  const Vec2 hx = 0.5 * p.length_m * ax, hy = 0.5 * p.width_m * ay;
  const Vec2 c[4] = {p.center_m - hx - hy, p.center_m + hx - hy, p.center_m + hx + hy,
                     p.center_m - hx + hy};
  double d = 1e300;
  for (int k = 0; k < 4; ++k) d = std::min(d, seg_dist(q, c[k], c[(k + 1) % 4]));
  return d;
}

struct Reference {
  const PfsMap& map;
  std::vector<Vec2> dense;
  std::vector<BoundarySource> source;  // per dense piece
  // Pieces by y band, for the even-odd test.
  double y0 = 0, band = 1;
  std::vector<std::vector<std::size_t>> bands;

  explicit Reference(const PfsMap& m) : map(m) {
    sample_closed_bspline(m.control_points, m.degree, 256, dense);
    const std::size_t n = m.control_points.size();
    for (std::size_t i = 0; i < dense.size(); ++i) {
      const std::size_t k = i / 256;
      const double t = (static_cast<double>(i % 256) + 0.5) / 256.0;
      const std::size_t owner = (k + static_cast<std::size_t>(dominant_basis_offset(m.degree, t))) % n;
      source.push_back(m.attributes[owner] == BoundaryAttribute::kObstacle ? BoundarySource::kObstacle
                                                                           : BoundarySource::kUnknown);
    }
    double lo = 1e300, hi = -1e300;
    for (const Vec2& p : dense) lo = std::min(lo, p.y()), hi = std::max(hi, p.y());
    y0 = lo - 1.0;
    band = (hi - lo + 2.0) / 512.0;
    bands.resize(512);
    for (std::size_t i = 0; i < dense.size(); ++i) {
      const Vec2& a = dense[i];
      const Vec2& b = dense[(i + 1) % dense.size()];
      const auto b0 = static_cast<std::size_t>((std::min(a.y(), b.y()) - y0) / band);
      const auto b1 = static_cast<std::size_t>((std::max(a.y(), b.y()) - y0) / band);
      for (std::size_t k = b0; k <= b1 && k < bands.size(); ++k) bands[k].push_back(i);
    }
  }
  bool inside_curve(const Vec2& p) const {
    const double f = (p.y() - y0) / band;
    if (!(f >= 0 && f < static_cast<double>(bands.size()))) return false;
    bool in = false;
    for (std::size_t i : bands[static_cast<std::size_t>(f)]) {
      const Vec2& a = dense[i];
      const Vec2& b = dense[(i + 1) % dense.size()];
      if ((a.y() > p.y()) == (b.y() > p.y())) continue;
      if (a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y()) < p.x()) in = !in;
    }
    return in;
  }
  bool is_free(const Vec2& p) const {
    if (!inside_curve(p)) return false;
    for (const Primitive& q : map.primitives)
      if (in_primitive(q, p)) return false;
    return true;
  }
  double curve_dist(const Vec2& p, std::size_t* piece = nullptr) const {
    double d = 1e300;
    for (std::size_t i = 0; i < dense.size(); ++i) {
      const double e = seg_dist(p, dense[i], dense[(i + 1) % dense.size()]);
      if (e < d) {
        d = e;
        if (piece) *piece = i;
      }
    }
    return d;
  }
  // Distance to the nearest curve or primitive outline: a bound on how near the boundary is.
  double any_boundary_dist(const Vec2& p) const {
    double d = curve_dist(p);
    for (const Primitive& q : map.primitives) d = std::min(d, primitive_outline_dist(q, p));
    return d;
  }
};

// Sanitizer builds run about 10x slower (and extracting the real maps is most of it there):
// they check every 2nd random map only.
#if defined(__SANITIZE_ADDRESS__)
constexpr std::size_t kMapStride = 2;
constexpr bool kRealMaps = false;
#else
constexpr std::size_t kMapStride = 1;
constexpr bool kRealMaps = true;
#endif

struct NamedMap {
  std::string name;
  PfsMap map;
};

std::vector<NamedMap> corpus() {
  std::vector<NamedMap> out;
  std::mt19937_64 rng(23);
  for (int i = 0; i < 4; ++i) {
    out.push_back({"star" + std::to_string(i), v2v_test::star_map(rng, v2v_test::Spacing::kCurvature, 0.05)});
    out.push_back({"road" + std::to_string(i), v2v_test::road_map(rng, v2v_test::Spacing::kCurvature, 0.05)});
  }
  if (kRealMaps) {
    for (const v2v_test::RealMap& r : v2v_test::real_extractor_maps(16)) out.push_back({r.name, r.map});
  }
  std::vector<NamedMap> kept;
  for (std::size_t i = 0; i < out.size(); i += kMapStride) kept.push_back(std::move(out[i]));
  return kept;
}

const std::vector<NamedMap>& maps() {
  static const std::vector<NamedMap> m = corpus();
  return m;
}

void bbox(const PfsMap& m, Vec2& lo, Vec2& hi) {
  lo = hi = m.control_points[0];
  for (const Vec2& p : m.control_points) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
}

TEST(MapQueryReference, IsFreeAndSignedDistance) {
  ASSERT_GE(maps().size(), kRealMaps ? 12u : 4u);
  std::mt19937_64 rng(7);
  int checked = 0, near_boundary = 0;
  for (const NamedMap& nm : maps()) {
    const MapQuery q(nm.map);
    const Reference ref(nm.map);
    Vec2 lo, hi;
    bbox(nm.map, lo, hi);
    std::uniform_real_distribution<double> ux(lo.x() - 2, hi.x() + 2), uy(lo.y() - 2, hi.y() + 2);
    std::uniform_int_distribution<std::size_t> pick(0, ref.dense.size() - 1);
    std::normal_distribution<double> off(0.0, 0.01);
    for (int k = 0; k < 300; ++k) {
      // Half uniformly in the box, half within centimetres of the curve.
      const Vec2 p = k % 2 ? Vec2(ux(rng), uy(rng)) : Vec2(ref.dense[pick(rng)] + Vec2(off(rng), off(rng)));
      const bool want = ref.is_free(p);
      ++checked;
      if (q.is_free(p) != want) {
        ++near_boundary;
        EXPECT_LT(ref.any_boundary_dist(p), 1.5e-3) << nm.name << " at " << p.transpose();
      }
      if (k % 10 == 0) {
        const double sd = q.signed_distance(p);
        EXPECT_EQ(sd > 0, q.is_free(p)) << nm.name;
        if (want) {
          // Inside, the distance to the complement is the nearest of curve and primitives.
          double d = ref.curve_dist(p);
          for (const Primitive& pr : nm.map.primitives) d = std::min(d, primitive_outline_dist(pr, p));
          EXPECT_NEAR(sd, d, 1.5e-3) << nm.name << " at " << p.transpose();
        }
      }
    }
  }
  // Most points near the curve are decided exactly like the reference.
  EXPECT_LT(near_boundary, checked / 100);
}

// First change of the reference's state along a path, marched at 4 mm.
template <class At>
double reference_crossing(const Reference& ref, const At& at, double max_len, bool& found) {
  const bool start = ref.is_free(at(0.0));
  constexpr double kStep = 0.004;
  for (double s = kStep; s <= max_len; s += kStep) {
    if (ref.is_free(at(s)) != start) {
      found = true;
      return s;
    }
  }
  found = false;
  return max_len;
}

TEST(MapQueryReference, RayAndArcClearance) {
  std::mt19937_64 rng(11);
  int rays = 0, source_agree = 0, hits = 0;
  for (const NamedMap& nm : maps()) {
    const MapQuery q(nm.map);
    const Reference ref(nm.map);
    Vec2 lo, hi;
    bbox(nm.map, lo, hi);
    std::uniform_real_distribution<double> ux(lo.x(), hi.x()), uy(lo.y(), hi.y()), yaw(-M_PI, M_PI);
    std::uniform_real_distribution<double> curv(-0.2, 0.2);
    for (int k = 0; k < 12; ++k) {
      Vec2 o;
      do o = Vec2(ux(rng), uy(rng));
      while (!ref.is_free(o) || ref.any_boundary_dist(o) < 0.01);
      const double h = yaw(rng);
      const double kappa = k % 2 ? curv(rng) : 0.0;
      const double len = 30.0;
      const Clearance c = kappa == 0.0 ? q.ray_clearance(o, h, len) : q.arc_clearance({o.x(), o.y(), h}, kappa, len);
      auto at = [&](double s) -> Vec2 {
        if (kappa == 0.0) return o + s * Vec2(std::cos(h), std::sin(h));
        const double phi = h + kappa * s;
        return o + Vec2(std::sin(phi) - std::sin(h), -std::cos(phi) + std::cos(h)) / kappa;
      };
      bool found = false;
      const double want = reference_crossing(ref, at, std::min(len, kappa == 0.0 ? len : 2 * M_PI / std::abs(kappa)), found);
      ++rays;
      ASSERT_TRUE(c.start_free) << nm.name;
      ASSERT_EQ(c.hit, found) << nm.name << " ray " << k << " at " << o.transpose() << " h " << h << " k " << kappa;
      if (!found) continue;
      ++hits;
      EXPECT_LE(c.distance_m, want + 1e-3) << nm.name << " ray " << k;
      // At a grazing crossing the 0.5 mm boundary tolerance is stretched along the path.
      EXPECT_GE(c.distance_m, want - 0.004 - 0.02) << nm.name << " ray " << k;
      EXPECT_LT(ref.any_boundary_dist(c.point_m), 1.5e-3) << nm.name << " ray " << k;
      EXPECT_LT((c.point_m - at(c.distance_m)).norm(), 1e-6);
      // What limits it: the nearest of the curve and the primitive outlines at the crossing.
      std::size_t piece = 0;
      double best = ref.curve_dist(c.point_m, &piece);
      BoundarySource src = ref.source[piece];
      for (std::size_t p = 0; p < nm.map.primitives.size(); ++p) {
        const double d = primitive_outline_dist(nm.map.primitives[p], c.point_m);
        if (d < best) best = d, src = BoundarySource::kPrimitive;
      }
      source_agree += src == c.limit.source;
    }
  }
  EXPECT_GT(hits, rays / 2);
  EXPECT_GE(source_agree, hits * 95 / 100);
}

TEST(MapQueryReference, RasterAgreesWithIsFree) {
  for (const NamedMap& nm : maps()) {
    const MapQuery q(nm.map);
    Vec2 lo, hi;
    bbox(nm.map, lo, hi);
    RasterGeometry g;
    g.resolution_m = 0.37;
    g.origin_m = lo - Vec2(1.3, 0.9);
    g.width = static_cast<int>((hi.x() - lo.x()) / g.resolution_m) + 6;
    g.height = static_cast<int>((hi.y() - lo.y()) / g.resolution_m) + 6;
    g.stride = g.width + 3;
    std::vector<std::uint8_t> cells(static_cast<std::size_t>(g.stride) * g.height, 7);
    q.rasterize(g, cells, 1, 0);
    int free = 0, mismatch = 0;
    for (int r = 0; r < g.height; ++r) {
      for (int c = 0; c < g.width; ++c) {
        const Vec2 centre = g.origin_m + g.resolution_m * Vec2(c + 0.5, r + 0.5);
        const std::uint8_t v = cells[static_cast<std::size_t>(r) * g.stride + c];
        free += v == 1;
        mismatch += (v == 1) != q.is_free(centre);
      }
      EXPECT_EQ(cells[static_cast<std::size_t>(r) * g.stride + g.width], 7);  // padding untouched
    }
    EXPECT_EQ(mismatch, 0) << nm.name;
    EXPECT_GT(free, 0) << nm.name;
  }
  EXPECT_THROW(MapQuery(square_map(3)).rasterize(RasterGeometry{2, 2, 2, 1.0, {0, 0}}, std::span<std::uint8_t>()),
               std::invalid_argument);
}

TEST(MapQueryReference, PolygonWithinTolerance) {
  for (const NamedMap& nm : maps()) {
    const MapQuery q(nm.map);
    const Reference ref(nm.map);
    for (const double tol : {0.02}) {
      const RegionPolygon poly = q.polygon(tol);
      const auto& v = poly.outer.vertices;
      ASSERT_GE(v.size(), 3u);
      ASSERT_EQ(poly.outer.edges.size(), v.size());
      ASSERT_EQ(poly.holes.size(), nm.map.primitives.size());
      // Polygon -> curve: points along every edge near the curve.
      for (std::size_t i = 0; i < v.size(); i += 5) {
        const Vec2 a = v[i], b = v[(i + 1) % v.size()];
        for (double u : {0.0, 0.37, 0.81})
          EXPECT_LE(ref.curve_dist(a + u * (b - a)), tol + 1e-4) << nm.name;
      }
      // Curve -> polygon.
      for (std::size_t i = 0; i < ref.dense.size(); i += 331) {
        double d = 1e300;
        for (std::size_t k = 0; k < v.size(); ++k) d = std::min(d, seg_dist(ref.dense[i], v[k], v[(k + 1) % v.size()]));
        EXPECT_LE(d, tol + 1e-4) << nm.name;
      }
      // Primitive rings near their outlines.
      for (std::size_t p = 0; p < poly.holes.size(); ++p) {
        const auto& hv = poly.holes[p].vertices;
        for (std::size_t k = 0; k < hv.size(); ++k) {
          const Vec2 mid = 0.5 * (hv[k] + hv[(k + 1) % hv.size()]);
          EXPECT_LE(primitive_outline_dist(nm.map.primitives[p], hv[k]), tol + 1e-9);
          EXPECT_LE(primitive_outline_dist(nm.map.primitives[p], mid), tol + 1e-9);
        }
      }
    }
    // At most 16 vertices (the CPM's polygon) for the curve alone: the smallest tolerance found.
    const auto k16 = q.polygon_with_at_most(16, 50.0, false);
    if (k16) {
      EXPECT_LE(k16->vertex_count(), 16u) << nm.name;
      if (k16->tolerance_m > 0.01) {
        EXPECT_GT(q.polygon(k16->tolerance_m / 1.05, false).vertex_count(), 16u) << nm.name;
      }
    }
  }
}

}  // namespace
}  // namespace pfs
