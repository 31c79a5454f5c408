// The simulated stereo camera: disparity of a plane at a known depth is f b / z within the
// noise; the ground plane and the image axes follow the sensor_data.hpp conventions.
#include <gtest/gtest.h>

#include <cmath>

#include "pfs/sim/ground_truth.hpp"
#include "pfs/sim/scene_geometry.hpp"
#include "pfs/sim/sensor_models.hpp"

namespace pfs::sim {
namespace {

StereoSimOptions level_camera() {
  StereoSimOptions o;
  o.mounting = MountingPose{0.0, 0.0, 1.3, 0.0, 0.0, 0.0};
  return o;
}

double disparity_px(const DisparityImage& im, std::size_t u, std::size_t v) {
  const std::uint16_t raw = im.data[v * im.width + u];
  return raw == im.invalid_value ? std::nan("") : raw * im.disparity_scale;
}

TEST(SimStereo, PlaneAtKnownDepthMatchesFocalTimesBaselineOverDepth) {
  const StereoSimOptions o = level_camera();
  const double depth_m = 12.0;
  World w;
  w.polylines.push_back({{Vec2(depth_m, -50.0), Vec2(depth_m, 50.0)}, false, 20.0, 0.2, 0.0});
  SceneGeometry g(w);
  StereoModel cam(o, 42);
  DisparityImage im;
  cam.simulate(g, EgoState{}, 5, im, nullptr);
  ASSERT_EQ(im.width, o.width_px);
  ASSERT_EQ(im.height, o.height_px);
  ASSERT_EQ(im.data.size(), std::size_t{o.width_px} * o.height_px);
  EXPECT_DOUBLE_EQ(im.fx_px * im.baseline_m, o.fx_px * o.baseline_m);

  const double expected = o.fx_px * o.baseline_m / depth_m;
  // Rows above the horizon (v < cy) see only the wall.
  double sum = 0.0, sum2 = 0.0;
  int valid = 0, total = 0;
  for (std::size_t v = 0; v < static_cast<std::size_t>(o.cy_px); ++v) {
    for (std::size_t u = 0; u < o.width_px; ++u) {
      ++total;
      const double d = disparity_px(im, u, v);
      if (std::isnan(d)) continue;
      ++valid;
      EXPECT_NEAR(d, expected, 5.0 * o.disparity_sigma_px + o.disparity_scale);
      sum += d - expected;
      sum2 += (d - expected) * (d - expected);
    }
  }
  const double mean = sum / valid;
  const double sigma = std::sqrt(sum2 / valid - mean * mean);
  EXPECT_LT(std::abs(mean), 0.01);
  EXPECT_NEAR(sigma, o.disparity_sigma_px, 0.02);
  EXPECT_NEAR(1.0 - static_cast<double>(valid) / total, o.invalid_probability, 0.01);
}

TEST(SimStereo, GroundPlaneBelowHorizonAndSkyInvalid) {
  StereoSimOptions o = level_camera();
  o.disparity_sigma_px = 0.0;
  o.invalid_probability = 0.0;
  SceneGeometry g(World{});
  StereoModel cam(o, 1);
  DisparityImage im;
  cam.simulate(g, EgoState{}, 0, im, nullptr);
  // Row v looks down by (v - cy) / fy; it meets the ground at depth h fy / (v - cy).
  for (std::size_t v = o.height_px - 20; v < o.height_px; ++v) {
    const double depth = o.mounting.z_m * o.fy_px / (static_cast<double>(v) - o.cy_px);
    ASSERT_LE(depth, o.max_range_m);
    EXPECT_NEAR(disparity_px(im, 100, v), o.fx_px * o.baseline_m / depth, o.disparity_scale);
  }
  // Above the horizon: only sky, which has no disparity.
  for (std::size_t u = 0; u < o.width_px; u += 7) EXPECT_TRUE(std::isnan(disparity_px(im, u, 10)));
}

TEST(SimStereo, ImageAxesFollowTheBodyFrameConvention) {
  // A tall post on the left of the optical axis (+y) appears in the left half of the image
  // (u < cx), and the camera's pitch moves the horizon: pitched down, more rows see ground.
  StereoSimOptions o = level_camera();
  o.invalid_probability = 0.0;
  World w;
  w.circles.push_back({Vec2(10.0, 3.0), 0.3, 5.0, 0.0});
  SceneGeometry g(w);
  StereoModel cam(o, 1);
  DisparityImage im;
  cam.simulate(g, EgoState{}, 0, im, nullptr);
  const double expected_u = o.cx_px - o.fx_px * 3.0 / 10.0;  // 54.5
  int hits_left = 0, hits_right = 0;
  const std::size_t v = 60;  // above the horizon: only the post has disparity
  for (std::size_t u = 0; u < o.width_px; ++u) {
    if (std::isnan(disparity_px(im, u, v))) continue;
    EXPECT_NEAR(static_cast<double>(u), expected_u, 0.35 * o.fx_px / 9.7 + 1.0);
    (static_cast<double>(u) < o.cx_px ? hits_left : hits_right)++;
  }
  EXPECT_GT(hits_left, 5);
  EXPECT_EQ(hits_right, 0);

  auto ground_rows = [&](double pitch_rad) {
    StereoSimOptions p = o;
    p.mounting.pitch_rad = pitch_rad;
    StereoModel c(p, 1);
    DisparityImage img;
    SceneGeometry empty(World{});
    c.simulate(empty, EgoState{}, 0, img, nullptr);
    int rows = 0;
    for (std::size_t r = 0; r < p.height_px; ++r) rows += img.data[r * p.width_px + 200] != 0 ? 1 : 0;
    return rows;
  };
  EXPECT_GT(ground_rows(5.0 * kDegToRad), ground_rows(0.0) + 20);
}

TEST(SimStereo, LowObjectsAreLookedOverAndFarOnesInvalid) {
  StereoSimOptions o = level_camera();
  o.invalid_probability = 0.0;
  o.disparity_sigma_px = 0.0;
  World w;
  w.polylines.push_back({{Vec2(8.0, -30.0), Vec2(8.0, 30.0)}, false, 0.5, 0.2, 0.0});   // low wall
  w.polylines.push_back({{Vec2(60.0, -80.0), Vec2(60.0, 80.0)}, false, 30.0, 0.2, 0.0});  // far
  SceneGeometry g(w);
  StereoModel cam(o, 1);
  DisparityImage im;
  cam.simulate(g, EgoState{}, 0, im, nullptr);
  // The ray through a row that dips to z = 0.2 at depth 8 m hits the low wall.
  const double v_low = o.cy_px + o.fy_px * (1.3 - 0.2) / 8.0;
  const auto v = static_cast<std::size_t>(std::ceil(v_low));
  EXPECT_NEAR(disparity_px(im, 160, v), o.fx_px * o.baseline_m / 8.0, 0.01);
  // Rows above the wall's top (z > 0.5 at 8 m) see past it: the far wall is beyond max_range.
  EXPECT_TRUE(std::isnan(disparity_px(im, 160, static_cast<std::size_t>(o.cy_px) - 5)));
}

TEST(SimStereo, ALowCylinderIsSolidItsTopIsSeenNotTheGroundInside) {
  // A planted island 1 m tall, 5 m in radius, 15 m ahead of a camera at 1.3 m: a ray that
  // comes in over the near rim meets the top (z = 1), never the ground inside.
  StereoSimOptions o = level_camera();
  o.invalid_probability = 0.0;
  o.disparity_sigma_px = 0.0;
  World w;
  w.circles.push_back({Vec2(15.0, 0.0), 5.0, 1.0, 0.0});
  SceneGeometry g(w);
  StereoModel cam(o, 1);
  DisparityImage im;
  cam.simulate(g, EgoState{}, 0, im, nullptr);
  // Centre column: depth z = fb / d; the ray of row v comes down (v - cy) / fy per metre.
  const std::size_t u = static_cast<std::size_t>(o.cx_px);
  int top_rows = 0;
  for (std::size_t v = static_cast<std::size_t>(o.cy_px) + 1; v < o.height_px; ++v) {
    const double d = disparity_px(im, u, v);
    if (std::isnan(d)) continue;
    const double depth = o.fx_px * o.baseline_m / d;
    const double z = 1.3 - depth * (static_cast<double>(v) - o.cy_px) / o.fy_px;
    if (depth > 10.05 && depth < 19.95) {  // inside the island's footprint
      EXPECT_NEAR(z, 1.0, 0.02) << "row " << v << " depth " << depth;
      ++top_rows;
    } else if (depth >= 20.05) {
      ADD_FAILURE() << "row " << v << " sees past the island at depth " << depth;
    }
  }
  // Rows from the rim at 10 m (z = 1 there) out to the far side at 20 m: several of them.
  EXPECT_GE(top_rows, 3);
}

TEST(SimStereoCoverage, TheGroundBehindALowObjectIsSeenOnlyBeyondItsShadow) {
  // A 1 m wall 10 m ahead of a camera at 1.3 m: the ray over its top comes down at
  // 10 * 1.3 / 0.3 = 43.3 m, beyond the 40 m range, so nothing behind it is seen. At 5 m the
  // shadow ends at 21.7 m, and the ground from there to 40 m is seen again.
  for (const double wall_x : {10.0, 5.0}) {
    StereoSimOptions o = level_camera();
    World w;
    w.polylines.push_back({{Vec2(wall_x, -30.0), Vec2(wall_x, 30.0)}, false, 1.0, 0.2, 0.0});
    SceneGeometry g(w);
    StereoModel cam(o, 1);
    DisparityImage im;
    CoverageMap cov(Vec2(-10.0, -50.0), Vec2(60.0, 50.0), 0.1);
    cam.simulate(g, EgoState{}, 0, im, &cov);
    const double shadow_end = wall_x * 1.3 / 0.3;
    EXPECT_TRUE(cov.covered(Vec2(wall_x - 1.0, 0.0))) << wall_x;
    EXPECT_FALSE(cov.covered(Vec2(wall_x + 1.0, 0.0))) << wall_x;
    EXPECT_FALSE(cov.covered(Vec2(std::min(shadow_end, 40.0) - 1.0, 0.0))) << wall_x;
    if (shadow_end < 39.0) {
      EXPECT_TRUE(cov.covered(Vec2(shadow_end + 1.0, 0.0))) << wall_x;
      EXPECT_TRUE(cov.covered(Vec2(38.0, 1.0))) << wall_x;
    }
    EXPECT_FALSE(cov.covered(Vec2(45.0, 0.0))) << wall_x;  // beyond max_range_m
  }
}

}  // namespace
}  // namespace pfs::sim
