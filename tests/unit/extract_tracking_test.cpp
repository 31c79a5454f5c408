// Tracking: a static world seen from a moving vehicle gives a stable curve.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "extract_test_grids.hpp"
#include "pfs/bspline.hpp"
#include "pfs/extract/extractor.hpp"
#include "pfs/metrics.hpp"

namespace pfs {
namespace {

using testgrids::kFree;
using testgrids::kOcc;
using testgrids::kUnknown;
using testgrids::TestGrid;

// A 120 m x 40 m world: a road with guardrails, a side street and a few posts.
TestGrid world() {
  TestGrid w(750, 250, 0.16, Vec2(-20, -20), kUnknown);
  w.rect(-20, -5, 100, 5, kFree);
  w.rect(-20, 5, 100, 5.4, kOcc);
  w.rect(-20, -5.4, 100, -5, kOcc);
  w.rect(30, 5, 38, 20, kFree);  // side street
  w.rect(29.6, 5, 30, 20, kOcc);
  w.rect(38, 5, 38.4, 20, kOcc);
  w.disc(50, 2, 0.5, kOcc);
  w.disc(70, -2, 0.6, kOcc);
  return w;
}

// The 40 m x 40 m window centred (in x) on x_m, with per-frame noise.
TestGrid window(const TestGrid& w, double x_m, unsigned seed, Vec2 origin_override, bool use_override) {
  const int c0 = static_cast<int>(std::lround((x_m - 20.0 - w.origin.x()) / w.res));
  TestGrid g(250, 250, w.res, w.origin + Vec2(c0 * w.res, 0.0));
  for (int r = 0; r < 250; ++r)
    for (int c = 0; c < 250; ++c) g.at(c, r) = w.p[static_cast<std::size_t>(r) * w.width + c0 + c];
  g.noise(0.02, seed);
  // a few cells of the boundary flicker between frames, like a real sensor's
  std::mt19937 rng(seed * 7 + 1);
  std::uniform_int_distribution<int> col(0, 249);
  for (int k = 0; k < 200; ++k) {
    const int c = col(rng);
    for (int r : {55, 56, 193, 194}) g.at(c, r) = (rng() % 2) ? kFree : kOcc;
  }
  if (use_override) g.origin = origin_override;
  return g;
}

// Mean distance from the curve of `a` (restricted to |x - cx| < half) to the curve of `b`.
double curve_distance(const PfsMap& a, const PfsMap& b, double cx, double half) {
  std::vector<Vec2> pa, pb;
  sample_closed_bspline(a.control_points, a.degree, 20, pa);
  sample_closed_bspline(b.control_points, b.degree, 20, pb);
  double sum = 0.0;
  int n = 0;
  for (const Vec2& p : pa) {
    if (std::abs(p.x() - cx) > half) continue;
    double best = 1e300;
    for (const Vec2& q : pb) best = std::min(best, (p - q).squaredNorm());
    sum += std::sqrt(best);
    ++n;
  }
  return n ? sum / n : 0.0;
}

struct RunStats {
  double mean_jitter_m = 0.0;
  double max_anchor_step_m = 0.0;
  double min_iou = 1.0;
};

// Drives 20 frames at 1 m per frame. world_fixed: the grid frame is the world frame (the
// window's origin moves); else the grid is vehicle-fixed and the frame motion is passed in.
RunStats drive(bool tracking, bool world_fixed) {
  const TestGrid w = world();
  ExtractorOptions o;
  o.tracking = tracking;
  Extractor ex(o);
  PfsMap prev_world;
  RunStats st;
  double jitter_sum = 0.0;
  int jitter_n = 0;
  for (int k = 0; k < 20; ++k) {
    const double x = 5.0 + 1.0 * k;
    const TestGrid g = window(w, x, 100u + static_cast<unsigned>(k), Vec2(-20, -20), !world_fixed);
    const ExtractionResult* r;
    if (world_fixed) {
      r = &ex.extract(g.view(), Pose2{x, 0.0, 0.0});
    } else {
      // vehicle frame: the previous frame is 1 m behind the current one
      r = &ex.extract(g.view(), Pose2{0.0, 0.0, 0.0}, Pose2{-1.0, 0.0, 0.0});
    }
    EXPECT_TRUE(r->segment_found);
    const FidelityMetrics m = evaluate_fidelity(r->map, g.view(), ex.relevant_free_mask());
    st.min_iou = std::min(st.min_iou, m.iou);
    PfsMap in_world = r->map;
    if (!world_fixed) {
      for (Vec2& p : in_world.control_points) p.x() += x;
    }
    if (k > 0) {
      jitter_sum += curve_distance(in_world, prev_world, x, 12.0);
      ++jitter_n;
      st.max_anchor_step_m = std::max(
          st.max_anchor_step_m, (in_world.control_points[0] - prev_world.control_points[0]).norm());
    }
    prev_world = in_world;
  }
  st.mean_jitter_m = jitter_sum / jitter_n;
  return st;
}

TEST(ExtractTracking, StaticWorldFromAMovingVehicleIsStable) {
  const RunStats tracked = drive(true, true);
  const RunStats single = drive(false, true);
  RecordProperty("jitter_tracked_m", std::to_string(tracked.mean_jitter_m));
  RecordProperty("jitter_single_frame_m", std::to_string(single.mean_jitter_m));
  std::printf("jitter: tracked %.3f m, single-frame %.3f m; min IoU tracked %.3f single %.3f; "
              "max anchor step %.2f m\n",
              tracked.mean_jitter_m, single.mean_jitter_m, tracked.min_iou, single.min_iou,
              tracked.max_anchor_step_m);
  EXPECT_LT(tracked.mean_jitter_m, 0.12);
  EXPECT_LE(tracked.mean_jitter_m, single.mean_jitter_m);
  EXPECT_GT(tracked.min_iou, 0.9);
  // Control point 0 keeps its place on the boundary (it slides at most with the vehicle).
  EXPECT_LT(tracked.max_anchor_step_m, 5.0);  // slides along, never jumps across the map
}

TEST(ExtractTracking, VehicleFixedGridWithFrameMotion) {
  const RunStats tracked = drive(true, false);
  std::printf("vehicle-fixed grid: jitter %.3f m, min IoU %.3f\n", tracked.mean_jitter_m,
              tracked.min_iou);
  EXPECT_LT(tracked.mean_jitter_m, 0.12);
  EXPECT_GT(tracked.min_iou, 0.9);
}

TEST(ExtractTracking, ResetAndEmptyFramesRestartCleanly) {
  const TestGrid w = world();
  ExtractorOptions o;
  Extractor ex(o);
  const TestGrid g = window(w, 10.0, 1, Vec2(), false);
  const ExtractionResult a = ex.extract(g.view(), Pose2{10.0, 0.0, 0.0});
  ex.reset();
  const ExtractionResult b = ex.extract(g.view(), Pose2{10.0, 0.0, 0.0});
  ASSERT_TRUE(a.segment_found);
  ASSERT_TRUE(b.segment_found);
  for (std::size_t i = 0; i < a.map.control_points.size(); ++i) {
    EXPECT_NEAR((a.map.control_points[i] - b.map.control_points[i]).norm(), 0.0, 1e-9);
  }
  // Repeating the same frame converges to the single-frame answer (tracking is unbiased).
  for (int k = 0; k < 10; ++k) ex.extract(g.view(), Pose2{10.0, 0.0, 0.0});
  const ExtractionResult& c = ex.extract(g.view(), Pose2{10.0, 0.0, 0.0});
  EXPECT_LT(curve_distance(c.map, a.map, 10.0, 15.0), 0.05);
}

// pfsd's V2V rate control changes the number of control points between frames: the next frame
// is fitted with the new number from scratch (the track had the old one), exactly like a fresh
// extractor with that option; an invalid number is refused and changes nothing.
TEST(ExtractTracking, ControlPointsChangeFromTheNextFrame) {
  const TestGrid w = world();
  const TestGrid g = window(w, 10.0, 1, Vec2(), false);
  const Pose2 ego{10.0, 0.0, 0.0};
  ExtractorOptions o;
  Extractor ex(o);
  ex.extract(g.view(), ego);
  ex.extract(g.view(), ego);
  ex.set_control_points(54);
  EXPECT_EQ(ex.options().control_points, 54);
  const ExtractionResult fewer = ex.extract(g.view(), ego);
  ExtractorOptions o54 = o;
  o54.control_points = 54;
  Extractor fresh(o54);
  const ExtractionResult& ref = fresh.extract(g.view(), ego);
  ASSERT_TRUE(fewer.segment_found);
  ASSERT_EQ(fewer.map.control_points.size(), 54u);
  ASSERT_EQ(fewer.map.attributes.size(), 54u);
  ASSERT_EQ(ref.map.control_points.size(), 54u);
  for (std::size_t i = 0; i < 54; ++i)
    EXPECT_NEAR((fewer.map.control_points[i] - ref.map.control_points[i]).norm(), 0.0, 1e-9);
  EXPECT_THROW(ex.set_control_points(3), std::invalid_argument);
  EXPECT_EQ(ex.options().control_points, 54);
  ex.set_control_points(70);
  EXPECT_EQ(ex.extract(g.view(), ego).map.control_points.size(), 70u);
}

TEST(ExtractTracking, CtrvMotion) {
  const Pose2 straight = ctrv_motion(10.0, 0.0, 0.5);
  EXPECT_NEAR(straight.x_m, 5.0, 1e-12);
  EXPECT_NEAR(straight.y_m, 0.0, 1e-12);
  const Pose2 quarter = ctrv_motion(M_PI / 2 * 10.0, M_PI / 2, 1.0);  // quarter circle r = 10
  EXPECT_NEAR(quarter.x_m, 10.0, 1e-9);
  EXPECT_NEAR(quarter.y_m, 10.0, 1e-9);
  EXPECT_NEAR(quarter.yaw_rad, M_PI / 2, 1e-12);
}

}  // namespace
}  // namespace pfs
