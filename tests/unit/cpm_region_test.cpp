// The map as an ETSI CPM perception region: at most 16 vertices in centimetres, within its
// stated error of the curve, shadowing exactly when an edge borders unknown space; and, for
// docs/consumers.md, its size and region error against the V2V sample at the same error (printed).
#include "pfs/cpm_region.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "pfs/bspline.hpp"
#include "pfs/v2v_codec.hpp"
#include "v2v_real_maps.hpp"
#include "v2v_test_maps.hpp"

namespace pfs {
namespace {

double seg_dist(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 d = b - a;
  const double u = std::clamp(d.squaredNorm() > 0 ? (p - a).dot(d) / d.squaredNorm() : 0.0, 0.0, 1.0);
  return (a + u * d - p).norm();
}

// IoU of two regions on a 10 cm raster over `map`'s box.
double iou(const MapQuery& a, const MapQuery& b, const PfsMap& map) {
  Vec2 lo = map.control_points[0], hi = lo;
  for (const Vec2& p : map.control_points) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  RasterGeometry g;
  g.resolution_m = 0.1;
  g.origin_m = lo - Vec2(1, 1);
  g.width = static_cast<int>((hi.x() - lo.x() + 2) / g.resolution_m);
  g.height = static_cast<int>((hi.y() - lo.y() + 2) / g.resolution_m);
  g.stride = g.width;
  std::vector<std::uint8_t> ra(static_cast<std::size_t>(g.width) * g.height), rb(ra.size());
  a.rasterize(g, ra, 1, 0);
  b.rasterize(g, rb, 1, 0);
  long both = 0, any = 0;
  for (std::size_t i = 0; i < ra.size(); ++i) both += ra[i] & rb[i], any += ra[i] | rb[i];
  return any ? static_cast<double>(both) / static_cast<double>(any) : 1.0;
}

PfsMap as_map(const CpmRegion& r) {
  PfsMap m;
  m.degree = 1;
  for (const auto& v : r.polygon_cm) m.control_points.emplace_back(0.01 * v[0], 0.01 * v[1]);
  m.attributes.assign(m.control_points.size(), BoundaryAttribute::kObstacle);
  return m;
}

TEST(CpmRegion, FitsTheCpmAndStaysWithinItsError) {
  std::mt19937_64 rng(16);
  std::vector<PfsMap> maps;
  for (int i = 0; i < 3; ++i) {
    maps.push_back(v2v_test::star_map(rng, v2v_test::Spacing::kCurvature, 0.05));
    maps.push_back(v2v_test::road_map(rng, v2v_test::Spacing::kCurvature, 0.05));
  }
#if !defined(__SANITIZE_ADDRESS__)  // ~10x slower there: the random maps only
  for (const auto& r : v2v_test::real_extractor_maps(32)) maps.push_back(r.map);
#endif
  double cpm_iou = 0, v2v_iou = 0, cpm_err = 0, v2v_bytes = 0;
  int n = 0;
  for (PfsMap& m : maps) {
    m.primitives.clear();  // a CPM region has no holes: compare curves only
    const MapQuery q(m);
    const auto r = to_cpm_region(q);
    ASSERT_TRUE(r.has_value());
    ASSERT_GE(r->polygon_cm.size(), 3u);
    ASSERT_LE(r->polygon_cm.size(), 16u);
    ASSERT_EQ(r->edges.size(), r->polygon_cm.size());
    bool unknown = false;
    for (BoundarySource s : r->edges) unknown = unknown || s == BoundarySource::kUnknown;
    EXPECT_EQ(r->shadowing_applies, unknown);
    EXPECT_EQ(r->confidence_percent, 95);
    // Every vertex within the stated error of the curve.
    std::vector<Vec2> dense;
    sample_closed_bspline(m.control_points, m.degree, 64, dense);
    for (const auto& v : r->polygon_cm) {
      const Vec2 p(0.01 * v[0], 0.01 * v[1]);
      double d = 1e300;
      for (std::size_t i = 0; i < dense.size(); ++i) d = std::min(d, seg_dist(p, dense[i], dense[(i + 1) % dense.size()]));
      EXPECT_LE(d, r->max_error_m + 1e-3);
    }
    // The V2V sample at the same error (its bound is 0.1 m at most).
    V2vEncodeOptions eo;
    eo.max_error_m = std::min(r->max_error_m, 0.1);
    eo.position_step_m = std::clamp(eo.max_error_m * std::sqrt(3.0), kV2vMinStep_m, kV2vMaxStep_m);
    std::vector<std::uint8_t> bytes;
    encode_v2v(m, 1, eo, bytes);
    PfsMap decoded;
    V2vHeader h;
    ASSERT_TRUE(decode_v2v(bytes, decoded, h));
    const MapQuery cpm(as_map(*r)), v2v(decoded);
    const double ci = iou(q, cpm, m), vi = iou(q, v2v, m);
    cpm_iou += ci, v2v_iou += vi, cpm_err += r->max_error_m, v2v_bytes += static_cast<double>(bytes.size());
    ++n;
    EXPECT_GE(vi, ci - 0.01);  // the V2V sample is at least as faithful
  }
  std::printf("CPM region (16 vertices): mean error %.3f m, mean IoU %.4f; V2V at that error: "
              "mean %.1f bytes, mean IoU %.4f (%d maps)\n",
              cpm_err / n, cpm_iou / n, v2v_bytes / n, v2v_iou / n, n);
}

TEST(CpmRegion, RejectsBadOptionsAndEmptyMaps) {
  PfsMap m;
  m.degree = 1;
  m.control_points = {{0, 0}, {4, 0}, {4, 4}, {0, 4}};
  m.attributes = {BoundaryAttribute::kObstacle, BoundaryAttribute::kUnknown,
                  BoundaryAttribute::kObstacle, BoundaryAttribute::kObstacle};
  const MapQuery q(m);
  CpmRegionOptions o;
  o.max_vertices = 17;
  EXPECT_THROW(to_cpm_region(q, o), std::invalid_argument);
  o.max_vertices = 16;
  o.confidence_percent = 0;
  EXPECT_THROW(to_cpm_region(q, o), std::invalid_argument);
  const auto r = to_cpm_region(q);
  ASSERT_TRUE(r.has_value());
  // The square exactly, in centimetres, its side x = 4 unknown.
  ASSERT_EQ(r->polygon_cm.size(), 4u);
  EXPECT_EQ(r->polygon_cm[1], (std::array<std::int32_t, 2>{400, 0}));
  EXPECT_TRUE(r->shadowing_applies);
  EXPECT_FALSE(to_cpm_region(MapQuery(PfsMap{})).has_value());
}

}  // namespace
}  // namespace pfs
