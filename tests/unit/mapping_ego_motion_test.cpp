// Ego-motion: exact CTRV arcs against the closed form, interpolation, bounded history, and the
// samples that must be reported instead of integrated.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "pfs/mapping/ego_motion.hpp"
#include "pfs/mapping/grid_mapper.hpp"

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
  // One sample's jump is not believed (max_jump_s, restart_confirm_samples): the history stays.
  EXPECT_EQ(buf.add(sample(hi, 1.0, 0.0)), SampleError::kStampJump);
  EXPECT_EQ(buf.add(sample(lo, 1.0, 0.0)), SampleError::kStampBackwards);
  EXPECT_TRUE(buf.pose_at(lo).ok());
  EXPECT_EQ(buf.pose_at(hi).error, SampleError::kStampAfterEgoMotion);
  // Believed at once when one sample confirms a restart.
  EgoMotionOptions once;
  once.restart_confirm_samples = 1;
  EgoMotionBuffer trusting(once);
  EXPECT_EQ(trusting.add(sample(lo, 1.0, 0.0)), SampleError::kNone);
  EXPECT_EQ(trusting.add(sample(hi, 1.0, 0.0)), SampleError::kStampGap);
  EXPECT_EQ(trusting.pose_at(lo).error, SampleError::kStampBeforeHistory);
  EXPECT_TRUE(trusting.pose_at(hi).ok());
  EXPECT_EQ(trusting.add(sample(lo, 1.0, 0.0)), SampleError::kStampGap);
  EXPECT_TRUE(trusting.pose_at(lo).ok());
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
  EgoMotionOptions o;
  o.max_extrapolation_s = 0.0;  // exact: nothing after the newest sample
  EgoMotionBuffer buf(o);
  EXPECT_EQ(buf.pose_at(0).error, SampleError::kNoEgoMotion);
  EXPECT_FALSE(buf.covers(0));
  ASSERT_EQ(buf.add(sample(kS, 1.0, 0.0)), SampleError::kNone);
  EXPECT_TRUE(buf.pose_at(kS).ok());
  EXPECT_TRUE(buf.covers(kS));
  EXPECT_EQ(buf.pose_at(kS + 1).error, SampleError::kStampAfterEgoMotion);
  EXPECT_FALSE(buf.covers(kS + 1));
  EXPECT_EQ(buf.pose_at(kS - 1).error, SampleError::kStampBeforeHistory);
  EXPECT_FALSE(buf.covers(kS - 1));
}

TEST(EgoMotionBufferTest, ExtrapolatesOnTheNewestArcWithinTheHorizonOnly) {
  EgoMotionOptions o;
  o.max_extrapolation_s = 0.03;
  EgoMotionBuffer buf(o);
  const double v = 15.0, w = 0.4;
  for (int i = 0; i <= 100; ++i) ASSERT_EQ(buf.add(sample(i * 10 * kMs, v, w)), SampleError::kNone);
  // Constant turn: the extrapolated pose is the true one.
  const StampNs t = 1000 * kMs + 25 * kMs;
  const EgoPoseResult r = buf.pose_at(t);
  ASSERT_TRUE(r.ok()) << to_string(r.error);
  EXPECT_TRUE(buf.covers(t));
  expect_pose_near(r.pose_in_world, closed_form({}, v, w, 1.025), 1e-9);
  EXPECT_NEAR(r.extrapolated_s, 0.025, 1e-12);
  EXPECT_DOUBLE_EQ(r.rates.speed_mps, v);
  EXPECT_DOUBLE_EQ(r.rates.yaw_rate_radps, w);
  // Inside the history nothing is extrapolated.
  EXPECT_EQ(buf.pose_at(995 * kMs).extrapolated_s, 0.0);
  // Exactly at the horizon still answers; one nanosecond more does not.
  EXPECT_TRUE(buf.pose_at(1030 * kMs).ok());
  EXPECT_EQ(buf.pose_at(1030 * kMs + 1).error, SampleError::kStampAfterEgoMotion);
  EXPECT_FALSE(buf.covers(1030 * kMs + 1));
}

TEST(EgoMotionBufferTest, ExtrapolationUsesTheNewestRatesNotTheIntervalMean) {
  // A step in speed: the mean rule integrates 5 m/s over the last interval, but what is in
  // effect after the newest sample is its own 10 m/s.
  EgoMotionBuffer buf({});
  ASSERT_EQ(buf.add(sample(0, 0.0, 0.0)), SampleError::kNone);
  ASSERT_EQ(buf.add(sample(100 * kMs, 10.0, 0.0)), SampleError::kNone);
  const EgoPoseResult r = buf.pose_at(120 * kMs);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r.pose_in_world.x_m, 0.5 + 10.0 * 0.02, 1e-12);
  EXPECT_DOUBLE_EQ(r.rates.speed_mps, 10.0);
}

TEST(EgoMotionBufferTest, ExtrapolationErrorAfterARateChangeIsBoundedByTheHorizon) {
  // Accelerating at 3 m/s^2 and turning faster: the pose extrapolated 10 ms past the newest
  // sample (one 100 Hz period) is within 0.5 mm of the pose integrated once the next sample is
  // there, so a measurement placed with it lands in the same 0.1 m cell.
  EgoMotionBuffer buf({});
  for (int i = 0; i <= 100; ++i) {
    ASSERT_EQ(buf.add(sample(i * 10 * kMs, 10.0 + 0.03 * i, 0.2 + 0.002 * i)), SampleError::kNone);
  }
  const EgoPoseResult early = buf.pose_at(1005 * kMs);
  ASSERT_TRUE(early.ok());
  ASSERT_GT(early.extrapolated_s, 0.0);
  ASSERT_EQ(buf.add(sample(1010 * kMs, 10.0 + 0.03 * 101, 0.2 + 0.002 * 101)), SampleError::kNone);
  const EgoPoseResult late = buf.pose_at(1005 * kMs);
  ASSERT_TRUE(late.ok());
  EXPECT_EQ(late.extrapolated_s, 0.0);
  const double error_m = (early.pose_in_world.position() - late.pose_in_world.position()).norm();
  EXPECT_GT(error_m, 0.0);  // it is an estimate, not the answer
  EXPECT_LT(error_m, 5e-4);
}

TEST(EgoMotionBufferTest, NoExtrapolationAfterAGapRestart) {
  // After a gap the history restarts with the new sample: extrapolation starts from it, never
  // from the pose before the gap.
  EgoMotionOptions o;
  o.max_gap_s = 0.2;
  EgoMotionBuffer buf(o);
  ASSERT_EQ(buf.add(sample(0, 10.0, 0.0)), SampleError::kNone);
  ASSERT_EQ(buf.add(sample(100 * kMs, 10.0, 0.0)), SampleError::kNone);
  EXPECT_EQ(buf.pose_at(170 * kMs).error, SampleError::kStampAfterEgoMotion);
  EXPECT_EQ(buf.add(sample(2 * kS, 10.0, 0.0)), SampleError::kStampGap);
  const EgoPoseResult r = buf.pose_at(2 * kS + 20 * kMs);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r.pose_in_world.x_m, 1.0 + 0.2, 1e-12);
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
  EgoMotionOptions j;
  j.max_jump_s = 0.1;  // below max_gap_s
  EXPECT_THROW(j.validate(), std::invalid_argument);
  EgoMotionOptions c;
  c.restart_confirm_samples = 0;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  for (double bad : {-0.01, 1.5, std::nan("")}) {
    EgoMotionOptions x;
    x.max_extrapolation_s = bad;
    try {
      x.validate();
      ADD_FAILURE() << "no throw for " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("max_extrapolation_s"), std::string::npos);
    }
  }
}

TEST(GridMapperExtrapolationTest, AScanJustAfterTheNewestEgoMotionIsInsertedAtOnce) {
  // The daemon's case: a radar scan stamped 4 ms after the newest 100 Hz ego-motion sample is
  // inserted with the extrapolated pose instead of waiting for the next sample; one stamped
  // beyond the horizon is still rejected and leaves the grid alone.
  GridMapperOptions o;
  o.ego_motion.max_extrapolation_s = 0.02;
  GridMapper m(o);
  for (int i = 0; i <= 100; ++i) ASSERT_EQ(m.add_ego_motion(sample(i * 10 * kMs, 10.0, 0.0)), SampleError::kNone);
  RadarScan s;
  s.mounting = {3.5, 0.0, 0.5, 0.0, 0.0, 0.0};
  s.fov_azimuth_rad = 17.0 * M_PI / 180.0;
  s.fov_elevation_rad = 0.1;
  s.range_min_m = 0.5;
  s.range_max_m = 200.0;
  s.range_accuracy_m = 0.25;
  s.azimuth_accuracy_rad = 0.01;
  // Static targets: the Doppler of a target dead ahead is -10 m/s at 10 m/s ego speed.
  for (int i = -5; i <= 5; ++i) {
    s.detections.push_back({20.0, 0.02 * i, 0.0, -10.0 * std::cos(0.02 * i), 5.0});
  }

  s.stamp_ns = 1000 * kMs + 21 * kMs;  // beyond 20 ms
  EXPECT_EQ(m.insert_radar(s).error, SampleError::kStampAfterEgoMotion);
  cv::Mat p;
  m.grid().to_free_probability(p);
  EXPECT_EQ(cv::countNonZero(p != 0.5f), 0);

  s.stamp_ns = 1000 * kMs + 4 * kMs;
  const MapperUpdate u = m.insert_radar(s);
  ASSERT_TRUE(u.ok()) << to_string(u.error);
  EXPECT_GT(u.cells_changed, 0);
  // The detections at 20 m ahead of the radar landed where the extrapolated pose (x = 10.04 m)
  // puts them: world x = 10.04 + 3.5 + 20 = 33.54 m is occupied.
  const OccupancyGrid& g = m.grid();
  m.grid().to_free_probability(p);
  const Vec2 origin = g.origin_in_world_m();
  const int col = static_cast<int>(std::floor((33.54 - origin.x()) / g.resolution_m()));
  const int row = static_cast<int>(std::floor((0.0 - origin.y()) / g.resolution_m()));
  EXPECT_LT(p.at<float>(row, col), 0.5f);
}

}  // namespace
}  // namespace pfs
