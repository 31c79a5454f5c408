// An input's arrival rate against its expected rate (ArrivalRateCheck, issue #24): a camera that
// loses most of its images over the network still delivers some, so it never goes stale; this
// is what makes it "degraded".
#include <gtest/gtest.h>

#include "pfsd/daemon/health.hpp"

namespace pfsd {
namespace {

constexpr std::int64_t kS = 1'000'000'000;

TEST(ArrivalRate, ACameraLosingMostImagesIsLow) {
  ArrivalRateCheck c(10.0, 0.9, 2.0);
  c.update(1, 0);           // first image: the window starts
  c.update(2, 1 * kS);      // within the window: not judged yet
  EXPECT_FALSE(c.rate_hz());
  EXPECT_FALSE(c.low());
  c.update(7, 2 * kS);      // 6 images in 2 s: 3 Hz of 10
  ASSERT_TRUE(c.rate_hz());
  EXPECT_DOUBLE_EQ(*c.rate_hz(), 3.0);
  EXPECT_TRUE(c.low());
  c.update(27, 4 * kS);     // 20 in the next 2 s: back to 10 Hz
  EXPECT_DOUBLE_EQ(*c.rate_hz(), 10.0);
  EXPECT_FALSE(c.low());
}

TEST(ArrivalRate, OneLostImageInAWindowIsNotLow) {
  ArrivalRateCheck c(10.0, 0.9, 2.0);
  c.update(1, 0);
  c.update(20, 2 * kS);  // 19 of 20
  EXPECT_FALSE(c.low());
  c.update(37, 4 * kS);  // 17 of 20: below 90 %
  EXPECT_TRUE(c.low());
}

TEST(ArrivalRate, ASensorThatStopsIsNotLowOnTheSilenceAfterItsLastSample) {
  ArrivalRateCheck c(10.0, 0.9, 2.0);
  c.update(1, 0);
  c.update(21, 2 * kS);                      // 10 Hz
  EXPECT_FALSE(c.low());
  c.update(31, 4 * kS, 1 * kS);              // stopped 1 s ago after 10 more: 10 Hz until then
  c.update(31, 5 * kS, 2 * kS);
  c.update(31, 9 * kS, 6 * kS);              // silent: no new window, it goes stale instead
  EXPECT_FALSE(c.low());
  EXPECT_DOUBLE_EQ(*c.rate_hz(), 10.0);
}

TEST(ArrivalRate, NotJudgedBeforeTheFirstSampleNorWithoutAnExpectedRate) {
  ArrivalRateCheck late(10.0, 0.9, 1.0);
  late.update(0, 0);
  late.update(0, 5 * kS);   // a camera that starts late is not judged on the time it was off
  late.update(1, 6 * kS);
  late.update(11, 7 * kS);  // 10 Hz from its first image on
  EXPECT_FALSE(late.low());
  ArrivalRateCheck off(0.0, 0.9, 1.0);
  off.update(1, 0);
  off.update(2, 10 * kS);
  EXPECT_FALSE(off.low());
}

}  // namespace
}  // namespace pfsd
