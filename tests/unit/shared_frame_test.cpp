// The shared-frame estimator (T_shared_odom from GNSS + odometry pairs): known answers on
// synthetic tracks with seeded noise, the gate against hostile samples, staleness, restarts.
#include "pfs/mapping/shared_frame.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace pfs {
namespace {

constexpr StampNs kS = 1'000'000'000;

/// A drive in the odometry frame: a left arc of radius 60 m at 10 m/s, sampled at 10 Hz.
Pose2 odom_at(double t_s) {
  const double r = 60.0, v = 10.0;
  const double a = v * t_s / r;
  return {r * std::sin(a), r * (1.0 - std::cos(a)), a};
}

GlobalPose gnss(StampNs stamp, const Pose2& truth_shared, double sigma_m, double sigma_yaw,
                std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  GlobalPose g;
  g.stamp_ns = stamp;
  g.pose_in_shared = {truth_shared.x_m + sigma_m * n(rng), truth_shared.y_m + sigma_m * n(rng),
                      Pose2::wrap_angle(truth_shared.yaw_rad + sigma_yaw * n(rng))};
  g.var_x_m2 = g.var_y_m2 = sigma_m * sigma_m;
  g.var_yaw_rad2 = sigma_yaw * sigma_yaw;
  return g;
}

const Pose2 kTruth{1234.5, -987.25, 0.7};  // T_shared_odom

TEST(SharedFrame, RecoversTheTransformWithinItsSigma) {
  // An odometry without drift: down-weighted at its nominal drift (1 %, 0.5 deg / 100 m), not at
  // the defaults' safety margin, so that every pair counts and the fit's sigma is ~sigma/sqrt(N).
  SharedFrameOptions options;
  options.drift_fraction = 0.01;
  options.yaw_drift_rad_per_m = 8.7e-5;
  SharedFrameEstimator est{options};
  std::mt19937 rng(7);
  const double sigma = 0.5;
  const int n = 200;  // 20 s, 200 m along the arc
  for (int i = 0; i < n; ++i) {
    const Pose2 o = odom_at(0.1 * i);
    ASSERT_EQ(est.add(gnss(i * kS / 10, kTruth.compose(o), sigma, 0.2, rng), o),
              SampleError::kNone)
        << i;
  }
  ASSERT_TRUE(est.estimate());
  const SharedFrameEstimate& e = *est.estimate();
  EXPECT_EQ(e.pairs, static_cast<std::size_t>(n));
  // The vehicle's position mapped through the fit, against the truth: within 4 sigma of the
  // fit's own sigma, which is about sigma / sqrt(N) (0.035 m) plus the yaw lever.
  const Pose2 last = odom_at(0.1 * (n - 1));
  const double err = (e.shared_from_odom.transform(last.position()) -
                      kTruth.transform(last.position())).norm();
  EXPECT_LT(e.sigma_position_m, 3.0 * sigma / std::sqrt(n));
  EXPECT_GT(e.sigma_position_m, 0.5 * sigma / std::sqrt(n));
  EXPECT_LT(err, 4.0 * e.sigma_position_m);
  EXPECT_LT(std::abs(Pose2::wrap_angle(e.shared_from_odom.yaw_rad - kTruth.yaw_rad)),
            4.0 * e.sigma_yaw_rad);
  EXPECT_LT(e.sigma_yaw_rad, 0.005);  // the track's shape, not the 0.2 rad GNSS yaw
  EXPECT_EQ(est.state(e.stamp_ns), SharedFrameState::kOk);
}

TEST(SharedFrame, StationaryVehicleTakesItsYawFromTheGnssPrior) {
  SharedFrameEstimator est{SharedFrameOptions{}};
  std::mt19937 rng(11);
  const Pose2 o{3.0, 4.0, 0.2};
  const int n = 100;
  for (int i = 0; i < n; ++i) est.add(gnss(i * kS / 10, kTruth.compose(o), 0.5, 0.05, rng), o);
  ASSERT_TRUE(est.estimate());
  const SharedFrameEstimate& e = *est.estimate();
  // No track shape at all: the yaw is the mean of the GNSS yaws, sigma 0.05 / sqrt(100).
  EXPECT_NEAR(e.sigma_yaw_rad, 0.05 / std::sqrt(n), 0.001);
  EXPECT_LT(std::abs(Pose2::wrap_angle(e.shared_from_odom.yaw_rad - kTruth.yaw_rad)),
            4.0 * e.sigma_yaw_rad);
  EXPECT_LT((e.shared_from_odom.transform(o.position()) - kTruth.transform(o.position())).norm(),
            4.0 * e.sigma_position_m);
}

TEST(SharedFrame, AHostileSampleDoesNotMoveTheEstimate) {
  SharedFrameEstimator est{SharedFrameOptions{}};
  std::mt19937 rng(3);
  for (int i = 0; i < 50; ++i) {
    const Pose2 o = odom_at(0.1 * i);
    est.add(gnss(i * kS / 10, kTruth.compose(o), 0.5, 0.2, rng), o);
  }
  const SharedFrameEstimate before = *est.estimate();
  const Pose2 o = odom_at(5.0);
  // 100 m off, claiming 0.1 m accuracy: gated.
  GlobalPose hostile = gnss(50 * kS / 10, kTruth.compose(o), 0.0, 0.0, rng);
  hostile.pose_in_shared.x_m += 100.0;
  hostile.var_x_m2 = hostile.var_y_m2 = 0.01;
  EXPECT_EQ(est.add(hostile, o), SampleError::kOutlier);
  // Claiming sigma 1e6 m: refused before any fit.
  GlobalPose vague = gnss(51 * kS / 10, kTruth.compose(o), 0.0, 0.0, rng);
  vague.var_x_m2 = vague.var_y_m2 = 1e12;
  EXPECT_EQ(est.add(vague, o), SampleError::kUncertain);
  // A yaw 90 degrees off with a tight yaw sigma: gated too.
  GlobalPose turned = gnss(52 * kS / 10, kTruth.compose(o), 0.0, 0.0, rng);
  turned.pose_in_shared.yaw_rad += M_PI / 2;
  turned.var_x_m2 = turned.var_y_m2 = 0.25;
  turned.var_yaw_rad2 = 1e-4;
  EXPECT_EQ(est.add(turned, o), SampleError::kOutlier);
  const SharedFrameEstimate& after = *est.estimate();
  EXPECT_EQ(after.pairs, before.pairs);
  EXPECT_EQ(after.shared_from_odom.x_m, before.shared_from_odom.x_m);
  EXPECT_EQ(after.shared_from_odom.yaw_rad, before.shared_from_odom.yaw_rad);
  // A stamp not after the newest pair is refused.
  EXPECT_EQ(est.add(gnss(10 * kS / 10, kTruth.compose(o), 0.5, 0.2, rng), o),
            SampleError::kStampBackwards);
}

TEST(SharedFrame, GoesStaleAfterItsAgeLimit) {
  SharedFrameOptions opt;
  opt.max_age_s = 2.0;
  SharedFrameEstimator est{opt};
  EXPECT_EQ(est.state(0), SharedFrameState::kNone);
  EXPECT_TRUE(std::isinf(est.age_s(0)));
  std::mt19937 rng(5);
  const Pose2 o = odom_at(0.0);
  est.add(gnss(10 * kS, kTruth.compose(o), 0.5, 0.1, rng), o);
  EXPECT_EQ(est.state(11 * kS), SharedFrameState::kOk);
  EXPECT_DOUBLE_EQ(est.age_s(11 * kS), 1.0);
  EXPECT_EQ(est.state(12 * kS + 1), SharedFrameState::kStale);
}

TEST(SharedFrame, RestartsWhenTheFitStartedOnABadSample) {
  SharedFrameOptions opt;
  opt.restart_confirm_samples = 5;
  SharedFrameEstimator est{opt};
  std::mt19937 rng(9);
  // The first sample is 50 m off; the real ones that follow are outliers to it until five agree.
  Pose2 o = odom_at(0.0);
  GlobalPose bad = gnss(0, kTruth.compose(o), 0.0, 0.0, rng);
  bad.pose_in_shared.x_m += 50.0;
  bad.var_x_m2 = bad.var_y_m2 = 0.25;
  bad.var_yaw_rad2 = 0.01;
  ASSERT_EQ(est.add(bad, o), SampleError::kNone);
  int outliers = 0;
  for (int i = 1; i <= 30; ++i) {
    o = odom_at(0.1 * i);
    if (est.add(gnss(i * kS / 10, kTruth.compose(o), 0.5, 0.1, rng), o) == SampleError::kOutlier)
      ++outliers;
  }
  EXPECT_EQ(outliers, 4);
  EXPECT_EQ(est.restarts(), 1u);
  const SharedFrameEstimate& e = *est.estimate();
  EXPECT_LT((e.shared_from_odom.transform(o.position()) - kTruth.transform(o.position())).norm(),
            1.0);
}

TEST(SharedFrame, OdometryDriftWeightsOldPairsDown) {
  // Odometry that over-reads distance by 1 %: the fit at the newest pair should stay close to
  // the truth there (old pairs count less), within the fit's sigma plus a small model error.
  SharedFrameEstimator est{SharedFrameOptions{}};
  std::mt19937 rng(13);
  Pose2 last_odom;
  Pose2 last_truth;
  for (int i = 0; i < 300; ++i) {
    const Pose2 truth = odom_at(0.1 * i);
    const Pose2 o{truth.x_m * 1.01, truth.y_m * 1.01, truth.yaw_rad};
    ASSERT_NE(est.add(gnss(i * kS / 10, kTruth.compose(truth), 0.5, 0.2, rng), o),
              SampleError::kOutlier)
        << i;
    last_odom = o;
    last_truth = truth;
  }
  const SharedFrameEstimate& e = *est.estimate();
  const double err = (e.shared_from_odom.transform(last_odom.position()) -
                      kTruth.transform(last_truth.position())).norm();
  EXPECT_LT(err, 1.0);  // 300 m of 1 % drift is 3 m at the far end of the window
}

TEST(SharedFrame, OptionsAreChecked) {
  SharedFrameOptions o;
  o.max_sigma_m = 0.0;
  EXPECT_THROW(SharedFrameEstimator{o}, std::invalid_argument);
  o = {};
  o.restart_confirm_samples = 0;
  EXPECT_THROW(SharedFrameEstimator{o}, std::invalid_argument);
}

}  // namespace
}  // namespace pfs
