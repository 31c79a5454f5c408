// Single-frame extraction on synthetic grids with known answers.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "extract_test_grids.hpp"
#include "pfs/bspline.hpp"
#include "pfs/extract/extractor.hpp"
#include "pfs/metrics.hpp"
#include <opencv2/core.hpp>

namespace pfs {
namespace {

using testgrids::kFree;
using testgrids::kOcc;
using testgrids::kUnknown;
using testgrids::TestGrid;

ExtractorOptions single_frame() {
  ExtractorOptions o;
  o.tracking = false;
  return o;
}

// 40 m x 40 m around the origin at 0.16 m.
TestGrid small_grid(float fill = kUnknown) { return TestGrid(250, 250, 0.16, Vec2(-20, -20), fill); }

bool pfs_free_at(const cv::Mat& pfs, const TestGrid& g, double x, double y) {
  int c, r;
  if (!g.cell_of(Vec2(x, y), c, r)) return false;
  return pfs.at<std::uint8_t>(r, c) != 0;
}

bool relevant_at(const Extractor& ex, const TestGrid& g, double x, double y) {
  int c, r;
  if (!g.cell_of(Vec2(x, y), c, r)) return false;
  return ex.relevant_free_mask().at<std::uint8_t>(r, c) != 0;
}

TestGrid straight_road() {
  TestGrid g = small_grid();
  g.rect(-20, -4, 20, 4, kFree);
  g.rect(-20, 4, 20, 4.4, kOcc);
  g.rect(-20, -4.4, 20, -4, kOcc);
  return g;
}

TEST(ExtractPipeline, StraightRoadBetweenGuardrails) {
  const TestGrid g = straight_road();
  Extractor ex(single_frame());
  const ExtractionResult& r = ex.extract(g.view(), Pose2{-15, 0, 0});
  ASSERT_TRUE(r.segment_found) << r.message;
  EXPECT_EQ(r.map.control_points.size(), 70u);
  EXPECT_EQ(r.map.attributes.size(), 70u);
  EXPECT_TRUE(r.map.primitives.empty());
  const FidelityMetrics m = evaluate_fidelity(r.map, g.view(), ex.relevant_free_mask());
  EXPECT_GT(m.iou, 0.97);
  EXPECT_LT(m.occupied_fraction, 0.002);
  EXPECT_LT(m.boundary_mean_m, 0.12);
  // The whole road is relevant; nothing beyond the guardrails is.
  EXPECT_TRUE(relevant_at(ex, g, 0, 0));
  EXPECT_TRUE(relevant_at(ex, g, 19.9, 0));  // up to the grid's edge
  EXPECT_TRUE(relevant_at(ex, g, 0, 3.9));   // up to the guardrail
  EXPECT_FALSE(relevant_at(ex, g, 0, 5));
  // The curve stays between the guardrails.
  for (const Vec2& p : r.map.control_points) {
    EXPECT_LT(std::abs(p.y()), 4.3) << p.transpose();
  }
  cv::Mat pfs;
  rasterize_pfs_free(r.map, g.view(), pfs);
  EXPECT_TRUE(pfs_free_at(pfs, g, 0, 0));
  EXPECT_TRUE(pfs_free_at(pfs, g, 15, -3.5));
  EXPECT_FALSE(pfs_free_at(pfs, g, 0, 4.2));
}

TEST(ExtractPipeline, TJunctionIncludesTheBranch) {
  TestGrid g = straight_road();
  g.rect(-4, 4, 4, 20, kFree);  // branch to +y, through the guardrail
  g.rect(-4.4, 4, -4, 20, kOcc);
  g.rect(4, 4, 4.4, 20, kOcc);
  Extractor ex(single_frame());
  const ExtractionResult& r = ex.extract(g.view(), Pose2{-15, 0, 0});
  ASSERT_TRUE(r.segment_found);
  cv::Mat pfs;
  rasterize_pfs_free(r.map, g.view(), pfs);
  EXPECT_TRUE(pfs_free_at(pfs, g, 0, 15));
  EXPECT_TRUE(pfs_free_at(pfs, g, 15, 0));
  const FidelityMetrics m = evaluate_fidelity(r.map, g.view(), ex.relevant_free_mask());
  EXPECT_GT(m.iou, 0.95);
  EXPECT_LT(m.occupied_fraction, 0.002);
}

TEST(ExtractPipeline, TurnBlockedByObstaclesIsNotRelevant) {
  TestGrid g = straight_road();
  g.rect(-4, 4, 4, 20, kFree);
  g.rect(-4.4, 4, -4, 20, kOcc);
  g.rect(4, 4, 4.4, 20, kOcc);
  // Three posts across the branch entrance leave gaps of 1.6 m, narrower than the vehicle.
  for (double x : {-3.2, 0.0, 3.2}) g.rect(x - 0.8, 5, x + 0.8, 6, kOcc);
  Extractor ex(single_frame());
  const ExtractionResult& r = ex.extract(g.view(), Pose2{-15, 0, 0});
  ASSERT_TRUE(r.segment_found);
  EXPECT_FALSE(relevant_at(ex, g, 0, 12));
  cv::Mat pfs;
  rasterize_pfs_free(r.map, g.view(), pfs);
  EXPECT_FALSE(pfs_free_at(pfs, g, 0, 12));
  EXPECT_TRUE(pfs_free_at(pfs, g, 10, 0));
  EXPECT_TRUE(r.map.primitives.empty());  // the posts belong to the outer boundary
}

TEST(ExtractPipeline, ObstaclesSurroundedByFreeSpaceBecomePrimitives) {
  TestGrid g = small_grid();
  g.rect(-20, -9, 20, 9, kFree);
  g.rect(-20, 9, 20, 9.4, kOcc);
  g.rect(-20, -9.4, 20, -9, kOcc);
  g.disc(0, 3, 1.0, kOcc);                                     // round: a tree, a pole
  g.rotated_rect(8, -3, 3.0, 1.5, 30.0 * M_PI / 180.0, kOcc);  // a box at 30 degrees
  Extractor ex(single_frame());
  const ExtractionResult& r = ex.extract(g.view(), Pose2{-15, 0, 0});
  ASSERT_TRUE(r.segment_found);
  ASSERT_EQ(r.map.primitives.size(), 2u);
  const Primitive* circle = nullptr;
  const Primitive* rect = nullptr;
  for (const Primitive& p : r.map.primitives) {
    if (p.kind == Primitive::Kind::kCircle) circle = &p;
    if (p.kind == Primitive::Kind::kRectangle) rect = &p;
  }
  ASSERT_NE(circle, nullptr);
  ASSERT_NE(rect, nullptr);
  EXPECT_NEAR(circle->center_m.x(), 0.0, 0.15);
  EXPECT_NEAR(circle->center_m.y(), 3.0, 0.15);
  EXPECT_GE(circle->radius_m, 0.98);
  EXPECT_LE(circle->radius_m, 1.25);
  EXPECT_NEAR(rect->center_m.x(), 8.0, 0.15);
  EXPECT_NEAR(rect->center_m.y(), -3.0, 0.15);
  EXPECT_NEAR(rect->length_m, 3.0, 0.3);
  EXPECT_NEAR(rect->width_m, 1.5, 0.3);
  double dyaw = std::fmod(rect->yaw_rad - 30.0 * M_PI / 180.0 + 2 * M_PI, M_PI);
  if (dyaw > M_PI / 2) dyaw -= M_PI;
  EXPECT_LT(std::abs(dyaw), 6.0 * M_PI / 180.0);
  cv::Mat pfs;
  rasterize_pfs_free(r.map, g.view(), pfs);
  EXPECT_FALSE(pfs_free_at(pfs, g, 0, 3));
  EXPECT_FALSE(pfs_free_at(pfs, g, 8, -3));
  EXPECT_TRUE(pfs_free_at(pfs, g, 0, 6));  // free space around the obstacles stays free
  const FidelityMetrics m = evaluate_fidelity(r.map, g.view(), ex.relevant_free_mask());
  EXPECT_GT(m.iou, 0.96);
  EXPECT_EQ(m.occupied_cells, 0);
}

TEST(ExtractPipeline, MorePrimitivesThanBudgetStayConservative) {
  TestGrid g = small_grid();
  g.rect(-20, -9, 20, 9, kFree);
  for (int k = 0; k < 8; ++k) g.disc(-14 + 4.0 * k, (k % 2) ? 4 : -4, 0.3 + 0.1 * k, kOcc);
  ExtractorOptions o = single_frame();
  o.max_primitives = 3;
  Extractor ex(o);
  const ExtractionResult& r = ex.extract(g.view(), Pose2{-18, 0, 0});
  ASSERT_TRUE(r.segment_found);
  ASSERT_EQ(r.map.primitives.size(), 3u);
  // The three largest objects get the primitives.
  for (const Primitive& p : r.map.primitives) EXPECT_GT(p.center_m.x(), 5.0);
  const FidelityMetrics m = evaluate_fidelity(r.map, g.view(), ex.relevant_free_mask());
  EXPECT_LT(m.occupied_fraction, 0.002);
  EXPECT_GT(m.iou, 0.9);
}

// Objects that get no primitive: with no absorbing budget every one is cut out of the free
// region by a keyhole; with a budget the smallest are left inside the curve, smallest first,
// until their occupied cells would exceed it; max_absorbed_hole_area_m2 caps the size.
TEST(ExtractPipeline, SmallObjectsAreAbsorbedSmallestFirstWithinTheBudget) {
  TestGrid g = small_grid(kFree);
  const Vec2 centre[8] = {{-12, -12}, {0, -12}, {12, -12}, {-12, 0},
                          {12, 0},    {-12, 12}, {0, 12},  {12, 12}};
  int occupied[8] = {};
  for (int k = 0; k < 8; ++k) {
    const double radius = 0.3 + 0.1 * k;  // 0.28 .. 3.1 m^2, shuffled over the lattice below
    const Vec2 c = centre[(3 * k + 1) % 8];
    g.disc(c.x(), c.y(), radius, kOcc);
    for (int r = 0; r < g.height; ++r)
      for (int q = 0; q < g.width; ++q)
        occupied[k] += (g.center(q, r) - c).norm() <= radius;
  }
  ExtractorOptions o = single_frame();
  o.max_primitives = 0;
  const Pose2 ego{0, 0, 0};
  // Which objects' centres are in the PFS free region.
  auto absorbed = [&](const ExtractorOptions& opt, cv::Mat* relevant) {
    Extractor ex(opt);
    const ExtractionResult& r = ex.extract(g.view(), ego);
    EXPECT_TRUE(r.segment_found);
    EXPECT_TRUE(r.map.primitives.empty());
    if (relevant) *relevant = ex.relevant_free_mask().clone();
    cv::Mat pfs;
    rasterize_pfs_free(r.map, g.view(), pfs);
    std::vector<int> in;
    for (int k = 0; k < 8; ++k) {
      const Vec2 c = centre[(3 * k + 1) % 8];
      if (pfs_free_at(pfs, g, c.x(), c.y())) in.push_back(k);
    }
    return in;
  };
  o.absorbed_occupied_fraction = 0.0;
  cv::Mat relevant;
  EXPECT_TRUE(absorbed(o, &relevant).empty());  // every object folded
  const double relevant_cells = cv::countNonZero(relevant);
  // A budget for the five smallest (their painted cells bound what the holes hold) and less
  // than the sixth on top.
  o.absorbed_occupied_fraction =
      (occupied[0] + occupied[1] + occupied[2] + occupied[3] + occupied[4] + 2) / relevant_cells;
  EXPECT_EQ(absorbed(o, nullptr), (std::vector<int>{0, 1, 2, 3, 4}));
  // A budget for all, but only objects of at most 0.6 m^2 (radius 0.3 and 0.4 m).
  o.absorbed_occupied_fraction = 0.01;
  o.max_absorbed_hole_area_m2 = 0.6;
  EXPECT_EQ(absorbed(o, nullptr), (std::vector<int>{0, 1}));
  o.max_absorbed_hole_area_m2 = 4.0;
  EXPECT_EQ(absorbed(o, nullptr), (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7}));
}

// A block with one car parked 0.3 m off its facade is one object (the gap is narrower than the
// vehicle) that is not convex: one rectangle around both gives away the free strip along the
// rest of the facade. With a primitive to spare it gets two rectangles, which still cover every
// occupied cell.
TEST(ExtractPipeline, NonConvexObjectGetsTwoRectanglesWhenAPrimitiveIsSpare) {
  TestGrid g = small_grid();
  g.rect(-20, -9, 20, 9, kFree);
  g.rect(-3, -3, 7, 3, kOcc);        // block
  g.rect(-3.1, 3.3, 1.1, 5.1, kOcc);  // car
  double iou_one = 0.0;
  for (const int budget : {1, 5}) {
    ExtractorOptions o = single_frame();
    o.max_primitives = budget;
    Extractor ex(o);
    const ExtractionResult& r = ex.extract(g.view(), Pose2{-17, 0, 0});
    ASSERT_TRUE(r.segment_found);
    const FidelityMetrics m = evaluate_fidelity(r.map, g.view(), ex.relevant_free_mask());
    EXPECT_EQ(m.occupied_cells, 0) << "budget " << budget;
    cv::Mat pfs;
    rasterize_pfs_free(r.map, g.view(), pfs);
    for (double x = -2.9; x <= 6.9; x += 0.2)
      for (double y = -2.9; y <= 2.9; y += 0.2) EXPECT_FALSE(pfs_free_at(pfs, g, x, y));
    for (double x = -3.0; x <= 1.0; x += 0.2)
      for (double y = 3.4; y <= 5.0; y += 0.2) EXPECT_FALSE(pfs_free_at(pfs, g, x, y));
    if (budget == 1) {
      ASSERT_EQ(r.map.primitives.size(), 1u);
      iou_one = m.iou;
      EXPECT_FALSE(pfs_free_at(pfs, g, 5, 4));  // the strip along the facade is given away
    } else {
      ASSERT_EQ(r.map.primitives.size(), 2u);
      for (const Primitive& p : r.map.primitives)
        EXPECT_EQ(p.kind, Primitive::Kind::kRectangle);
      EXPECT_TRUE(pfs_free_at(pfs, g, 5, 4));
      EXPECT_GT(m.iou, iou_one + 0.01);
    }
  }
}

// An object that any one or two rectangles fit badly is folded instead: the curve wraps it. A
// cross of two 32 m x 5 m buildings in open ground: its rectangle (45 degrees to the arms) gives
// away the four courtyards between the arms, more than twice the estimated cost of folding, and
// a split into two parts gives back almost nothing; the curve keeps the courtyards. An L of the
// same arms gives away as much with one rectangle, but two fit it, so it keeps them.
TEST(ExtractPipeline, ACrossOfBuildingsIsWrappedByTheCurveAnLKeepsTwoRectangles) {
  for (const bool cross : {true, false}) {
    TestGrid g(500, 500, 0.16, Vec2(-40, -40), kFree);
    g.rect(-16, -2.5, 16, 2.5, kOcc);
    if (cross)
      g.rect(-2.5, -16, 2.5, 16, kOcc);
    else
      g.rect(-16, -2.5, -11, 16, kOcc);
    Extractor ex(single_frame());
    const ExtractionResult& r = ex.extract(g.view(), Pose2{0, -30, M_PI / 2});
    ASSERT_TRUE(r.segment_found) << r.message;
    cv::Mat pfs;
    rasterize_pfs_free(r.map, g.view(), pfs);
    const FidelityMetrics m = evaluate_fidelity(r.map, g.view(), ex.relevant_free_mask());
    const char* what = cross ? "cross" : "L";
    EXPECT_LT(m.occupied_fraction, 0.0005) << what;
    for (const double x : {-14.0, 0.0, 14.0}) EXPECT_FALSE(pfs_free_at(pfs, g, x, 0.0)) << what;
    if (cross) {
      EXPECT_TRUE(r.map.primitives.empty());
      EXPECT_FALSE(pfs_free_at(pfs, g, 0.0, 14.0));
      EXPECT_FALSE(pfs_free_at(pfs, g, 0.0, -14.0));
      // The middle of each courtyard stays free.
      for (const double sx : {-1.0, 1.0})
        for (const double sy : {-1.0, 1.0}) EXPECT_TRUE(pfs_free_at(pfs, g, 9 * sx, 9 * sy));
      EXPECT_GT(m.iou, 0.98);
    } else {
      ASSERT_EQ(r.map.primitives.size(), 2u);
      for (const Primitive& p : r.map.primitives) EXPECT_EQ(p.kind, Primitive::Kind::kRectangle);
      EXPECT_FALSE(pfs_free_at(pfs, g, -13.5, 14.0));
      EXPECT_TRUE(pfs_free_at(pfs, g, 0.0, 8.0));  // the L's inner corner
      EXPECT_GT(m.iou, 0.99);
    }
  }
}

// A round object with an unseen wedge behind it (a roundabout's island and its shadow) is one
// non-convex object. With a primitive spare it is split in two, and the round part gets its
// circle instead of its rectangle, whose corners would give away free space round the island.
TEST(ExtractPipeline, RoundPartOfASplitObjectIsACircle) {
  TestGrid g = small_grid();
  g.rect(-20, -12, 20, 12, kFree);
  g.disc(0, 0, 5, kOcc);                 // island
  g.rect(3, -1.5, 13, 1.5, kUnknown);    // its shadow, never observed
  ExtractorOptions o = single_frame();
  Extractor ex(o);
  const ExtractionResult& r = ex.extract(g.view(), Pose2{-17, 0, 0});
  ASSERT_TRUE(r.segment_found);
  ASSERT_EQ(r.map.primitives.size(), 2u);
  int circles = 0;
  for (const Primitive& p : r.map.primitives) {
    if (p.kind != Primitive::Kind::kCircle) continue;
    ++circles;
    EXPECT_NEAR(p.center_m.norm(), 0.0, 0.4);
    EXPECT_GE(p.radius_m, 5.0);
    EXPECT_LE(p.radius_m, 5.6);
  }
  EXPECT_EQ(circles, 1);
  const FidelityMetrics m = evaluate_fidelity(r.map, g.view(), ex.relevant_free_mask());
  EXPECT_EQ(m.occupied_cells, 0);
  cv::Mat pfs;
  rasterize_pfs_free(r.map, g.view(), pfs);
  // Free space diagonally off the island: inside the island's bounding square, outside its circle.
  for (const double sx : {-1.0, 1.0})
    for (const double sy : {-1.0, 1.0}) {
      EXPECT_TRUE(relevant_at(ex, g, 4.2 * sx, 4.2 * sy));
      EXPECT_TRUE(pfs_free_at(pfs, g, 4.2 * sx, 4.2 * sy)) << sx << " " << sy;
    }
  EXPECT_FALSE(pfs_free_at(pfs, g, 8, 0));  // the shadow stays out
}

TEST(ExtractPipeline, AreasBehindAWallAreUnreachable) {
  TestGrid g = straight_road();
  g.rect(-20, 4.4, 20, 20, kFree);  // a big free area behind the left guardrail
  Extractor ex(single_frame());
  const ExtractionResult& r = ex.extract(g.view(), Pose2{-15, 0, 0});
  ASSERT_TRUE(r.segment_found);
  EXPECT_FALSE(relevant_at(ex, g, 0, 12));
  cv::Mat pfs;
  rasterize_pfs_free(r.map, g.view(), pfs);
  EXPECT_FALSE(pfs_free_at(pfs, g, 0, 12));
  EXPECT_TRUE(pfs_free_at(pfs, g, 0, 0));
}

TEST(ExtractPipeline, GapNarrowerThanTheVehicleBlocks) {
  for (const double gap_m : {1.6, 3.2}) {
    TestGrid g = straight_road();
    g.rect(4.8, -4, 5.2, 4, kOcc);  // a wall across the road ...
    g.rect(4.8, -0.5 * gap_m, 5.2, 0.5 * gap_m, kFree);  // ... with a gap
    Extractor ex(single_frame());
    const ExtractionResult& r = ex.extract(g.view(), Pose2{-15, 0, 0});
    ASSERT_TRUE(r.segment_found);
    cv::Mat pfs;
    rasterize_pfs_free(r.map, g.view(), pfs);
    const bool beyond = gap_m > 2.0 * ex.options().vehicle_radius_m;
    EXPECT_EQ(relevant_at(ex, g, 12, 0), beyond) << gap_m;
    EXPECT_EQ(pfs_free_at(pfs, g, 12, 0), beyond) << gap_m;
    EXPECT_TRUE(pfs_free_at(pfs, g, -5, 0));
  }
}

TEST(ExtractPipeline, RoundaboutIslandIsACircle) {
  TestGrid g = small_grid();
  g.disc(0, 0, 16, kFree);
  g.disc(0, 0, 8, kOcc);
  g.rect(-3.5, -20, 3.5, -12, kFree);  // entry from below
  Extractor ex(single_frame());
  const ExtractionResult& r = ex.extract(g.view(), Pose2{0, -17, M_PI / 2});
  ASSERT_TRUE(r.segment_found);
  ASSERT_EQ(r.map.primitives.size(), 1u);
  const Primitive& p = r.map.primitives[0];
  EXPECT_EQ(p.kind, Primitive::Kind::kCircle);
  EXPECT_NEAR(p.center_m.norm(), 0.0, 0.2);
  EXPECT_GE(p.radius_m, 7.95);
  EXPECT_LE(p.radius_m, 8.4);
  const FidelityMetrics m = evaluate_fidelity(r.map, g.view(), ex.relevant_free_mask());
  EXPECT_GT(m.iou, 0.95);
  EXPECT_LT(m.occupied_fraction, 0.002);
}

TEST(ExtractPipeline, UnobservedSideIsUnknown) {
  TestGrid g = small_grid();
  g.rect(-20, -4, 20, 4, kFree);
  g.rect(-20, 4, 20, 4.4, kOcc);  // guardrail on the left only; the right side is unobserved
  ExtractorOptions o = single_frame();
  Extractor ex(o);
  const ExtractionResult& r = ex.extract(g.view(), Pose2{-15, 0, 0});
  ASSERT_TRUE(r.segment_found);
  int left = 0, left_obstacle = 0, right = 0, right_unknown = 0;
  const int n = static_cast<int>(r.map.control_points.size());
  for (int k = 0; k < n; ++k) {
    // the stretch of control point k is around the curve point of its dominant segment
    const Vec2 c = evaluate_closed_bspline(r.map.control_points, r.map.degree, (k + n - 1) % n, 0.5);
    if (std::abs(c.x()) > 17.0) continue;
    if (c.y() > 3.0) {
      ++left;
      left_obstacle += r.map.attributes[static_cast<std::size_t>(k)] == BoundaryAttribute::kObstacle;
    } else if (c.y() < -3.0) {
      ++right;
      right_unknown += r.map.attributes[static_cast<std::size_t>(k)] == BoundaryAttribute::kUnknown;
    }
  }
  ASSERT_GT(left, 5);
  ASSERT_GT(right, 5);
  EXPECT_EQ(left_obstacle, left);
  EXPECT_EQ(right_unknown, right);
}

TEST(ExtractPipeline, NoFreeSegmentAheadGivesAnEmptyMap) {
  TestGrid g = small_grid(kOcc);
  g.rect(-1, -1, 1, 1, kFree);  // too small for the vehicle
  Extractor ex(single_frame());
  const ExtractionResult& r = ex.extract(g.view(), Pose2{0, 0, 0});
  EXPECT_FALSE(r.segment_found);
  EXPECT_TRUE(r.map.empty());
  EXPECT_TRUE(r.map.primitives.empty());
  EXPECT_FALSE(r.message.empty());
  EXPECT_EQ(cv::countNonZero(ex.relevant_free_mask()), 0);
}

TEST(ExtractPipeline, FreeSpaceBehindTheVehicleIsNotSelected) {
  TestGrid g = straight_road();
  g.rect(-14, -4, -13.6, 4, kOcc);  // a wall right in front of the vehicle
  Extractor ex(single_frame());
  const ExtractionResult& r = ex.extract(g.view(), Pose2{-15, 0, 0});
  EXPECT_FALSE(r.segment_found);  // the space behind the wall is not ahead of us
}

TEST(ExtractPipeline, TinyGridsAndBadInput) {
  TestGrid tiny(3, 2, 0.16, Vec2(0, 0), kFree);
  Extractor ex(single_frame());
  const ExtractionResult& r = ex.extract(tiny.view(), Pose2{0.1, 0.1, 0});
  EXPECT_FALSE(r.segment_found);
  EXPECT_THROW(ex.extract(tiny.view(), Pose2{5, 5, 0}), std::invalid_argument);
  EXPECT_THROW(ex.extract(tiny.view(), Pose2{-0.1, 0.1, 0}), std::invalid_argument);
  EXPECT_THROW(ex.extract(tiny.view(), Pose2{std::nan(""), 0.1, 0}), std::invalid_argument);
  GridView bad = tiny.view();
  bad.stride = 1;
  EXPECT_THROW(ex.extract(bad, Pose2{0.1, 0.1, 0}), std::invalid_argument);
  bad = tiny.view();
  bad.free_probability = nullptr;
  EXPECT_THROW(ex.extract(bad, Pose2{0.1, 0.1, 0}), std::invalid_argument);
  bad = tiny.view();
  bad.resolution_m = 0.0;
  EXPECT_THROW(ex.extract(bad, Pose2{0.1, 0.1, 0}), std::invalid_argument);
}

TEST(ExtractPipeline, OptionsAreValidated) {
  auto bad = [](auto mutate) {
    ExtractorOptions o;
    mutate(o);
    return o;
  };
  EXPECT_NO_THROW(validate(ExtractorOptions{}));
  EXPECT_THROW(Extractor(bad([](ExtractorOptions& o) { o.median_kernel = 4; })), std::invalid_argument);
  EXPECT_THROW(Extractor(bad([](ExtractorOptions& o) { o.free_threshold = 1.5; })), std::invalid_argument);
  EXPECT_THROW(Extractor(bad([](ExtractorOptions& o) { o.vehicle_radius_m = 0; })), std::invalid_argument);
  EXPECT_THROW(Extractor(bad([](ExtractorOptions& o) { o.control_points = 2; })), std::invalid_argument);
  EXPECT_THROW(Extractor(bad([](ExtractorOptions& o) { o.degree = 0; })), std::invalid_argument);
  EXPECT_THROW(Extractor(bad([](ExtractorOptions& o) { o.max_primitives = -1; })), std::invalid_argument);
  EXPECT_THROW(Extractor(bad([](ExtractorOptions& o) { o.selection_ray_count = 0; })), std::invalid_argument);
  EXPECT_THROW(Extractor(bad([](ExtractorOptions& o) { o.occupied_threshold = 0.8; })), std::invalid_argument);
  EXPECT_THROW(Extractor(bad([](ExtractorOptions& o) { o.tracking_forgetting = 0; })), std::invalid_argument);
  Extractor ex{ExtractorOptions{}};
  EXPECT_THROW(ex.set_options(bad([](ExtractorOptions& o) { o.attribution_ray_length_m = -1; })),
               std::invalid_argument);
}

TEST(ExtractPipeline, MedianRemovesSaltNoise) {
  TestGrid g = straight_road();
  // isolated occupied cells on the road
  for (int k = 0; k < 40; ++k) g.at(20 + 5 * k, 125 + (k % 7) - 3) = kOcc;
  Extractor ex(single_frame());
  const ExtractionResult& r = ex.extract(g.view(), Pose2{-15, 0, 0});
  ASSERT_TRUE(r.segment_found);
  EXPECT_TRUE(r.map.primitives.empty());
  const FidelityMetrics m = evaluate_fidelity(r.map, g.view(), ex.relevant_free_mask());
  EXPECT_GT(m.iou, 0.97);
}

TEST(ExtractPipeline, OtherDegreesAndCounts) {
  const TestGrid g = straight_road();
  for (const int degree : {1, 3}) {
    ExtractorOptions o = single_frame();
    o.degree = degree;
    o.control_points = 40;
    Extractor ex(o);
    const ExtractionResult& r = ex.extract(g.view(), Pose2{-15, 0, 0});
    ASSERT_TRUE(r.segment_found);
    EXPECT_EQ(r.map.degree, degree);
    EXPECT_EQ(r.map.control_points.size(), 40u);
    const FidelityMetrics m = evaluate_fidelity(r.map, g.view(), ex.relevant_free_mask());
    EXPECT_GT(m.iou, 0.95) << degree;
  }
}

}  // namespace
}  // namespace pfs

namespace pfs {
namespace {

// Largest distance (m) by which the densely sampled curve leaves the grid's box.
double distance_beyond_grid(const PfsMap& map, const TestGrid& g) {
  std::vector<Vec2> pts;
  sample_closed_bspline(map.control_points, map.degree, 32, pts);
  double worst = 0.0;
  const double x1 = g.origin.x() + g.width * g.res, y1 = g.origin.y() + g.height * g.res;
  for (const Vec2& q : pts) {
    const double ox = std::max({0.0, g.origin.x() - q.x(), q.x() - x1});
    const double oy = std::max({0.0, g.origin.y() - q.y(), q.y() - y1});
    worst = std::max(worst, std::hypot(ox, oy));
  }
  return worst;
}

// Cells beyond the grid edge are unobserved: the curve must never run past the edge, not even
// where the free space reaches it (the fit alone overshoots corners by up to ~1.5 m).
TEST(ExtractPipeline, CurveNeverLeavesTheGrid) {
  {
    const TestGrid g = small_grid(kFree);  // free everywhere: the edge is the whole boundary
    for (int degree : {2, 3}) {
      ExtractorOptions o = single_frame();
      o.degree = degree;
      Extractor ex(o);
      const ExtractionResult& r = ex.extract(g.view(), Pose2{0, 0, 0.3});
      ASSERT_TRUE(r.segment_found);
      EXPECT_LE(distance_beyond_grid(r.map, g), 1e-9) << "degree " << degree;
      const FidelityMetrics m = evaluate_fidelity(r.map, g.view(), ex.relevant_free_mask());
      EXPECT_GT(m.iou, 0.97) << "degree " << degree;  // the limit costs little
    }
  }
  {
    const TestGrid g = testgrids::city_grid(20.0, 8.0, 0.0, 1u);  // streets run off every edge
    ExtractorOptions o;  // tracking on: the tracked estimate obeys the limit too
    Extractor ex(o);
    for (int frame = 0; frame < 3; ++frame) {
      const ExtractionResult& r = ex.extract(g.view(), Pose2{0.0, -10.0 + frame, M_PI / 2});
      ASSERT_TRUE(r.segment_found);
      EXPECT_LE(distance_beyond_grid(r.map, g), 1e-9) << "frame " << frame;
    }
  }
}

}  // namespace
}  // namespace pfs
