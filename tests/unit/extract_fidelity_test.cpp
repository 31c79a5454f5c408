// Fidelity on realistic grids: a synthetic city (blocks surrounded by free streets, parked cars,
// posts; 80 m x 80 m at 0.16 m, the default options) and the real Willow Garage SLAM map
// (local 24 m x 24 m windows around chosen poses, with a robot-sized disc). Thresholds sit a
// little below the measured values (docs/extraction.md lists them) so a regression fails.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "extract_test_grids.hpp"
#include "pfs/extract/extractor.hpp"
#include "pfs/metrics.hpp"

namespace pfs {
namespace {

using testgrids::TestGrid;

FidelityMetrics run(const TestGrid& g, const Pose2& ego, const ExtractorOptions& o) {
  Extractor ex(o);
  const ExtractionResult& r = ex.extract(g.view(), ego);
  EXPECT_TRUE(r.segment_found) << r.message;
  return evaluate_fidelity(r.map, g.view(), ex.relevant_free_mask(), o.occupied_threshold);
}

TEST(ExtractFidelity, SyntheticCity) {
  ExtractorOptions o;
  o.tracking = false;
  double sum = 0.0;
  int n = 0, k = 0;
  for (double block : {20.0, 28.0}) {
    for (double street : {8.0, 12.0}) {
      for (double shift : {0.0, 9.0}) {
        const TestGrid g = testgrids::city_grid(block, street, shift, 1u + static_cast<unsigned>(k++));
        const FidelityMetrics m = run(g, Pose2{shift, -10.0, M_PI / 2}, o);
        std::printf("city block %.0f street %.0f shift %.0f: IoU %.4f occupied %.4f%% boundary "
                    "mean %.2f m p95 %.2f m\n",
                    block, street, shift, m.iou, 100.0 * m.occupied_fraction, m.boundary_mean_m,
                    m.boundary_p95_m);
        EXPECT_GT(m.iou, 0.90);
        EXPECT_LT(m.occupied_fraction, 0.0025);
        EXPECT_LT(m.boundary_mean_m, 0.6);
        sum += m.iou;
        ++n;
      }
    }
  }
  std::printf("city mean IoU %.4f\n", sum / n);
  EXPECT_GT(sum / n, 0.925);
}

TEST(ExtractFidelity, WillowGarageSlamMap) {
  const TestGrid map = testgrids::load_trinary_pgm(
      std::string(PFS_FIXTURE_DIR) + "/willow/willow-2010-02-18-0.10.pgm", 0.10, Vec2(0, 0), 0.65,
      0.196);
  ASSERT_EQ(map.width, 566);
  ASSERT_EQ(map.height, 608);
  ExtractorOptions o;
  o.tracking = false;
  o.vehicle_radius_m = 0.3;  // a robot in an office, not a car
  struct Case {
    double x, y, yaw, min_iou;
  };
  // ego poses (m, rad in the map's frame) in corridors and rooms of the office
  const Case cases[] = {{20, 10, 1.57, 0.94}, {28, 5, 0.0, 0.94}, {30, 33, 2.8, 0.975},
                        {20, 45, -1.2, 0.88}, {40, 20, 1.57, 0.84}, {12, 30, 1.2, 0.80}};
  double sum = 0.0;
  for (const Case& c : cases) {
    const int c0 = std::max(0, static_cast<int>((c.x - 12) / 0.1));
    const int r0 = std::max(0, static_cast<int>((c.y - 12) / 0.1));
    const int c1 = std::min(map.width, static_cast<int>((c.x + 12) / 0.1));
    const int r1 = std::min(map.height, static_cast<int>((c.y + 12) / 0.1));
    TestGrid g(c1 - c0, r1 - r0, 0.1, Vec2(c0 * 0.1, r0 * 0.1));
    for (int r = r0; r < r1; ++r)
      for (int cc = c0; cc < c1; ++cc) g.at(cc - c0, r - r0) = map.p[static_cast<std::size_t>(r) * map.width + cc];
    const FidelityMetrics m = run(g, Pose2{c.x, c.y, c.yaw}, o);
    std::printf("willow (%.0f, %.0f): IoU %.4f occupied %.4f%% boundary mean %.3f m p95 %.3f m\n",
                c.x, c.y, m.iou, 100.0 * m.occupied_fraction, m.boundary_mean_m, m.boundary_p95_m);
    EXPECT_GT(m.iou, c.min_iou);
    EXPECT_LT(m.occupied_fraction, 0.0025);
    EXPECT_LT(m.boundary_p95_m, 0.6);
    sum += m.iou;
  }
  std::printf("willow mean IoU %.4f\n", sum / 6);
}

}  // namespace
}  // namespace pfs
