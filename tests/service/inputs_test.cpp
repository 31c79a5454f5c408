// Input admission (pfsd/daemon/inputs.hpp): a sample is checked before it takes a slot, and
// every sample that does not reach the pipeline is counted by reason. The attack these tests
// replay: a flood of samples that will be rejected evicted valid queued ones (the slot was taken
// before the checks ran), and samples evicted from a full queue were counted nowhere.
#include "pfsd/daemon/inputs.hpp"

#include <gtest/gtest.h>

#include <array>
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

namespace pfsd {
namespace {

geometry_msgs::msg::PoseWithCovarianceStamped global_msg(const char* frame, double var_m2,
                                                         int sec) {
  geometry_msgs::msg::PoseWithCovarianceStamped m;
  m.header().stamp().sec(sec);
  m.header().frame_id(frame);
  m.pose().pose().orientation().w(1.0);
  std::array<double, 36> c{};
  c[0] = c[7] = var_m2;
  c[35] = 0.01;
  m.pose().covariance(c);
  return m;
}

TEST(Inputs, GlobalPosesInAnotherFrameOrAbsurdlyVagueAreRefusedBeforeASlot) {
  DaemonConfig config;
  config.shared_frame.enabled = true;
  config.shared_frame.max_sigma_m = 10.0;
  Inputs inputs(config);
  Input<pfs::GlobalPose>& in = inputs.global_pose;
  in.admit(global_msg("enu", 0.25, 1), 0);
  in.admit(global_msg("map", 0.25, 2), 0);   // another frame
  in.admit(global_msg("enu", 1e12, 3), 0);   // sigma 1e6 m
  in.admit(global_msg("enu", 99.0, 4), 0);   // sigma 9.95 m: within the limit
  EXPECT_EQ(count(in.health(), "frame_mismatch"), 1u);
  EXPECT_EQ(count(in.health(), "uncertain"), 1u);
  EXPECT_EQ(in.queue().queued(), 2u);
  EXPECT_EQ(inputs.rejected_total(), 2u);
}

}  // namespace
}  // namespace pfsd
