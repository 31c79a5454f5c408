// What one sample, or one writer, may do to pfsd's inputs (issue #18, defects 9, 14, 16):
// - an image core would refuse as too large is refused on admission, before it is copied past
//   its slot's reserve (it was copied on the DDS thread and rejected later);
// - a forged DDS source timestamp is not used for latency (it set Status' latency p99 to
//   1.8e12 ms), and is counted;
// - a second ego-motion writer cannot take the pose over while the first one is alive.
#include <gtest/gtest.h>

#include <set>
#include <string_view>

#include "pfsd/daemon/inputs.hpp"
#include "pfsd/daemon/status_report.hpp"
#include "pfsd/daemon/writer_ownership.hpp"
#include "pfsd/daemon/tuning.hpp"

namespace pfsd {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kS = 1'000'000'000;

std::uint64_t count(const InputHealth& h, std::string_view reason) {
  for (std::size_t i = 0; i < RejectCatalogue::kSize; ++i)
    if (RejectCatalogue::name(i) == reason) return h.rejected_count(i);
  ADD_FAILURE() << "no reason " << reason;
  return 0;
}

pfs_msgs::msg::DisparityImage image_msg(std::uint32_t w, std::uint32_t h) {
  pfs_msgs::msg::DisparityImage m;
  m.width(w);
  m.height(h);
  m.data().assign(static_cast<std::size_t>(w) * h, 0);
  m.mounting_pose().orientation().w(1.0);
  m.fx(800.0f);
  m.fy(800.0f);
  m.baseline_m(0.3f);
  m.disparity_scale(1.0f / 16.0f);
  return m;
}

pfs_msgs::msg::EgoMotion ego_msg(double speed, std::int64_t stamp_ns) {
  pfs_msgs::msg::EgoMotion m;
  m.header().stamp(to_msg_time(stamp_ns));
  m.speed_mps(speed);
  return m;
}

WriterId writer(std::uint8_t n) {
  WriterId id{};
  id[0] = n;
  id[15] = 1;
  return id;
}

// --- defect 9: an oversized image is refused before it is copied --------------------------------

TEST(InputCost, AnImageAboveTheLimitsIsRefusedBeforeItIsCopied) {
  DaemonConfig config;  // limits: 4 000 000 pixels, 8192 x 8192; slots reserve 4 000 000
  Inputs inputs(config);
  auto& stereo = inputs.stereo;
  // 2048 x 2048 = 4 194 304 pixels: within the IDL bound, above the configured limit.
  stereo.admit(image_msg(2048, 2048), 0);
  // 4 000 000 x 1: within max_image_pixels, far above the width limit.
  stereo.admit(image_msg(4'000'000, 1), 0);
  EXPECT_EQ(count(stereo.health(), "image_too_large"), 2u);
  EXPECT_EQ(stereo.queue().queued(), 0u);
  // The scratch buffer an admitted image lands in kept the slots' reserve: nothing grew it.
  stereo.admit(image_msg(640, 480), 0);
  auto* s = stereo.queue().take();
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->sample.data.size(), 640u * 480u);
  EXPECT_EQ(s->sample.data.capacity(), config.mapping.limits.max_image_pixels);
  stereo.queue().release(s);
}

TEST(InputCost, ALaserScanAboveTheConfiguredBeamsIsRefusedBeforeItIsCopied) {
  DaemonConfig config;
  config.laser.enabled = true;
  config.mapping.limits.max_laser_beams = 100;
  Inputs inputs(config);
  sensor_msgs::msg::LaserScan m;
  m.angle_increment(0.01f);
  m.range_max(10.0f);
  m.ranges().assign(101, 1.0f);
  inputs.laser.admit(m, 0);
  EXPECT_EQ(count(inputs.laser.health(), "bound_exceeded"), 1u);
  EXPECT_EQ(inputs.laser.queue().queued(), 0u);
}

// --- defect 16: a forged source timestamp does not reach the latency -----------------------------

TEST(SourceClock, OnlyStampsAtOrBeforeArrivalAndYoungerThanTenSecondsArePlausible) {
  const std::int64_t arrival = 1'700'000'000 * kS;
  EXPECT_TRUE(source_clock_plausible(arrival, arrival));
  EXPECT_TRUE(source_clock_plausible(arrival - 3 * kMs, arrival));
  EXPECT_TRUE(source_clock_plausible(arrival - tuning::kSourceClockMaxAgeNs, arrival));
  EXPECT_TRUE(source_clock_plausible(arrival + tuning::kSourceClockMaxAheadNs, arrival));
  EXPECT_FALSE(source_clock_plausible(arrival + tuning::kSourceClockMaxAheadNs + 1, arrival));
  EXPECT_FALSE(source_clock_plausible(arrival - tuning::kSourceClockMaxAgeNs - 1, arrival));
  EXPECT_FALSE(source_clock_plausible(1 * kS, arrival));            // 1970: 1.7e12 ms "latency"
  EXPECT_FALSE(source_clock_plausible(arrival + 3600 * kS, arrival));  // an hour ahead
  EXPECT_FALSE(source_clock_plausible(-5 * kS, arrival));
}

TEST(SourceClock, AForgedStampIsCountedAndNotKeptForLatency) {
  Input<pfs::EgoMotion> in("rt/vehicle/ego_motion", 1.0, true, 4);
  const std::int64_t now = wall_ns();
  in.admit(ego_msg(1.0, 1 * kS), 1 * kS);                // forged: 1970
  in.admit(ego_msg(1.0, 2 * kS), now + 3600 * kS);       // forged: an hour ahead
  in.admit(ego_msg(1.0, 3 * kS), now - 2 * kMs);         // a real one
  in.admit(ego_msg(1.0, 4 * kS), 0);                     // none at all: not counted
  EXPECT_EQ(in.health().source_clock_off_count(), 2u);
  EXPECT_EQ(in.health().rejected_total(), 0u);  // the samples themselves are fine
  std::vector<std::int64_t> sources;
  while (auto* s = in.queue().take()) {
    sources.push_back(s->source_ns);
    in.queue().release(s);
  }
  ASSERT_EQ(sources.size(), 4u);
  EXPECT_EQ(sources[0], 0);
  EXPECT_EQ(sources[1], 0);
  EXPECT_EQ(sources[2], now - 2 * kMs);
  EXPECT_EQ(sources[3], 0);
}

TEST(SourceClock, StatusLatencyStaysSaneWhenEverySampleIsForged) {
  DaemonConfig config;
  config.radar.unknown_frame_ids = "accept";  // bare scans of no configured radar
  Inputs inputs(config);
  StatusReport status(config);
  DaemonStats stats;
  // 100 maps from radar scans, every other one stamped in 1970 at the source.
  for (int i = 0; i < 100; ++i) {
    const std::int64_t now = wall_ns();
    const std::int64_t forged = (i % 2 == 0) ? 1 * kS : now - 5 * kMs;
    pfs_msgs::msg::RadarScan m;
    m.mounting_pose().orientation().w(1.0);
    m.fov_azimuth_rad(1.0f);
    m.range_max_m(50.0f);
    inputs.radar.admit(m, forged);
    auto* s = inputs.radar.queue().take();
    ASSERT_NE(s, nullptr);
    status.latency_parts(s->source_ns, s->arrival_ns, s->arrival_ns, s->arrival_ns,
                         s->arrival_ns, stats);
    status.map_done(1.0, s->source_ns, wall_ns());
    inputs.radar.queue().release(s);
  }
  const pfs_msgs::msg::Status& msg = status.build(wall_ns(), {inputs, stats, nullptr, 16});
  EXPECT_LT(msg.latency_ms_p99(), 1000.0f);
  EXPECT_GE(msg.latency_ms_p99(), 0.0f);
  EXPECT_EQ(msg.inputs()[0].source_clock_off(), 50u);
}

// --- defect 14: one ego-motion writer at a time ------------------------------------------------

TEST(WriterOwnership, TheFirstWriterOwnsUntilItIsSilentForTheSilenceTime) {
  using V = WriterOwnership::Verdict;
  WriterOwnership o(200 * kMs);
  EXPECT_EQ(o.admit(writer(1), 0), V::kFirst);
  EXPECT_EQ(o.admit(writer(2), 5 * kMs), V::kOther);
  EXPECT_EQ(o.admit(writer(1), 10 * kMs), V::kOwner);
  EXPECT_EQ(o.admit(writer(2), 15 * kMs), V::kOther);
  // The owner's last sample at 10 ms: at 210 ms it has been silent 200 ms, not longer.
  EXPECT_EQ(o.admit(writer(2), 210 * kMs), V::kOther);
  EXPECT_EQ(o.admit(writer(2), 211 * kMs), V::kTakeover);
  EXPECT_EQ(o.admit(writer(2), 220 * kMs), V::kOwner);
  // The old owner is now the other writer.
  EXPECT_EQ(o.admit(writer(1), 225 * kMs), V::kOther);
  ASSERT_TRUE(o.owner().has_value());
  EXPECT_EQ(*o.owner(), writer(2));
}

TEST(WriterOwnership, AnotherWritersSamplesDoNotKeepTheOwnershipAlive) {
  using V = WriterOwnership::Verdict;
  WriterOwnership o(200 * kMs);
  EXPECT_EQ(o.admit(writer(1), 0), V::kFirst);
  for (int i = 1; i < 100; ++i) EXPECT_EQ(o.admit(writer(2), i * kMs), V::kOther);
  EXPECT_EQ(o.admit(writer(3), 201 * kMs), V::kTakeover);  // writer 1 silent: next one owns
}

TEST(WriterOwnership, ASecondEgoWriterIsRefusedAndCountedWhileTheOwnerIsAlive) {
  DaemonConfig config;
  config.pipeline.ego_timeout_s = 60.0;  // the owner stays alive through the test
  Inputs inputs(config);
  auto& ego = inputs.ego;
  // The attack: the owner at 100 Hz, another writer 40 ms ahead at 200 Hz.
  for (int i = 0; i < 10; ++i) {
    ego.admit(ego_msg(10.0, i * 10 * kMs), 0, writer(1));
    ego.admit(ego_msg(-5.0, i * 10 * kMs + 40 * kMs), 0, writer(2));
    ego.admit(ego_msg(-5.0, i * 10 * kMs + 45 * kMs), 0, writer(2));
  }
  EXPECT_EQ(count(ego.health(), "other_writer"), 20u);
  EXPECT_EQ(ego.health().writer_changes(), 0u);
  int queued = 0;
  while (auto* s = ego.queue().take()) {
    EXPECT_EQ(s->sample.speed_mps, 10.0);  // only the owner's samples reach the pipeline
    ++queued;
    ego.queue().release(s);
  }
  EXPECT_EQ(queued, 10);
}

TEST(WriterOwnership, ANewWriterTakesOverASilentOwnerAndTheChangeIsCounted) {
  DaemonConfig config;
  config.pipeline.ego_timeout_s = 1e-9;  // silent at once: the next writer takes over
  Inputs inputs(config);
  auto& ego = inputs.ego;
  ego.admit(ego_msg(10.0, 10 * kMs), 0, writer(1));
  // The steady clock advances by more than 1 ns between two admissions.
  ego.admit(ego_msg(3.0, 20 * kMs), 0, writer(2));
  EXPECT_EQ(ego.health().writer_changes(), 1u);
  EXPECT_EQ(count(ego.health(), "other_writer"), 0u);
  EXPECT_EQ(ego.queue().queued(), 2u);
}

TEST(WriterOwnership, OtherInputsAcceptManyWriters) {
  DaemonConfig config;
  config.radar.unknown_frame_ids = "accept";  // bare scans of no configured radar
  Inputs inputs(config);
  pfs_msgs::msg::RadarScan m;
  m.mounting_pose().orientation().w(1.0);
  m.fov_azimuth_rad(1.0f);
  m.range_max_m(50.0f);
  inputs.radar.admit(m, 0, writer(1));
  inputs.radar.admit(m, 0, writer(2));  // two radars
  EXPECT_EQ(inputs.radar.health().rejected_total(), 0u);
  EXPECT_EQ(inputs.radar.queue().queued(), 2u);
}

TEST(RejectCatalogue, EveryReasonHasANameOfItsOwnAndUndecodableSamplesAreTotals) {
  std::set<std::string_view> names;
  for (std::size_t i = 0; i < RejectCatalogue::kSize; ++i) names.insert(RejectCatalogue::name(i));
  EXPECT_EQ(names.size(), RejectCatalogue::kSize);
  EXPECT_EQ(RejectCatalogue::name(RejectCatalogue::kUndecodable), "undecodable");
  EXPECT_EQ(RejectCatalogue::name(RejectCatalogue::kOtherWriter), "other_writer");
  InputHealth h("rt/sensors/radar/scan", 0.2, true);
  h.rejected(RejectCatalogue::kQueueOverflow);
  h.set_undecodable(7);
  h.set_undecodable(9);  // the reader's total, not an increment
  EXPECT_EQ(count(h, "undecodable"), 9u);
  EXPECT_EQ(h.rejected_total(), 10u);
}

}  // namespace
}  // namespace pfsd
