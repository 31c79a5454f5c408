// V2V codec on REAL extractor output (v2v_real_maps.hpp: Willow windows, city grids). Every map
// must fit the payload budget of the DDS sample (188 bytes, docs/topics.md) and decode within
// the error bound of the step the sample carries; the sizes these maps need at the default
// (2 cm) step are measured and held to their current values so a regression shows. Known gap
// (docs/v2v-format.md): the extractor's jagged control polygons need 125-245 bytes at 2 cm, so
// most of them are coarsened.
#include "pfs/v2v_codec.hpp"

#include "v2v_real_maps.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <vector>

namespace pfs {
namespace {

constexpr std::size_t kPayloadBudget = 188;  // 200-byte CDR sample minus 12 bytes of envelope
constexpr double kMaxError_m = 0.02;
constexpr double kTol_m = 1e-9;

struct Worst {
  double point_m = 0.0;
  double center_m = 0.0;
};

Worst decode_and_compare(const PfsMap& map, const std::vector<std::uint8_t>& bytes,
                         V2vHeader& header) {
  PfsMap out;
  Worst w;
  const V2vDecodeResult r = decode_v2v(bytes, out, header);
  EXPECT_TRUE(r.ok()) << r.message;
  if (!r.ok()) return w;
  EXPECT_EQ(out.attributes, map.attributes);
  EXPECT_EQ(out.stamp_ns, map.stamp_ns);
  EXPECT_EQ(out.control_points.size(), map.control_points.size());
  EXPECT_EQ(out.primitives.size(), map.primitives.size());
  if (out.control_points.size() != map.control_points.size() ||
      out.primitives.size() != map.primitives.size())
    return w;
  for (std::size_t i = 0; i < out.control_points.size(); ++i)
    w.point_m = std::max(w.point_m, (out.control_points[i] - map.control_points[i]).norm());
  for (std::size_t i = 0; i < out.primitives.size(); ++i)
    w.center_m = std::max(w.center_m, (out.primitives[i].center_m - map.primitives[i].center_m).norm());
  return w;
}

std::size_t at(const std::vector<std::size_t>& sorted, double q) {
  return sorted[static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1))];
}

TEST(V2vRealMaps, ExtractorMapsFitTheBudgetWithinTheirStepsBound) {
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
  ASSERT_LE(v2v_max_position_error_m(opt.position_step_m), kMaxError_m);
  V2vEncodeOptions unbounded = opt;
  unbounded.max_bytes = 1000;

  std::vector<std::uint8_t> bytes;
  std::vector<std::size_t> needed, sent;
  std::vector<double> errors_m;
  std::size_t full = 0, within_2cm = 0;
  for (const v2v_test::RealMap& rm : corpus) {
    SCOPED_TRACE(rm.name);
    if (rm.map.control_points.size() == 70 && rm.map.primitives.size() == 5) ++full;
    // What the map needs at the default step (2 cm) ...
    V2vEncodeReport report;
    ASSERT_NO_THROW(encode_v2v(rm.map, 7, unbounded, bytes, &report));
    EXPECT_FALSE(report.coarsened);
    needed.push_back(bytes.size());
    V2vHeader header;
    const Worst at_default = decode_and_compare(rm.map, bytes, header);
    EXPECT_LE(std::max(at_default.point_m, at_default.center_m), kMaxError_m);

    // ... and what goes on the wire: within budget, within the bound of the step it carries.
    ASSERT_NO_THROW(encode_v2v(rm.map, 7, opt, bytes, &report));
    EXPECT_LE(bytes.size(), kPayloadBudget);
    sent.push_back(bytes.size());
    const Worst w = decode_and_compare(rm.map, bytes, header);
    EXPECT_DOUBLE_EQ(header.position_step_m, report.position_step_m);
    const double bound_m = v2v_max_position_error_m(header.position_step_m) + kTol_m;
    EXPECT_LE(w.point_m, bound_m);
    EXPECT_LE(w.center_m, bound_m);
    errors_m.push_back(std::max(w.point_m, w.center_m));
    if (!report.coarsened) {
      EXPECT_LE(std::max(w.point_m, w.center_m), kMaxError_m);
      ++within_2cm;
    }
  }
  std::sort(needed.begin(), needed.end());
  std::sort(sent.begin(), sent.end());
  std::sort(errors_m.begin(), errors_m.end());
  std::printf("[ v2v real ] %zu extractor maps (%zu with 70 points + 5 primitives)\n",
              corpus.size(), full);
  std::printf("[ v2v real ] bytes needed at 2 cm: min %zu median %zu p90 %zu max %zu\n",
              needed.front(), at(needed, 0.5), at(needed, 0.9), needed.back());
  std::printf("[ v2v real ] within %zu bytes: %zu of %zu at 2 cm; sent min %zu median %zu max "
              "%zu; error after decoding median %.3f p90 %.3f max %.3f m\n",
              kPayloadBudget, within_2cm, corpus.size(), sent.front(), at(sent, 0.5),
              sent.back(), errors_m[errors_m.size() / 2], errors_m[errors_m.size() * 9 / 10],
              errors_m.back());
  // Regression guards a few bytes above the measured values (full corpus: median 214, max 243;
  // the sanitizer build's quarter of the Willow windows: median 216): the coding must not get
  // worse on real maps, while an extractor change may move a map's size by a few bytes.
  EXPECT_LE(at(needed, 0.5), full_corpus ? 218u : 220u);
  EXPECT_LE(needed.back(), 247u);
  if (full_corpus) {
    EXPECT_GE(within_2cm, 4u);
  }
}

}  // namespace
}  // namespace pfs
