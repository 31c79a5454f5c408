// pfsd's V2V rate control: known sequences of sample verdicts and the control points they give.
#include "pfsd/daemon/v2v_rate_control.hpp"

#include <gtest/gtest.h>

namespace pfsd {
namespace {

constexpr std::size_t kFits = 150;  // bytes of a sample with room to spare

// Settles after a change: the maps that follow are not judged.
void settle(V2vRateControl& c) {
  for (int i = 0; i < V2vRateControl::kSettleMaps; ++i) c.map_done();
}

// A sample above the target (coarsened, the whole 188 bytes).
bool miss(V2vRateControl& c) { return c.sample(false, true, 188); }

// From 70: two misses, each settled, leave 62 control points.
void down_to_62(V2vRateControl& c) {
  miss(c);
  settle(c);
  miss(c);
  settle(c);
}

TEST(V2vRateControl, MissesTakePointsDownToTheFloorOncePerSettledChange) {
  V2vRateControl c;
  c.configure(true, 70, 50, 4);
  EXPECT_EQ(c.points(), 70);
  EXPECT_FALSE(c.sample(true, false, 188));  // fits at 70: nothing to do
  EXPECT_TRUE(miss(c));
  EXPECT_EQ(c.points(), 66);
  // Samples of the maps right after the change are not judged.
  for (int i = 0; i < V2vRateControl::kSettleMaps - 1; ++i) {
    c.map_done();
    EXPECT_FALSE(miss(c));
  }
  EXPECT_EQ(c.points(), 66);
  c.map_done();
  EXPECT_TRUE(miss(c));
  EXPECT_EQ(c.points(), 62);
  for (int expect : {58, 54, 50}) {
    settle(c);
    EXPECT_TRUE(miss(c));
    EXPECT_EQ(c.points(), expect);
  }
  settle(c);
  c.sample(true, true, 188);  // within the target at the floor: stays
  EXPECT_EQ(c.points(), 50);
}

// Fewer points did not reach the target (a miss at the floor): the maps get all their points
// back and misses take none for kBackoffSamples samples; then the control tries again.
TEST(V2vRateControl, AMissAtTheFloorGivesEveryPointBackForAWhile) {
  V2vRateControl c;
  c.configure(true, 70, 62, 4);
  down_to_62(c);
  ASSERT_EQ(c.points(), 62);
  EXPECT_TRUE(miss(c));
  EXPECT_EQ(c.points(), 70);
  EXPECT_EQ(c.backoff(), V2vRateControl::kBackoffSamples);
  settle(c);
  for (int i = 0; i < V2vRateControl::kBackoffSamples; ++i) EXPECT_FALSE(miss(c));
  EXPECT_EQ(c.points(), 70);
  EXPECT_EQ(c.backoff(), 0);
  EXPECT_TRUE(miss(c));
  EXPECT_EQ(c.points(), 66);
}

TEST(V2vRateControl, RoomToSpareInARowGivesPointsBack) {
  V2vRateControl c;
  c.configure(true, 70, 50, 4);
  down_to_62(c);
  ASSERT_EQ(c.points(), 62);
  for (int i = 0; i < V2vRateControl::kRoomSamples - 1; ++i)
    EXPECT_FALSE(c.sample(true, false, kFits));
  // Within the target but not with room to spare (coarsened, or more than kRoomBytes) starts
  // the count again.
  EXPECT_FALSE(c.sample(true, true, kFits));
  EXPECT_FALSE(c.sample(true, false, V2vRateControl::kRoomBytes + 1));
  for (int i = 0; i < V2vRateControl::kRoomSamples - 1; ++i)
    EXPECT_FALSE(c.sample(true, false, kFits));
  EXPECT_TRUE(c.sample(true, false, V2vRateControl::kRoomBytes));
  EXPECT_EQ(c.points(), 66);
  settle(c);
  for (int i = 0; i < V2vRateControl::kRoomSamples; ++i) c.sample(true, false, kFits);
  EXPECT_EQ(c.points(), 70);
  settle(c);
  for (int i = 0; i < 3 * V2vRateControl::kRoomSamples; ++i) c.sample(true, false, kFits);
  EXPECT_EQ(c.points(), 70);  // never above the configured number
}

TEST(V2vRateControl, OffOrNoRoomBelowTheConfiguredNumberChangesNothing) {
  V2vRateControl off;
  off.configure(false, 70, 50, 4);
  for (int i = 0; i < 10; ++i) {
    settle(off);
    EXPECT_FALSE(miss(off));
  }
  EXPECT_EQ(off.points(), 70);
  V2vRateControl floor_at_top;
  floor_at_top.configure(true, 40, 50, 4);  // min_control_points above control_points
  EXPECT_FALSE(miss(floor_at_top));
  EXPECT_EQ(floor_at_top.points(), 40);
  // The floor is never below the extractor's own minimum (given as 10 here).
  V2vRateControl tiny;
  tiny.configure(true, 16, 4, 10);
  for (int expect : {12, 10}) {
    settle(tiny);
    EXPECT_TRUE(miss(tiny));
    EXPECT_EQ(tiny.points(), expect);
  }
  settle(tiny);
  EXPECT_TRUE(miss(tiny));  // a miss at that floor: all points back
  EXPECT_EQ(tiny.points(), 16);
  EXPECT_GT(tiny.backoff(), 0);
  // configure() (a reload) starts again from the configured number, without a back-off.
  tiny.configure(true, 16, 4, 10);
  EXPECT_EQ(tiny.points(), 16);
  EXPECT_EQ(tiny.backoff(), 0);
}

}  // namespace
}  // namespace pfsd
