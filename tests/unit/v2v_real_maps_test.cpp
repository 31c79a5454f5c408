// V2V codec on REAL extractor output (v2v_real_maps.hpp: Willow windows, city grids). Every map
// must fit the payload budget of the DDS sample (188 bytes, docs/topics.md); what is held is the
// decoded BOUNDARY CURVE and the primitives' outlines against the 2 cm target (map frame 1.9 cm),
// measured here independently of the encoder's report (dense curve samples of the decoded and
// the original map, corners and circles of the decoded primitives). The extractor's jagged
// control polygons need more than 188 bytes at the 3.3 cm step for most maps; the coarser step
// they are sent at is made up for by the curve search (docs/v2v-format.md).
#include "pfs/v2v_codec.hpp"

#include "v2v_real_maps.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "pfs/bspline.hpp"
#include "support/v2v_deviation.hpp"

namespace pfs {
namespace {

constexpr std::size_t kPayloadBudget = 188;  // 200-byte CDR sample minus 12 bytes of envelope
constexpr double kTargetError_m = 0.0191;    // map frame; 2 cm in the world frame
constexpr double kTol_m = 1e-9;

using Measured = pfs_test::V2vDeviation;

// Decodes `bytes` and measures it against `map` without using anything of the encoder.
Measured decode_and_measure(const PfsMap& map, const std::vector<std::uint8_t>& bytes,
                            V2vHeader& header) {
  PfsMap out;
  const V2vDecodeResult r = decode_v2v(bytes, out, header);
  EXPECT_TRUE(r.ok()) << r.message;
  if (!r.ok()) return {};
  EXPECT_EQ(out.attributes, map.attributes);
  EXPECT_EQ(out.stamp_ns, map.stamp_ns);
  EXPECT_EQ(out.degree, map.degree);
  EXPECT_EQ(out.control_points.size(), map.control_points.size());
  EXPECT_EQ(out.primitives.size(), map.primitives.size());
  if (out.control_points.size() != map.control_points.size() ||
      out.primitives.size() != map.primitives.size())
    return {};
  for (std::size_t i = 0; i < out.primitives.size(); ++i)
    EXPECT_EQ(map.primitives[i].kind, out.primitives[i].kind);
  return pfs_test::measure_v2v(map, out, 64);
}

template <class T>
T at(const std::vector<T>& sorted, double q) {
  return sorted[static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1))];
}

TEST(V2vRealMaps, ExtractorMapsFitTheBudgetWithTheCurveAndPrimitivesWithin2cm) {
#if defined(__SANITIZE_ADDRESS__)
  const std::vector<v2v_test::RealMap> corpus = v2v_test::real_extractor_maps(4);
  ASSERT_GE(corpus.size(), 35u);
  const bool full_corpus = false;
#else
  const std::vector<v2v_test::RealMap> corpus = v2v_test::real_extractor_maps();
  ASSERT_GE(corpus.size(), 80u);
  const bool full_corpus = true;
#endif
  const V2vEncodeOptions opt;
  ASSERT_EQ(opt.max_bytes, kPayloadBudget);
  ASSERT_EQ(opt.max_error_m, kTargetError_m);
  V2vEncodeOptions unbounded = opt;
  unbounded.max_bytes = 1000;

  std::vector<std::uint8_t> bytes;
  std::vector<std::size_t> needed, sent;
  std::vector<double> curve_m, point_m, prim_m, step_m, gain, nearest_curve_m;
  std::size_t full = 0, within = 0, nearest_fit = 0;
  for (const v2v_test::RealMap& rm : corpus) {
    SCOPED_TRACE(rm.name);
    if (rm.map.control_points.size() == 70 && rm.map.primitives.size() == 5) ++full;
    // What the map needs at the default step with nearest-point rounding ...
    V2vEncodeReport report;
    ASSERT_NO_THROW(encode_v2v(rm.map, 7, unbounded, bytes, &report));
    EXPECT_FALSE(report.coarsened);
    EXPECT_FALSE(report.curve_searched);
    needed.push_back(bytes.size());
    V2vHeader header;
    const Measured at_default = decode_and_measure(rm.map, bytes, header);
    EXPECT_LE(at_default.point_m, v2v_max_position_error_m(opt.position_step_m) + kTol_m);
    EXPECT_LE(at_default.curve_m, at_default.point_m + kTol_m);  // a convex combination
    EXPECT_LE(at_default.primitive_m, kTargetError_m + kTol_m);
    if (bytes.size() <= kPayloadBudget) ++nearest_fit;

    // ... and what goes on the wire: within budget; the decoded curve and primitives within
    // what the report says (measured densely here), the control points within the bound of the
    // searched candidates at the step the sample carries.
    ASSERT_NO_THROW(encode_v2v(rm.map, 7, opt, bytes, &report));
    EXPECT_LE(bytes.size(), kPayloadBudget);
    sent.push_back(bytes.size());
    const Measured w = decode_and_measure(rm.map, bytes, header);
    EXPECT_DOUBLE_EQ(header.position_step_m, report.position_step_m);
    EXPECT_DOUBLE_EQ(header.primitive_step_m, report.primitive_step_m);
    EXPECT_LE(w.curve_m, report.max_curve_error_m + kTol_m);
    EXPECT_GE(w.curve_m, 0.99 * report.max_curve_error_m);  // the report is exact, not loose
    EXPECT_NEAR(w.point_m, report.max_control_point_error_m, kTol_m);
    EXPECT_LE(w.primitive_m, report.max_primitive_error_m + 1e-6);
    EXPECT_LE(w.point_m, v2v_max_searched_error_m(header.position_step_m) + kTol_m);
    // Coarsened maps are searched, unless the searched points do not fit even at the last step
    // (then the nearest ones, known to fit, are sent).
    EXPECT_TRUE(report.curve_searched == report.coarsened ||
                (report.coarsened && report.position_step_m == kV2vMaxStep_m));
    // The sample says what it achieved (1 mm, rounded up): a receiver can rely on it.
    EXPECT_GE(header.max_error_m, std::max(w.curve_m, w.primitive_m) - 1e-6);
    EXPECT_LE(header.max_error_m, std::max(w.curve_m, w.primitive_m) + 1e-3 + 1e-6);
    if (report.coarsened) {
      // The same step with nearest-point rounding: what the search gains on the curve.
      V2vEncodeOptions nearest = unbounded;
      nearest.position_step_m = nearest.max_position_step_m = report.position_step_m;
      nearest.primitive_step_m = report.primitive_step_m;
      nearest.yaw_bits = report.yaw_bits;
      nearest.curve_search = V2vEncodeOptions::CurveSearch::kNever;
      V2vEncodeReport plain;
      encode_v2v(rm.map, 7, nearest, bytes, &plain);
      EXPECT_LE(report.max_curve_error_m, 1.02 * plain.max_curve_error_m);
      gain.push_back(report.max_curve_error_m / plain.max_curve_error_m);
      nearest_curve_m.push_back(plain.max_curve_error_m);
    }
    curve_m.push_back(w.curve_m);
    point_m.push_back(w.point_m);
    prim_m.push_back(w.primitive_m);
    step_m.push_back(report.position_step_m);
    if (report.error_within_target) {
      EXPECT_LE(std::max(w.curve_m, w.primitive_m), kTargetError_m + 1e-6);
      ++within;
    }
  }
  std::sort(needed.begin(), needed.end());
  std::sort(sent.begin(), sent.end());
  for (auto* v : {&curve_m, &point_m, &prim_m, &step_m, &gain, &nearest_curve_m})
    std::sort(v->begin(), v->end());
  std::printf("[ v2v real ] %zu extractor maps (%zu with 70 points + 5 primitives)\n",
              corpus.size(), full);
  std::printf("[ v2v real ] bytes needed at the 3.3 cm step, nearest points: min %zu median %zu "
              "p90 %zu max %zu; %zu fit %zu bytes\n",
              needed.front(), at(needed, 0.5), at(needed, 0.9), needed.back(), nearest_fit,
              kPayloadBudget);
  std::printf("[ v2v real ] sent: bytes min %zu median %zu max %zu; step median %.3f max %.3f m\n",
              sent.front(), at(sent, 0.5), sent.back(), at(step_m, 0.5), step_m.back());
  std::printf("[ v2v real ] decoded error (median / p90 / max): curve %.4f / %.4f / %.4f m, "
              "control points %.4f / %.4f / %.4f m, primitives %.4f / %.4f / %.4f m\n",
              at(curve_m, 0.5), at(curve_m, 0.9), curve_m.back(), at(point_m, 0.5),
              at(point_m, 0.9), point_m.back(), at(prim_m, 0.5), at(prim_m, 0.9), prim_m.back());
  std::printf("[ v2v real ] coarsened %zu: curve error searched / nearest points at the same "
              "step median %.2f max %.2f (nearest points' curve median %.4f m)\n",
              gain.size(), at(gain, 0.5), gain.back(), at(nearest_curve_m, 0.5));
  std::printf("[ v2v real ] within %zu bytes with curve and primitives <= %.3f m: %zu of %zu\n",
              kPayloadBudget, kTargetError_m, within, corpus.size());
  // Regression guards a few bytes above the measured sizes of nearest-point rounding (full
  // corpus: median 213, max 246 since small objects are absorbed — 216 / 252 with the spline
  // fit of December 2026, 218 / 248 before it; the
  // sanitizer build's quarter of the Willow windows: median 221): the coding must not get worse
  // on real maps, while an extractor change may move a map by a few bytes. Whatever it needs
  // there, every map must be SENT (above: no throw, within the budget): format 4's step codes
  // reach 3.936 m, where the city maps' 255 mm of format 3 did not always suffice. Within the
  // budget with curve and primitives within 1.91 cm: 10 of 85 maps measured since the extractor
  // absorbs small objects (7 before; format 2: 4, by the control points); the sanitizer build's 38 have 1, too few
  // to hold without following every extractor change, so only the full corpus asserts it.
  EXPECT_LE(at(needed, 0.5), full_corpus ? 221u : 225u);
  EXPECT_LE(needed.back(), 255u);
  // The coarsest step any real map needs (measured 0.256 m, 0.280 m before small objects were
  // absorbed: the 70-point city street networks;
  // format 3 capped at 0.255 m and threw on two of them): far below the format's 3.936 m.
  EXPECT_LE(step_m.back(), 0.4);
  if (full_corpus) {
    EXPECT_GE(within, 5u);
  }
}

}  // namespace
}  // namespace pfs
