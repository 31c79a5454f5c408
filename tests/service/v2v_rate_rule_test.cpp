// The V2V rate rule (service/include/pfsd/daemon/v2v_rate_rule.hpp) on map stamps with known
// answers: the configured rate is met on average when maps come faster (within 5 % over 10 s),
// never exceeded in any window, and gaps and restarts do not make bursts.
#include "pfsd/daemon/v2v_rate_rule.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

namespace pfsd {
namespace {

constexpr std::int64_t kMs = 1'000'000;

/// Runs the rule over maps at `map_hz` (each stamp jittered by up to +-jitter_ms) for `seconds`
/// and returns the stamps that became samples.
std::vector<std::int64_t> run(double rate_hz, double map_hz, double seconds, double jitter_ms,
                              unsigned seed = 1) {
  V2vRateRule rule(rate_hz);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-jitter_ms, jitter_ms);
  std::vector<std::int64_t> sent;
  const auto n = static_cast<int>(seconds * map_hz);
  for (int i = 0; i < n; ++i) {
    const auto stamp = static_cast<std::int64_t>(
        1e9 + (static_cast<double>(i) / map_hz * 1e3 + jitter(rng)) * static_cast<double>(kMs));
    if (rule.due(stamp)) {
      rule.sent(stamp);
      sent.push_back(stamp);
    }
  }
  return sent;
}

/// Most samples in any window of `window_s` seconds.
std::size_t most_in_window(const std::vector<std::int64_t>& s, double window_s) {
  std::size_t most = 0;
  const auto w = static_cast<std::int64_t>(window_s * 1e9);
  for (std::size_t i = 0, j = 0; i < s.size(); ++i) {
    while (s[i] - s[j] > w) ++j;
    most = std::max(most, i - j + 1);
  }
  return most;
}

class RateRule : public ::testing::TestWithParam<double> {};

TEST_P(RateRule, MeetsTenHertzFromFasterMapsWithinFivePercentAndNeverExceedsIt) {
  const double map_hz = GetParam();
  for (const double jitter_ms : {0.0, 2.0}) {
    const std::vector<std::int64_t> s = run(10.0, map_hz, 10.0, jitter_ms);
    const double rate = static_cast<double>(s.size() - 1) /
                        (static_cast<double>(s.back() - s.front()) * 1e-9);
    std::printf("[ rate rule ] %.2f maps/s, jitter %.0f ms: %zu samples, %.3f a second\n", map_hz,
                jitter_ms, s.size(), rate);
    EXPECT_NEAR(rate, 10.0, 0.5) << map_hz << " maps/s, jitter " << jitter_ms << " ms";
    // Never faster: in any window of T seconds at most floor(10 T) + 1 samples.
    for (const double t : {0.1, 0.5, 1.0, 3.0})
      EXPECT_LE(most_in_window(s, t), static_cast<std::size_t>(std::floor(10.0 * t + 1e-9)) + 1)
          << map_hz << " maps/s, window " << t << " s";
  }
}

INSTANTIATE_TEST_SUITE_P(MapRates, RateRule, ::testing::Values(15.0, 30.0, 31.25, 60.0));

TEST(RateRule, TheOldMinimumIntervalRuleMadeSevenSamplesASecondFromMapsEvery32Ms) {
  // The case of the capture: maps every 32 ms. Every third map is 96 ms after the last sample,
  // so a minimum-interval rule took every fourth (7.8 a second); the schedule takes 10.
  const std::vector<std::int64_t> s = run(10.0, 1000.0 / 32.0, 10.0, 0.0);
  EXPECT_GE(s.size(), 99u);
  EXPECT_LE(s.size(), 101u);
}

TEST(RateRule, EveryMapIsDueWhenMapsComeSlowerThanTheRateOrTheRateIsZero) {
  EXPECT_EQ(run(10.0, 5.0, 10.0, 0.0).size(), 50u);
  EXPECT_EQ(run(0.0, 30.0, 2.0, 0.0).size(), 60u);
}

TEST(RateRule, AGapStartsTheScheduleAgainInsteadOfABurst) {
  V2vRateRule rule(10.0);
  std::int64_t t = 1'000'000'000;
  rule.sent(t);
  t += 5'000 * kMs;  // five seconds without maps
  ASSERT_TRUE(rule.due(t));
  rule.sent(t);
  // The next map 33 ms later is not due (no catching up on the 49 missed slots)...
  EXPECT_FALSE(rule.due(t + 33 * kMs));
  EXPECT_FALSE(rule.due(t + 66 * kMs));
  // ...the one 100 ms later is.
  EXPECT_TRUE(rule.due(t + 100 * kMs));
}

TEST(RateRule, AStampBeforeTheLastSampleIsARestartedSourceAndDueAtOnce) {
  V2vRateRule rule(10.0);
  rule.sent(10'000 * kMs);
  EXPECT_FALSE(rule.due(10'050 * kMs));
  EXPECT_TRUE(rule.due(2'000 * kMs));
  rule.sent(2'000 * kMs);
  EXPECT_FALSE(rule.due(2'050 * kMs));
  EXPECT_TRUE(rule.due(2'100 * kMs));
}

TEST(RateRule, AMapStampedJustUnderTheSlotIsTakenWithinTheSlack) {
  V2vRateRule rule(10.0, 1 * kMs);
  rule.sent(0 + 1'000 * kMs);
  EXPECT_TRUE(rule.due(1'000 * kMs + 100 * kMs - kMs / 100));  // 99.99 ms
  EXPECT_FALSE(rule.due(1'000 * kMs + 98 * kMs));
}

}  // namespace
}  // namespace pfsd
