// Ego-motion: exact CTRV arcs against the closed form, interpolation, bounded history, and the
// samples that must be reported instead of integrated.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "pfs/mapping/ego_motion.hpp"

namespace pfs {
namespace {

constexpr StampNs kMs = 1'000'000;
constexpr StampNs kS = 1'000'000'000;

// Closed-form CTRV pose after time t from (x0, y0, th0), in long double because the v/w form
// cancels catastrophically for small yaw rates (which is why the code uses the sinc form).
Pose2 closed_form(const Pose2& p0, double v, double w, double t) {
  if (w == 0.0) {
    return {p0.x_m + v * t * std::cos(p0.yaw_rad), p0.y_m + v * t * std::sin(p0.yaw_rad),
            p0.yaw_rad};
  }
  const long double th = p0.yaw_rad, lv = v, lw = w, lt = t;
  return {static_cast<double>(p0.x_m + lv / lw * (std::sin(th + lw * lt) - std::sin(th))),
          static_cast<double>(p0.y_m + lv / lw * (std::cos(th) - std::cos(th + lw * lt))),
          Pose2::wrap_angle(p0.yaw_rad + w * t)};
}

void expect_pose_near(const Pose2& a, const Pose2& b, double tol) {
  EXPECT_NEAR(a.x_m, b.x_m, tol);
  EXPECT_NEAR(a.y_m, b.y_m, tol);
  EXPECT_NEAR(Pose2::wrap_angle(a.yaw_rad - b.yaw_rad), 0.0, tol);
}

EgoMotion sample(StampNs t, double v, double w) {
  EgoMotion m;
  m.stamp_ns = t;
  m.speed_mps = v;
  m.yaw_rate_radps = w;
  return m;
}

TEST(CtrvTest, StraightLineMatchesClosedForm) {
  const Pose2 start{1.0, 2.0, 0.3};
  expect_pose_near(integrate_ctrv(start, 10.0, 0.0, 1.5), closed_form(start, 10.0, 0.0, 1.5),
                   1e-12);
}

TEST(CtrvTest, TurningMatchesClosedFormIncludingTinyYawRates) {
  const Pose2 start{-3.0, 4.0, 2.5};
  for (double w : {0.5, -1.2, 1e-5, 1e-7, -1e-9}) {
    SCOPED_TRACE(w);
    // The long-double reference itself is good to ~v/w * 1e-19 m.
    const double tol = std::abs(w) > 1e-3 ? 1e-12 : 2e-9;
    expect_pose_near(integrate_ctrv(start, 5.0, w, 2.0), closed_form(start, 5.0, w, 2.0), tol);
  }
}

TEST(CtrvTest, FullCircleReturnsToStart) {
  const Pose2 start{0.0, 0.0, 0.0};
  // Radius 1 m, one turn per second.
  const Pose2 end = integrate_ctrv(start, 2.0 * M_PI, 2.0 * M_PI, 1.0);
  expect_pose_near(end, start, 1e-12);
  const Pose2 half = integrate_ctrv(start, 2.0 * M_PI, 2.0 * M_PI, 0.5);
  expect_pose_near(half, {0.0, 2.0, M_PI}, 1e-12);
}

TEST(EgoMotionBufferTest, ConstantTurnAt100HzIsExactAndInterpolatesOnTheArc) {
  EgoMotionBuffer buf({});
  const double v = 12.0, w = 0.3;
  for (int i = 0; i <= 300; ++i) ASSERT_EQ(buf.add(sample(i * 10 * kMs, v, w)), SampleError::kNone);
  const Pose2 origin{};
  expect_pose_near(buf.latest_pose(), closed_form(origin, v, w, 3.0), 1e-9);
  // Between samples, not on a sample stamp.
  const StampNs t = 1234 * kMs + 567'000;
  const EgoPoseResult r = buf.pose_at(t);
  ASSERT_TRUE(r.ok());
  expect_pose_near(r.pose_in_world, closed_form(origin, v, w, static_cast<double>(t) * 1e-9), 1e-9);
  EXPECT_DOUBLE_EQ(r.rates.speed_mps, v);
  EXPECT_DOUBLE_EQ(r.rates.yaw_rate_radps, w);
}

TEST(EgoMotionBufferTest, IntervalRulesDifferOnAStep) {
  EgoMotionOptions mean_opts;
  EgoMotionOptions hold_opts;
  hold_opts.interval_rule = EgoIntervalRule::kHoldNewer;
  EgoMotionBuffer mean(mean_opts), hold(hold_opts);
  for (EgoMotionBuffer* b : {&mean, &hold}) {
    ASSERT_EQ(b->add(sample(0, 0.0, 0.0)), SampleError::kNone);
    ASSERT_EQ(b->add(sample(100 * kMs, 10.0, 0.0)), SampleError::kNone);
  }
  EXPECT_NEAR(mean.latest_pose().x_m, 0.5, 1e-12);  // mean speed 5 m/s for 0.1 s
  EXPECT_NEAR(hold.latest_pose().x_m, 1.0, 1e-12);  // 10 m/s for 0.1 s
}

TEST(EgoMotionBufferTest, BackwardsAndDuplicateStampsAreReportedNotIntegrated) {
  EgoMotionBuffer buf({});
  ASSERT_EQ(buf.add(sample(0, 1.0, 0.0)), SampleError::kNone);
  ASSERT_EQ(buf.add(sample(100 * kMs, 1.0, 0.0)), SampleError::kNone);
  const Pose2 before = buf.latest_pose();
  EXPECT_EQ(buf.add(sample(50 * kMs, 50.0, 1.0)), SampleError::kStampBackwards);
  EXPECT_EQ(buf.add(sample(100 * kMs, 50.0, 1.0)), SampleError::kStampBackwards);
  EXPECT_EQ(buf.size(), 2u);
  expect_pose_near(buf.latest_pose(), before, 0.0);
}

TEST(EgoMotionBufferTest, GapRestartsWithoutInventingMotion) {
  EgoMotionOptions o;
  o.max_gap_s = 0.2;
  EgoMotionBuffer buf(o);
  ASSERT_EQ(buf.add(sample(0, 10.0, 0.0)), SampleError::kNone);
  ASSERT_EQ(buf.add(sample(100 * kMs, 10.0, 0.0)), SampleError::kNone);
  EXPECT_EQ(buf.add(sample(2 * kS, 10.0, 0.0)), SampleError::kStampGap);
  // The pose did not move across the gap, and the gap cannot be interpolated.
  EXPECT_NEAR(buf.latest_pose().x_m, 1.0, 1e-12);
  EXPECT_EQ(buf.pose_at(1 * kS).error, SampleError::kStampBeforeHistory);
  // Integration goes on after the gap.
  ASSERT_EQ(buf.add(sample(2 * kS + 100 * kMs, 10.0, 0.0)), SampleError::kNone);
  EXPECT_NEAR(buf.latest_pose().x_m, 2.0, 1e-12);
}

TEST(EgoMotionBufferTest, FutureStampsAreRejectedAgainstTheCallersClock) {
  EgoMotionBuffer buf({});
  const StampNs now = 10 * kS;
  EXPECT_EQ(buf.add(sample(now + kS, 1.0, 0.0), now), SampleError::kStampInFuture);
  EXPECT_TRUE(buf.empty());
  EXPECT_EQ(buf.add(sample(now + 10 * kMs, 1.0, 0.0), now), SampleError::kNone);  // within 50 ms
}

TEST(EgoMotionBufferTest, ExtremeStampsAreReportedWithoutOverflow) {
  constexpr StampNs lo = std::numeric_limits<StampNs>::min();
  constexpr StampNs hi = std::numeric_limits<StampNs>::max();
  EgoMotionBuffer buf({});
  EXPECT_EQ(buf.add(sample(hi, 1.0, 0.0), lo), SampleError::kStampInFuture);
  EXPECT_EQ(buf.add(sample(lo, 1.0, 0.0)), SampleError::kNone);
  EXPECT_EQ(buf.add(sample(hi, 1.0, 0.0)), SampleError::kStampGap);
  EXPECT_EQ(buf.add(sample(lo, 1.0, 0.0)), SampleError::kStampBackwards);
  EXPECT_EQ(buf.pose_at(lo).error, SampleError::kStampBeforeHistory);
  EXPECT_TRUE(buf.pose_at(hi).ok());
  EXPECT_NEAR(seconds_between(lo, hi), 18446744073.709551615, 1e-6);
  EXPECT_NEAR(seconds_between(hi, lo), -18446744073.709551615, 1e-6);
  EXPECT_DOUBLE_EQ(seconds_between(5, 3), -2e-9);
}

TEST(EgoMotionBufferTest, HistoryIsBounded) {
  EgoMotionOptions o;
  o.history_size_samples = 16;
  EgoMotionBuffer buf(o);
  for (int i = 0; i < 100; ++i) ASSERT_EQ(buf.add(sample(i * 10 * kMs, 1.0, 0.0)), SampleError::kNone);
  EXPECT_EQ(buf.size(), 16u);
  EXPECT_EQ(buf.oldest_stamp_ns(), 84 * 10 * kMs);
  EXPECT_EQ(buf.pose_at(83 * 10 * kMs).error, SampleError::kStampBeforeHistory);
  const EgoPoseResult r = buf.pose_at(90 * 10 * kMs + 5 * kMs);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r.pose_in_world.x_m, 0.905, 1e-12);
}

TEST(EgoMotionBufferTest, QueriesOutsideTheHistoryAreReported) {
  EgoMotionBuffer buf({});
  EXPECT_EQ(buf.pose_at(0).error, SampleError::kNoEgoMotion);
  ASSERT_EQ(buf.add(sample(kS, 1.0, 0.0)), SampleError::kNone);
  EXPECT_TRUE(buf.pose_at(kS).ok());
  EXPECT_EQ(buf.pose_at(kS + 1).error, SampleError::kStampAfterEgoMotion);
  EXPECT_EQ(buf.pose_at(kS - 1).error, SampleError::kStampBeforeHistory);
}

TEST(EgoMotionBufferTest, BadValuesAreRejected) {
  EgoMotionBuffer buf({});
  EXPECT_EQ(buf.add(sample(0, std::nan(""), 0.0)), SampleError::kNonFiniteValue);
  EXPECT_EQ(buf.add(sample(0, 1.0, INFINITY)), SampleError::kNonFiniteValue);
  EXPECT_EQ(buf.add(sample(0, 1000.0, 0.0)), SampleError::kSpeedOutOfLimits);
  EXPECT_EQ(buf.add(sample(0, 1.0, -50.0)), SampleError::kYawRateOutOfLimits);
  EgoMotion m = sample(0, 1.0, 0.0);
  m.has_acceleration = true;
  m.acceleration_mps2 = std::nan("");
  EXPECT_EQ(buf.add(m), SampleError::kNonFiniteValue);
  EXPECT_TRUE(buf.empty());
}

TEST(EgoMotionOptionsTest, ValidateNamesTheField) {
  EgoMotionOptions o;
  o.history_size_samples = 1;
  try {
    o.validate();
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("history_size_samples"), std::string::npos);
  }
  EgoMotionOptions g;
  g.max_gap_s = -1.0;
  EXPECT_THROW(g.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace pfs
