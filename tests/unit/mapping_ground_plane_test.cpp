// The road plane from a disparity image (GroundPlaneEstimator, issue #24): known answers on
// images rendered from a known camera pose, with obstacles in front of the road, bounds that
// reject an implausible pose, and smoothing over images.
#include "pfs/mapping/ground_plane.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace pfs {
namespace {

constexpr double kDeg = M_PI / 180.0;

/// A KITTI-like camera at (pitch, roll, height) over a flat road; `mounting_pitch_rad` is what
/// the image's mounting says. A wall of constant disparity (an obstacle 12 m ahead, 2 m wide)
/// stands on the road in the middle; `noise_px` of Gaussian disparity noise.
DisparityImage render(double pitch_rad, double roll_rad, double height_m,
                      double mounting_pitch_rad, double noise_px = 0.2, unsigned seed = 1) {
  DisparityImage im;
  im.width = 1241;
  im.height = 376;
  im.fx_px = im.fy_px = 718.856;
  im.cx_px = 607.1928;
  im.cy_px = 185.2157;
  im.baseline_m = 0.5372;
  im.disparity_scale = 1.0 / 16.0;
  im.invalid_value = 0;
  im.mounting.x_m = 1.0;
  im.mounting.z_m = 1.65;
  im.mounting.pitch_rad = mounting_pitch_rad;
  im.data.assign(static_cast<std::size_t>(im.width) * im.height, 0);
  const double n0 = -std::sin(pitch_rad), n1 = std::cos(pitch_rad) * std::sin(roll_rad),
               n2 = std::cos(pitch_rad) * std::cos(roll_rad);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_px);
  const double wall_d = im.fx_px * im.baseline_m / 12.0;
  const double wall_half_px = im.fx_px * 1.0 / 12.0;
  for (std::uint32_t v = 0; v < im.height; ++v) {
    for (std::uint32_t u = 0; u < im.width; ++u) {
      const double x = u - im.cx_px, y = v - im.cy_px;
      double d = (im.fx_px * im.baseline_m / height_m) *
                 (-n0 + n1 * x / im.fx_px + n2 * y / im.fy_px);
      // The wall hides the road behind it (smaller road disparity) up to 2 m above the road.
      if (std::abs(x) < wall_half_px && d < wall_d && d > wall_d - 0.3 * wall_d) d = wall_d;
      if (d <= 0.5) continue;
      d += noise(rng);
      im.data[v * im.width + u] = static_cast<std::uint16_t>(std::max(1.0, d * 16.0 + 0.5));
    }
  }
  return im;
}

GroundPlaneOptions enabled() {
  GroundPlaneOptions o;
  o.enabled = true;
  return o;
}

TEST(GroundPlane, FitRecoversPitchRollAndHeightTheMountingDoesNotKnow) {
  GroundPlaneEstimator est(enabled(), 1241 * 376);
  const DisparityImage im = render(0.58 * kDeg, -0.4 * kDeg, 1.658, 0.0);
  const auto g = est.fit(im);
  ASSERT_TRUE(g.has_value());
  EXPECT_NEAR(g->pitch_rad, 0.58 * kDeg, 0.02 * kDeg);
  EXPECT_NEAR(g->roll_rad, -0.4 * kDeg, 0.02 * kDeg);
  EXPECT_NEAR(g->height_m, 1.658, 0.005);
  EXPECT_GT(g->inliers, 1000);
  EXPECT_LT(g->rms_px, 0.5);
}

TEST(GroundPlane, UpdateGivesTheMeasuredMountingAndSmoothsOverImages) {
  GroundPlaneOptions o = enabled();
  o.smoothing_weight = 0.5;
  GroundPlaneEstimator est(o, 1241 * 376);
  GroundPlaneOutcome outcome{};
  const MountingPose first = est.update(render(1.0 * kDeg, 0.0, 1.65, 0.0), &outcome);
  EXPECT_EQ(outcome, GroundPlaneOutcome::kAccepted);
  EXPECT_NEAR(first.pitch_rad, 1.0 * kDeg, 0.02 * kDeg);  // the first estimate as it is
  EXPECT_DOUBLE_EQ(first.x_m, 1.0);                        // the rest of the mounting stays
  const MountingPose second = est.update(render(0.0, 0.0, 1.65, 0.0, 0.2, 2), &outcome);
  EXPECT_NEAR(second.pitch_rad, 0.5 * kDeg, 0.02 * kDeg);  // halfway: weight 0.5
  EXPECT_EQ(est.accepted(), 2u);
}

TEST(GroundPlane, AnImplausiblePoseIsRejectedCountedAndNotUsed) {
  GroundPlaneEstimator est(enabled(), 1241 * 376);  // bounds: 2 deg, 0.25 m
  est.update(render(0.5 * kDeg, 0.0, 1.65, 0.0));
  GroundPlaneOutcome outcome{};
  // 1.2 m lower than mounted: the road's plane is far outside the height bound.
  const MountingPose m = est.update(render(0.5 * kDeg, 0.0, 0.45, 0.0), &outcome);
  EXPECT_NE(outcome, GroundPlaneOutcome::kAccepted);
  EXPECT_EQ(est.accepted(), 1u);
  EXPECT_EQ(est.rejected() + est.too_few_points(), 1u);
  EXPECT_NEAR(m.pitch_rad, 0.5 * kDeg, 0.02 * kDeg);  // the last plausible estimate stays
  EXPECT_NEAR(m.z_m, 1.65, 0.005);
}

TEST(GroundPlane, APitchJustBeyondTheBoundIsMeasuredAndRejectedAsImplausible) {
  GroundPlaneEstimator est(enabled(), 1241 * 376);  // 2 deg
  GroundPlaneOutcome outcome{};
  const MountingPose m = est.update(render(3.0 * kDeg, 0.0, 1.65, 0.0), &outcome);
  EXPECT_EQ(outcome, GroundPlaneOutcome::kImplausible);
  EXPECT_EQ(est.rejected(), 1u);
  EXPECT_EQ(m.pitch_rad, 0.0);  // nothing accepted yet: the image's own mounting
}

TEST(GroundPlane, DisabledLeavesTheMountingAlone) {
  GroundPlaneEstimator est(GroundPlaneOptions{}, 1241 * 376);
  const DisparityImage im = render(1.0 * kDeg, 0.0, 1.6, 0.0);
  const MountingPose m = est.update(im);
  EXPECT_EQ(m.pitch_rad, 0.0);
  EXPECT_EQ(m.z_m, 1.65);
  EXPECT_FALSE(est.current().has_value());
}

TEST(GroundPlane, AnImageWithoutRoadGivesNoEstimate) {
  GroundPlaneEstimator est(enabled(), 1241 * 376);
  DisparityImage dark = render(0.0, 0.0, 1.65, 0.0);
  std::fill(dark.data.begin(), dark.data.end(), dark.invalid_value);  // nothing matched
  GroundPlaneOutcome outcome{};
  est.update(dark, &outcome);
  EXPECT_EQ(outcome, GroundPlaneOutcome::kTooFewPoints);
  EXPECT_EQ(est.too_few_points(), 1u);
  // A wall filling the view fits a vertical "road": implausible, never used.
  DisparityImage wall = dark;
  std::fill(wall.data.begin(), wall.data.end(), static_cast<std::uint16_t>(16 * 40));
  const MountingPose m = est.update(wall, &outcome);
  EXPECT_EQ(outcome, GroundPlaneOutcome::kImplausible);
  EXPECT_EQ(m.pitch_rad, 0.0);
  EXPECT_FALSE(est.current().has_value());
}

}  // namespace
}  // namespace pfs
