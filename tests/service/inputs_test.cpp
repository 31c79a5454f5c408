// Input admission (pfsd/daemon/inputs.hpp): a sample is checked before it takes a slot, and
// every sample that does not reach the pipeline is counted by reason. The attack these tests
// replay: a flood of samples that will be rejected evicted valid queued ones (the slot was taken
// before the checks ran), and samples evicted from a full queue were counted nowhere.
#include "pfsd/daemon/inputs.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace pfsd {
namespace {

pfs_msgs::msg::EgoMotion ego_msg(double speed, int sec) {
  pfs_msgs::msg::EgoMotion m;
  m.header().stamp().sec(sec);
  m.speed_mps(speed);
  return m;
}

std::uint64_t count(const InputHealth& h, std::string_view reason) {
  for (std::size_t i = 0; i < RejectCatalogue::kSize; ++i)
    if (RejectCatalogue::name(i) == reason) return h.rejected_count(i);
  ADD_FAILURE() << "no reason " << reason;
  return 0;
}

TEST(Inputs, AFloodOfInvalidSamplesEvictsNoValidOne) {
  Input<pfs::EgoMotion> in("rt/vehicle/ego_motion", 1.0, true, 2);
  in.admit(ego_msg(1.0, 1), 0);
  in.admit(ego_msg(2.0, 2), 0);
  for (int i = 0; i < 50; ++i) in.admit(ego_msg(std::nan(""), 3 + i), 0);
  EXPECT_EQ(in.queue().queued(), 2u);
  EXPECT_EQ(count(in.health(), "non_finite"), 50u);
  EXPECT_EQ(count(in.health(), "queue_evicted"), 0u);
  auto* a = in.queue().take();
  auto* b = in.queue().take();
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(a->sample.speed_mps, 1.0);
  EXPECT_EQ(b->sample.speed_mps, 2.0);
  EXPECT_EQ(in.health().received_count(), 52u);
}

TEST(Inputs, SamplesDroppedFromAFullQueueAreCountedAsEvicted) {
  Input<pfs::EgoMotion> in("rt/vehicle/ego_motion", 1.0, true, 2);
  for (int i = 0; i < 5; ++i) in.admit(ego_msg(1.0 + i, 1 + i), 0);
  EXPECT_EQ(count(in.health(), "queue_evicted"), 3u);  // newest data wins: 3 older ones lost
  EXPECT_EQ(in.health().rejected_total(), 3u);
  auto* a = in.queue().take();
  auto* b = in.queue().take();
  EXPECT_EQ(a->sample.speed_mps, 4.0);
  EXPECT_EQ(b->sample.speed_mps, 5.0);
  // Both slots held by the consumer: a new sample has nowhere to go (queue_overflow).
  in.admit(ego_msg(9.0, 9), 0);
  EXPECT_EQ(count(in.health(), "queue_overflow"), 1u);
  in.queue().release(a);
  in.queue().release(b);
}

TEST(Inputs, AdmissionSwapsBuffersInsteadOfCopying) {
  Input<pfs::RadarScan> in("rt/sensors/radar/scan", 1.0, true, 2,
                           [](pfs::RadarScan& s) { s.detections.reserve(64); });
  pfs_msgs::msg::RadarScan m;
  m.mounting_pose().orientation().w(1.0);
  m.fov_azimuth_rad(1.0f);
  m.range_max_m(50.0f);
  m.detections().resize(10);
  in.admit(m, 0);
  auto* s = in.queue().take();
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->sample.detections.size(), 10u);
  EXPECT_GE(s->sample.detections.capacity(), 64u);  // a prepared buffer, not a fresh one
  in.queue().release(s);
}

}  // namespace
}  // namespace pfsd
