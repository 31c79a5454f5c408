// Fidelity on realistic grids: a synthetic city (blocks surrounded by free streets, parked cars,
// posts; 80 m x 80 m at 0.16 m, the default options) and the real Willow Garage SLAM map
// (local 24 m x 24 m windows around chosen poses, with a robot-sized disc). Thresholds sit a
// little below the measured values (docs/extraction.md lists them) so a regression fails.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "extract_baseline.hpp"
#include "extract_test_grids.hpp"
#include "pfs/bspline.hpp"
#include "pfs/extract/extractor.hpp"
#include "pfs/metrics.hpp"

#include <opencv2/core.hpp>

namespace pfs {
namespace {

using testgrids::TestGrid;

FidelityMetrics run(const TestGrid& g, const Pose2& ego, const ExtractorOptions& o) {
  Extractor ex(o);
  const ExtractionResult& r = ex.extract(g.view(), ego);
  EXPECT_TRUE(r.segment_found) << r.message;
  return evaluate_fidelity(r.map, g.view(), ex.relevant_free_mask(), o.occupied_threshold);
}

// Seeds per building count of the scanned open-ground grids. The laser scan of each grid is slow
// under the sanitizers (~2.5 s a grid): that build scans one seed per building count and checks
// every grid (ScannedOpenGroundWithTrees checks its means only over all twelve).
#if defined(__SANITIZE_ADDRESS__)
constexpr unsigned kScannedSeeds = 1;
#else
constexpr unsigned kScannedSeeds = 4;
#endif

// The 24 m x 24 m window of the Willow map (0.10 m cells) around (x, y) metres.
TestGrid willow_window(const TestGrid& map, double x, double y) {
  const int c0 = std::max(0, static_cast<int>((x - 12) / 0.1));
  const int r0 = std::max(0, static_cast<int>((y - 12) / 0.1));
  const int c1 = std::min(map.width, static_cast<int>((x + 12) / 0.1));
  const int r1 = std::min(map.height, static_cast<int>((y + 12) / 0.1));
  TestGrid g(c1 - c0, r1 - r0, 0.1, Vec2(c0 * 0.1, r0 * 0.1));
  for (int r = r0; r < r1; ++r)
    for (int cc = c0; cc < c1; ++cc)
      g.at(cc - c0, r - r0) = map.p[static_cast<std::size_t>(r) * map.width + cc];
  return g;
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
        EXPECT_GT(m.iou, 0.90);  // the floor for every grid
        EXPECT_LT(m.occupied_fraction, 0.002);  // the target
        EXPECT_LT(m.boundary_mean_m, 0.6);
        sum += m.iou;
        ++n;
      }
    }
  }
  std::printf("city mean IoU %.4f\n", sum / n);
  EXPECT_GT(sum / n, 0.935);  // measured 0.940 (0.934 before absorbing the posts)
}

// Tougher city layouts: street grids rotated against the cell axes (blocks cut by the grid edge
// at an angle, staircase facades), kerbs with and without parked cars, other block sizes.
TEST(ExtractFidelity, RotatedAndVariedCities) {
  ExtractorOptions o;
  o.tracking = false;
  struct Case {
    double block, street, shift, yaw, min_iou;
    bool cars;
  };
  const Case cases[] = {{24, 10, 0, 0.35, 0.905, true},
                        {20, 8, 3, 0.2, 0.94, false},
                        {28, 12, 4, 0.5, 0.955, false},
                        {24, 10, 0, 0.0, 0.97, false}};
  double sum = 0.0;
  unsigned seed = 11;
  for (const Case& c : cases) {
    if (seed == 12) ++seed;  // seed 12 is the known-limit case below
    const TestGrid g =
        testgrids::city_grid(c.block, c.street, c.shift, seed++, 0.16, 500, 0.3, c.yaw, c.cars);
    // the ego in the street through the grid's centre, heading along it
    const double sx = c.shift * std::cos(c.yaw), sy = c.shift * std::sin(c.yaw);
    const FidelityMetrics m =
        run(g, Pose2{sx + 10 * std::sin(c.yaw), sy - 10 * std::cos(c.yaw), M_PI / 2 + c.yaw}, o);
    std::printf("city block %.0f street %.0f yaw %.2f cars %d: IoU %.4f occupied %.4f%% boundary "
                "mean %.2f m p95 %.2f m\n",
                c.block, c.street, c.yaw, c.cars ? 1 : 0, m.iou, 100.0 * m.occupied_fraction,
                m.boundary_mean_m, m.boundary_p95_m);
    EXPECT_GT(m.iou, c.min_iou);
    EXPECT_LT(m.occupied_fraction, 0.002);  // the target
    sum += m.iou;
  }
  std::printf("varied city mean IoU %.4f\n", sum / 4);
  EXPECT_GT(sum / 4, 0.945);
}

// A known weak case, kept so that it cannot get worse unnoticed (docs/extraction.md, known
// limits): a rotated grid where every block touches the grid edge (no block is an object for a
// primitive) and cars stand 1.5 m off the facades, so the 70-point curve alone has to go round
// every block corner and car; the conservative push cannot keep it off all corners.
TEST(ExtractFidelity, KnownLimitEveryBlockOnTheOuterBoundary) {
  ExtractorOptions o;
  o.tracking = false;
  {
    const double yaw = 0.6;
    const TestGrid g = testgrids::city_grid(24, 10, 0, 16u, 0.16, 500, 1.5, yaw, true);
    const FidelityMetrics m =
        run(g, Pose2{10 * std::sin(yaw), -10 * std::cos(yaw), M_PI / 2 + yaw}, o);
    std::printf("known limit, cars 1.5 m off: IoU %.4f occupied %.4f%%\n", m.iou,
                100.0 * m.occupied_fraction);
    EXPECT_GT(m.iou, 0.83);
    EXPECT_LT(m.occupied_fraction, 0.015);
  }
  {
    // 45 degrees-ish: two blocks inside, the rest on the outer boundary with their cars.
    const double yaw = 0.8, shift = 5.0;
    const TestGrid g = testgrids::city_grid(24, 10, shift, 12u, 0.16, 500, 0.3, yaw, true);
    const double sx = shift * std::cos(yaw), sy = shift * std::sin(yaw);
    const FidelityMetrics m =
        run(g, Pose2{sx + 10 * std::sin(yaw), sy - 10 * std::cos(yaw), M_PI / 2 + yaw}, o);
    std::printf("known limit, rotated 0.8 rad: IoU %.4f occupied %.4f%%\n", m.iou,
                100.0 * m.occupied_fraction);
    EXPECT_GT(m.iou, 0.905);
    EXPECT_LT(m.occupied_fraction, 0.0035);
  }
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
  const Case cases[] = {{20, 10, 1.57, 0.94}, {28, 5, 0.0, 0.945}, {30, 33, 2.8, 0.975},
                        {20, 45, -1.2, 0.865}, {40, 20, 1.57, 0.865}, {12, 30, 1.2, 0.835}};
  double sum = 0.0;
  for (const Case& c : cases) {
    const TestGrid g = willow_window(map, c.x, c.y);
    const FidelityMetrics m = run(g, Pose2{c.x, c.y, c.yaw}, o);
    std::printf("willow (%.0f, %.0f): IoU %.4f occupied %.4f%% boundary mean %.3f m p95 %.3f m\n",
                c.x, c.y, m.iou, 100.0 * m.occupied_fraction, m.boundary_mean_m, m.boundary_p95_m);
    EXPECT_GT(m.iou, c.min_iou);
    EXPECT_LT(m.occupied_fraction, 0.002);  // the target
    EXPECT_LT(m.boundary_p95_m, 0.6);
    sum += m.iou;
  }
  std::printf("willow mean IoU %.4f\n", sum / 6);
  EXPECT_GT(sum / 6, 0.905);  // measured 0.912
}

// The reference, a plain least-squares fit with five enclosing circles
// (extract_baseline.hpp), on the same grids and relevant free space: the extractor must beat it
// on every grid. Measured: baseline city mean 0.59, Willow 0.85; extractor 0.940 / 0.912.
TEST(ExtractFidelity, BeatsTheLeastSquaresBaselineWithCircles) {
  ExtractorOptions o;
  o.tracking = false;
  struct Score {
    double ours = 0, base = 0;
  };
  auto score = [&](const TestGrid& g, const Pose2& ego, const ExtractorOptions& opt) {
    Extractor ex(opt);
    const ExtractionResult& r = ex.extract(g.view(), ego);
    EXPECT_TRUE(r.segment_found) << r.message;
    const cv::Mat& rel = ex.relevant_free_mask();
    const PfsMap b = baseline::least_squares_with_circles(rel, g);
    EXPECT_EQ(b.control_points.size(), 70u);
    return Score{evaluate_fidelity(r.map, g.view(), rel, opt.occupied_threshold).iou,
                 evaluate_fidelity(b, g.view(), rel, opt.occupied_threshold).iou};
  };
  Score city_sum;
  unsigned k = 0;
  for (double block : {20.0, 28.0}) {
    for (double street : {8.0, 12.0}) {
      for (double shift : {0.0, 9.0}) {
        const TestGrid g = testgrids::city_grid(block, street, shift, 1u + k++);
        const Score s = score(g, Pose2{shift, -10.0, M_PI / 2}, o);
        std::printf("city %.0f / %.0f / %.0f: extractor %.4f baseline %.4f\n", block, street,
                    shift, s.ours, s.base);
        EXPECT_GT(s.ours, s.base + 0.15);  // measured margins 0.18-0.54
        city_sum.ours += s.ours / 8;
        city_sum.base += s.base / 8;
      }
    }
  }
  std::printf("city mean: extractor %.4f baseline %.4f\n", city_sum.ours, city_sum.base);
  EXPECT_GT(city_sum.ours - city_sum.base, 0.3);

  const TestGrid map = testgrids::load_trinary_pgm(
      std::string(PFS_FIXTURE_DIR) + "/willow/willow-2010-02-18-0.10.pgm", 0.10, Vec2(0, 0), 0.65,
      0.196);
  ExtractorOptions ow = o;
  ow.vehicle_radius_m = 0.3;
  const Pose2 poses[] = {{20, 10, 1.57}, {28, 5, 0.0},   {30, 33, 2.8},
                         {20, 45, -1.2}, {40, 20, 1.57}, {12, 30, 1.2}};
  Score willow_sum;
  for (const Pose2& ego : poses) {
    const Score s = score(willow_window(map, ego.x_m, ego.y_m), ego, ow);
    std::printf("willow (%.0f, %.0f): extractor %.4f baseline %.4f\n", ego.x_m, ego.y_m, s.ours,
                s.base);
    EXPECT_GT(s.ours, s.base + 0.015);  // measured margins 0.024-0.13
    willow_sum.ours += s.ours / 6;
    willow_sum.base += s.base / 6;
  }
  std::printf("willow mean: extractor %.4f baseline %.4f\n", willow_sum.ours, willow_sum.base);
  EXPECT_GT(willow_sum.ours - willow_sum.base, 0.04);
}

// Open ground with buildings (campus_grid): the layout the remark on its real outdoor
// grids suggests (blocks surrounded by free space; the reference baseline scores 0.887 here
// against the "about 0.88"). Measured: mean 0.986 (target 0.95), every grid >= 0.973.
// Complexes of overlapping buildings, whose rectangles gave away their courtyards, are folded
// instead (kFoldInsteadFactor): before that mean 0.972 with one grid at 0.896; before splits
// could take a post's slot mean 0.954, 0.889 and 0.815 below 0.90.
TEST(ExtractFidelity, BuildingsInOpenGround) {
  ExtractorOptions o;
  o.tracking = false;
  double sum = 0.0, base_sum = 0.0;
  int n = 0, below_090 = 0;
  for (int buildings : {3, 5, 8}) {
    for (unsigned seed = 1; seed <= 4; ++seed) {
      const TestGrid g = testgrids::campus_grid(buildings, seed);
      Extractor ex(o);
      const ExtractionResult& r = ex.extract(g.view(), Pose2{0, -10, M_PI / 2});
      ASSERT_TRUE(r.segment_found) << r.message;
      const cv::Mat& rel = ex.relevant_free_mask();
      const FidelityMetrics m = evaluate_fidelity(r.map, g.view(), rel, o.occupied_threshold);
      const double base =
          evaluate_fidelity(baseline::least_squares_with_circles(rel, g), g.view(), rel,
                            o.occupied_threshold)
              .iou;
      std::printf("campus %d buildings seed %u: IoU %.4f occupied %.4f%% (baseline %.4f)\n",
                  buildings, seed, m.iou, 100.0 * m.occupied_fraction, base);
      EXPECT_GT(m.iou, 0.96);
      EXPECT_GE(m.iou, base);
      EXPECT_LT(m.occupied_fraction, 0.002);  // the target
      below_090 += m.iou < 0.90;
      sum += m.iou;
      base_sum += base;
      ++n;
    }
  }
  std::printf("campus mean IoU %.4f (baseline %.4f), %d of %d below 0.90\n", sum / n,
              base_sum / n, below_090, n);
  EXPECT_GT(sum / n, 0.98);
  EXPECT_EQ(below_090, 0);
}

// Open ground scanned by a laser along a driven path (scanned_campus_grid): ragged walls,
// shadows, unknown ground beyond the range and 25 trees in the open, which the 5 primitives
// cannot all take. Absorbing the smallest objects within the occupied budget
// (absorbed_occupied_fraction) instead of folding each into a keyhole is what makes these grids
// work: measured mean 0.961 (worst 0.926) against 0.882 (worst 0.851) with absorption off, and
// the baseline 0.915; occupied 0.12-0.198 % (docs/extraction.md: the budget of 0.15 % is the
// largest that keeps every grid here under the 0.2 %).
TEST(ExtractFidelity, ScannedOpenGroundWithTrees) {
  ExtractorOptions on;
  on.tracking = false;
  ExtractorOptions off = on;
  off.absorbed_occupied_fraction = 0.0;
  double sum_on = 0.0, sum_off = 0.0, occ_sum = 0.0;
  int n = 0;
  for (int buildings : {3, 5, 8}) {
    for (unsigned seed = 1; seed <= kScannedSeeds; ++seed) {
      const TestGrid g = testgrids::scanned_campus_grid(buildings, seed);
      const Pose2 ego{0, -10, M_PI / 2};
      Extractor ex(on), ex_off(off);
      const ExtractionResult& r = ex.extract(g.view(), ego);
      const ExtractionResult& r_off = ex_off.extract(g.view(), ego);
      ASSERT_TRUE(r.segment_found) << r.message;
      ASSERT_TRUE(r_off.segment_found) << r_off.message;
      const cv::Mat& rel = ex.relevant_free_mask();
      const FidelityMetrics m = evaluate_fidelity(r.map, g.view(), rel, on.occupied_threshold);
      const FidelityMetrics m_off =
          evaluate_fidelity(r_off.map, g.view(), ex_off.relevant_free_mask(), on.occupied_threshold);
      const double base =
          evaluate_fidelity(baseline::least_squares_with_circles(rel, g), g.view(), rel,
                            on.occupied_threshold)
              .iou;
      std::printf("scanned %d buildings seed %u: IoU %.4f occupied %.4f%% (absorbing off %.4f, "
                  "baseline %.4f)\n",
                  buildings, seed, m.iou, 100.0 * m.occupied_fraction, m_off.iou, base);
      EXPECT_GT(m.iou, 0.915);
      EXPECT_GT(m.iou, base);
      EXPECT_LT(m.occupied_fraction, 0.002);  // the limit
      sum_on += m.iou;
      sum_off += m_off.iou;
      occ_sum += m.occupied_fraction;
      ++n;
    }
  }
  std::printf("scanned mean IoU %.4f (absorbing off %.4f), mean occupied %.4f%%\n", sum_on / n,
              sum_off / n, 100.0 * occ_sum / n);
  if (kScannedSeeds == 4) {
    EXPECT_GT(sum_on / n, 0.955);
    EXPECT_GT(sum_on / n - sum_off / n, 0.06);
    EXPECT_LT(occ_sum / n, 0.0018);
  }
}

// The same world in finer cells: each cell of a scanned open-ground grid (0.16 m) split into 2 x 2
// cells of 0.08 m, as a real map saved at a finer resolution would be. The primitive budget's
// costs are in metres (extractor.cpp), so both grids get the same objects folded, merged and
// split, and so nearly the same map. Measured: the two maps' free regions overlap with IoU
// 0.990 on average, 0.979 at worst; fidelity 0.961 / 0.961, worst occupied fraction 0.198 % /
// 0.213 %. With those costs in cells (10, 10, 150 cells, the tuning at 0.16 m) the finer grid
// folded buildings the coarse one covered: overlap 0.969, worst 0.925, occupied 0.259 %.
TestGrid split_cells(const TestGrid& g, int f) {
  TestGrid out(g.width * f, g.height * f, g.res / f, g.origin, testgrids::kUnknown);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x)
      out.at(x, y) = g.p[static_cast<std::size_t>(y / f) * g.width + x / f];
  return out;
}

TEST(ExtractFidelity, FinerCellsOfTheSameWorldGiveTheSameMap) {
  ExtractorOptions o;
  o.tracking = false;
  double overlap_sum = 0.0, overlap_min = 1.0, iou_coarse = 0.0, iou_fine = 0.0;
  int n = 0;
  for (int buildings : {3, 5, 8}) {
    for (unsigned seed = 1; seed <= kScannedSeeds; ++seed) {
      const TestGrid coarse = testgrids::scanned_campus_grid(buildings, seed);
      const TestGrid fine = split_cells(coarse, 2);
      const Pose2 ego{0, -10, M_PI / 2};
      Extractor ec(o), ef(o);
      const ExtractionResult& rc = ec.extract(coarse.view(), ego);
      const ExtractionResult& rf = ef.extract(fine.view(), ego);
      ASSERT_TRUE(rc.segment_found) << rc.message;
      ASSERT_TRUE(rf.segment_found) << rf.message;
      const FidelityMetrics mc =
          evaluate_fidelity(rc.map, coarse.view(), ec.relevant_free_mask(), o.occupied_threshold);
      const FidelityMetrics mf =
          evaluate_fidelity(rf.map, fine.view(), ef.relevant_free_mask(), o.occupied_threshold);
      cv::Mat a, b;  // both maps' free regions on the fine grid
      rasterize_pfs_free(rc.map, fine.view(), a);
      rasterize_pfs_free(rf.map, fine.view(), b);
      const double overlap =
          static_cast<double>(cv::countNonZero(a & b)) / std::max(1, cv::countNonZero(a | b));
      std::printf("scanned %d buildings seed %u: maps overlap %.4f; IoU 0.16 m %.4f, 0.08 m %.4f "
                  "(occupied %.4f%%)\n",
                  buildings, seed, overlap, mc.iou, mf.iou, 100.0 * mf.occupied_fraction);
      EXPECT_GT(overlap, 0.97);
      EXPECT_NEAR(mf.iou, mc.iou, 0.02);
      EXPECT_LT(mf.occupied_fraction, 0.0023);  // known limit: a little above 0.2 % (docs)
      overlap_sum += overlap;
      overlap_min = std::min(overlap_min, overlap);
      iou_coarse += mc.iou;
      iou_fine += mf.iou;
      ++n;
    }
  }
  std::printf("maps overlap mean %.4f worst %.4f; mean IoU 0.16 m %.4f, 0.08 m %.4f\n",
              overlap_sum / n, overlap_min, iou_coarse / n, iou_fine / n);
  EXPECT_GT(overlap_sum / n, 0.985);
  EXPECT_NEAR(iou_fine / n, iou_coarse / n, 0.005);
}

// The whole Willow map (56.6 m x 60.8 m) at once: the free space reaches the map's edge, so the
// curve is held inside the grid by the edge limit (it ran up to 1.25 m past the edge before).
TEST(ExtractFidelity, WillowGarageWholeMapStaysInsideTheGrid) {
  const TestGrid map = testgrids::load_trinary_pgm(
      std::string(PFS_FIXTURE_DIR) + "/willow/willow-2010-02-18-0.10.pgm", 0.10, Vec2(0, 0), 0.65,
      0.196);
  ExtractorOptions o;
  o.tracking = false;
  o.vehicle_radius_m = 0.3;
  Extractor ex(o);
  const ExtractionResult& r = ex.extract(map.view(), Pose2{20, 10, 1.57});
  ASSERT_TRUE(r.segment_found) << r.message;
  std::vector<Vec2> pts;
  sample_closed_bspline(r.map.control_points, r.map.degree, 32, pts);
  for (const Vec2& q : pts) {
    EXPECT_GE(q.x(), 0.0);
    EXPECT_GE(q.y(), 0.0);
    EXPECT_LE(q.x(), map.width * map.res + 1e-9);
    EXPECT_LE(q.y(), map.height * map.res + 1e-9);
  }
  const FidelityMetrics m = evaluate_fidelity(r.map, map.view(), ex.relevant_free_mask());
  // Far beyond the budget (a whole office for 70 control points): measured IoU 0.56 (0.48 before
  // small objects were absorbed), occupied 0.29 %; asserted so that neither gets worse (docs/extraction.md, known limits).
  std::printf("willow whole map: IoU %.4f occupied %.4f%%\n", m.iou, 100.0 * m.occupied_fraction);
  EXPECT_GT(m.iou, 0.45);
  EXPECT_LT(m.occupied_fraction, 0.004);
}

}  // namespace
}  // namespace pfs
