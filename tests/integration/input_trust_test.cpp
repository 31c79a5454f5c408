// Hostile publishers against pfsd over DDS on loopback (issue #18, defects 14 and 16): pfsd (the
// Daemon on a thread of its own) maps a simulated scene while
// - a second ego-motion writer sends samples 40 ms ahead of the vehicle's at 200 Hz, each within
//   the limits: it must be refused (other_writer) while the first writer is alive, and take
//   over, counted, once the first one has gone silent;
// - every radar scan carries a forged DDS source timestamp (1970): Status' latency must stay
//   sane and the forged stamps be counted (source_clock_off);
// - bytes that are not CDR of the input's type arrive on the radar and ego-motion topics (a raw
//   writer): pfsd must keep mapping and count them (undecodable).
//
// Domain ids of this file: 86..88. (The range 250..259 given for this work cannot be used: DDS
// domain ids end at 232, pfsd's configuration refuses more, and 220..232 are taken.)
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <fstream>
#include <mutex>
#include <optional>
#include <random>
#include <thread>

#include "pfs/sim/simulator.hpp"
#include "pfs_msgs/msg/DisparityImagePubSubTypes.h"
#include "pfs_msgs/msg/EgoMotionPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapPubSubTypes.h"
#include "pfs_msgs/msg/RadarScanPubSubTypes.h"
#include "pfs_msgs/msg/StatusPubSubTypes.h"
#include "pfsd/daemon/daemon.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/dds.hpp"
#include "pfsd/dds/raw_io.hpp"
#include "pfsd/dds/topic_table.hpp"
#include "pfsd/dds/topics.hpp"
#include "pfsd/formats/scenario_loader.hpp"
#include "support/daemon_thread.hpp"
#include "support/dds_peer.hpp"

namespace pfsd {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr int kDomainEgoWriters = 86;
constexpr int kDomainForgedStamps = 87;
constexpr int kDomainJunkBytes = 88;

std::int64_t now_wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string write_config(const std::string& name, int domain) {
  const auto path = std::filesystem::temp_directory_path() / ("pfsd_trust_" + name + ".yaml");
  std::ofstream(path) << "service:\n  domain_id: " << domain
                      << "\n  transport: loopback\n  vehicle_id: 5\n  status_period_s: 0.2\n"
                      << "  qos_file: " << PFS_SOURCE_DIR << "/config/qos/pfsd_qos.xml\n"
                      << "pipeline:\n  check_future_stamps: false\n  cycle_budget_ms: 1000\n"
                      << "v2v:\n  enabled: false\n";
  return path.string();
}

using pfs_test::DaemonThread;

using EgoWriter = dds::Writer<pfs_msgs::msg::EgoMotion, pfs_msgs::msg::EgoMotionPubSubType>;

/// The test's side: the vehicle's sensors, a second ego-motion writer, a Status reader.
class Peer {
 public:
  explicit Peer(int domain)
      : participant_(options(domain)),
        radar_(participant_, topics::kRadarScan, profiles::kSensorRadarWriter),
        disparity_(participant_, topics::kDisparity, profiles::kSensorDisparityWriter),
        ego_(participant_, topics::kEgoMotion, profiles::kEgoMotionWriter),
        intruder_(participant_, topics::kEgoMotion, profiles::kEgoMotionWriter),
        map_reader_(participant_, topics::kPfsMap, profiles::kMapReader,
                    [this](const pfs_msgs::msg::PfsMap&, const dds::fdds::SampleInfo&) {
                      std::lock_guard<std::mutex> lock(mutex_);
                      ++maps_;
                    }),
        status_reader_(participant_, topics::kStatus, profiles::kStatusReader,
                       [this](const pfs_msgs::msg::Status& s, const dds::fdds::SampleInfo&) {
                         std::lock_guard<std::mutex> lock(mutex_);
                         status_ = s;
                       }) {}

  static dds::ParticipantOptions options(int domain) {
    return pfs_test::loopback_participant(domain, "trust.peer");
  }

  bool wait_matched() {
    return radar_.wait_for_readers(1, 10s) && ego_.wait_for_readers(1, 10s) &&
           intruder_.wait_for_readers(1, 10s) && map_reader_.wait_for_writers(1, 10s) &&
           status_reader_.wait_for_writers(1, 10s);
  }

  /// The vehicle's own sample; radar scans with `radar_source` as their DDS source timestamp
  /// when set.
  void publish(const pfs::sim::Simulator& sim, const pfs::sim::SimEvent& e,
               std::optional<eprosima::fastrtps::Time_t> radar_source) {
    switch (e.kind) {
      case pfs::sim::SimEventKind::kEgoMotion:
        to_msg(*e.ego_motion, "base_link", ego_msg_);
        ego_.write(ego_msg_);
        break;
      case pfs::sim::SimEventKind::kRadarScan:
        // By the radar's name, as pfs sim does: pfsd checks a scan against its radar's geometry.
        to_msg(*e.radar_scan, sim.scenario().radars[e.sensor_index].name, radar_msg_);
        if (radar_source) {
          radar_.get()->write_w_timestamp(&radar_msg_, dds::fdds::HANDLE_NIL, *radar_source);
        } else {
          radar_.write(radar_msg_);
        }
        break;
      case pfs::sim::SimEventKind::kDisparityImage:
        to_msg(*e.disparity, "stereo", disparity_msg_);
        disparity_.write(disparity_msg_);
        break;
      case pfs::sim::SimEventKind::kGlobalPose:  // this test's scene has no GNSS
        break;
    }
  }

  /// The second writer: a plausible sample, `ahead_ns` ahead of `stamp_ns`, turning hard.
  void intrude(pfs::StampNs stamp_ns, std::int64_t ahead_ns) {
    pfs::EgoMotion fake;
    fake.stamp_ns = stamp_ns + ahead_ns;
    fake.speed_mps = 20.0;
    fake.yaw_rate_radps = 0.5;
    to_msg(fake, "base_link", intruder_msg_);
    intruder_.write(intruder_msg_);
  }

  int maps() {
    std::lock_guard<std::mutex> lock(mutex_);
    return maps_;
  }
  std::optional<pfs_msgs::msg::Status> status() {
    std::lock_guard<std::mutex> lock(mutex_);
    return status_;
  }

 private:
  // The state the readers' callbacks touch comes first: pfsd's transient-local Status may
  // arrive while the reader is being made, before members declared after it exist.
  std::mutex mutex_;
  int maps_ = 0;
  std::optional<pfs_msgs::msg::Status> status_;
  dds::Participant participant_;
  dds::Writer<pfs_msgs::msg::RadarScan, pfs_msgs::msg::RadarScanPubSubType> radar_;
  dds::Writer<pfs_msgs::msg::DisparityImage, pfs_msgs::msg::DisparityImagePubSubType> disparity_;
  EgoWriter ego_;
  EgoWriter intruder_;
  dds::Reader<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType> map_reader_;
  dds::Reader<pfs_msgs::msg::Status, pfs_msgs::msg::StatusPubSubType> status_reader_;
  pfs_msgs::msg::RadarScan radar_msg_;
  pfs_msgs::msg::DisparityImage disparity_msg_;
  pfs_msgs::msg::EgoMotion ego_msg_;
  pfs_msgs::msg::EgoMotion intruder_msg_;
};

void init_profiles() { pfs_test::load_shipped_profiles(); }

std::uint64_t rejected(const pfs_msgs::msg::InputStatus& in, std::string_view reason) {
  return pfs_test::rejected_count(in, reason);
}

const pfs_msgs::msg::InputStatus* input(const pfs_msgs::msg::Status& s, std::string_view topic) {
  return pfs_test::status_input(s, topic);
}

void print(const pfs_msgs::msg::Status& s) {
  std::printf("[ status   ] %s\n", s.summary().c_str());
  for (const auto& in : s.inputs()) {
    std::printf("[ input    ] %s: accepted %llu, source_clock_off %llu, writer_changes %llu\n",
                in.topic().c_str(), static_cast<unsigned long long>(in.accepted()),
                static_cast<unsigned long long>(in.source_clock_off()),
                static_cast<unsigned long long>(in.writer_changes()));
    for (const auto& rc : in.rejected())
      std::printf("[ rejected ] %s %s %llu\n", in.topic().c_str(), rc.reason().c_str(),
                  static_cast<unsigned long long>(rc.count()));
  }
}

/// Plays `duration_s` of the inner-city scene in real time. `on_ego` runs after each of the
/// vehicle's ego-motion samples.
void play(pfs::sim::Simulator& sim, Peer& peer, double duration_s,
          std::optional<eprosima::fastrtps::Time_t> radar_source,
          const std::function<void(pfs::StampNs)>& on_ego = {}) {
  pfs::sim::SimEvent e;
  const auto start = Clock::now();
  while (sim.next(e)) {
    const double t_s = sim.time_s();
    if (t_s > duration_s) break;
    std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                              std::chrono::duration<double>(t_s)));
    peer.publish(sim, e, radar_source);
    if (e.kind == pfs::sim::SimEventKind::kEgoMotion && on_ego) on_ego(e.ego_motion->stamp_ns);
  }
}

TEST(InputTrust, ASecondEgoMotionWriterIsRefusedWhileTheFirstIsAliveThenTakesOver) {
  init_profiles();
  pfs::sim::Scenario scenario = load_scenario(resolve_scenario("inner_city"));
  scenario.start_stamp_ns = now_wall_ns();
  pfs::sim::Simulator sim(scenario, pfs::sim::SimulatorOptions{});
  DaemonThread pfsd(write_config("ego_writers", kDomainEgoWriters));
  Peer peer(kDomainEgoWriters);
  ASSERT_TRUE(peer.wait_matched());
  // The attack: 40 ms ahead at 200 Hz (two samples per 100 Hz sample of the vehicle).
  int intruded = 0;
  pfs::StampNs last_stamp = 0;
  play(sim, peer, 3.0, std::nullopt, [&](pfs::StampNs stamp) {
    peer.intrude(stamp, 40'000'000);
    peer.intrude(stamp, 45'000'000);
    intruded += 2;
    last_stamp = stamp;
  });
  const auto playing = peer.status();  // at most one Status period old: inputs are fresh
  ASSERT_TRUE(playing.has_value());
  EXPECT_EQ(playing->state(), 1) << "ok: the vehicle's ego-motion is used and not stale";
  std::this_thread::sleep_for(500ms);  // two Status periods: every sample counted
  const auto during = peer.status();
  ASSERT_TRUE(during.has_value());
  print(*during);
  const auto* ego = input(*during, topics::kEgoMotion);
  ASSERT_NE(ego, nullptr);
  // Best effort on loopback may lose a few; the owner's samples are all that was used.
  EXPECT_GT(rejected(*ego, "other_writer"), static_cast<std::uint64_t>(intruded) * 9 / 10);
  EXPECT_EQ(rejected(*ego, "stamp_backwards"), 0u);
  EXPECT_EQ(rejected(*ego, "stamp_jump"), 0u);
  EXPECT_EQ(ego->writer_changes(), 0u);
  EXPECT_GT(peer.maps(), 10);

  // The vehicle's writer goes silent: after ego_timeout_s (0.2 s) the other one owns the input.
  const std::uint64_t accepted_before = ego->accepted();
  for (int i = 0; i < 100; ++i) {
    last_stamp += 5'000'000;
    peer.intrude(last_stamp, 0);
    std::this_thread::sleep_for(5ms);
  }
  std::this_thread::sleep_for(500ms);
  const auto after = peer.status();
  ASSERT_TRUE(after.has_value());
  print(*after);
  const auto* ego_after = input(*after, topics::kEgoMotion);
  ASSERT_NE(ego_after, nullptr);
  EXPECT_EQ(ego_after->writer_changes(), 1u);
  EXPECT_GT(ego_after->accepted(), accepted_before + 30);  // the new owner's samples are used
}

TEST(InputTrust, AForgedSourceTimestampLeavesTheLatencySane) {
  init_profiles();
  pfs::sim::Scenario scenario = load_scenario(resolve_scenario("inner_city"));
  scenario.start_stamp_ns = now_wall_ns();
  pfs::sim::Simulator sim(scenario, pfs::sim::SimulatorOptions{});
  DaemonThread pfsd(write_config("forged_stamps", kDomainForgedStamps));
  Peer peer(kDomainForgedStamps);
  ASSERT_TRUE(peer.wait_matched());
  play(sim, peer, 2.0, eprosima::fastrtps::Time_t(1, 0));  // 1970-01-01T00:00:01
  std::this_thread::sleep_for(500ms);
  const auto st = peer.status();
  ASSERT_TRUE(st.has_value());
  print(*st);
  EXPECT_GT(peer.maps(), 5);
  EXPECT_LT(st->latency_ms_p99(), 1000.0f);
  EXPECT_GE(st->latency_ms_p50(), 0.0f);
  const auto* radar = input(*st, topics::kRadarScan);
  ASSERT_NE(radar, nullptr);
  EXPECT_GT(radar->source_clock_off(), 5u);
  EXPECT_EQ(radar->rejected().size(), 0u) << "the samples themselves were used";
}

TEST(InputTrust, BytesThatAreNotTheTypeAreCountedAndTheMapGoesOn) {
  init_profiles();
  pfs::sim::Scenario scenario = load_scenario(resolve_scenario("inner_city"));
  scenario.start_stamp_ns = now_wall_ns();
  pfs::sim::Simulator sim(scenario, pfs::sim::SimulatorOptions{});
  DaemonThread pfsd(write_config("junk_bytes", kDomainJunkBytes));
  Peer peer(kDomainJunkBytes);
  // The raw writers on a participant of their own: a participant keeps one type per topic.
  dds::Participant raw_participant(Peer::options(kDomainJunkBytes));
  dds::RawWriter radar_raw(raw_participant, *topics::find(topics::kRadarScan));
  dds::RawWriter ego_raw(raw_participant, *topics::find(topics::kEgoMotion));
  ASSERT_TRUE(peer.wait_matched());
  ASSERT_TRUE(radar_raw.wait_for_readers(1, 10s));
  ASSERT_TRUE(ego_raw.wait_for_readers(1, 10s));
  std::mt19937 rng(18);
  int junk_sent = 0;
  play(sim, peer, 2.5, std::nullopt, [&](pfs::StampNs) {
    // After each ego-motion sample (100 Hz), one sample of random bytes under a valid CDR
    // encapsulation on each topic: a string length or sequence length beyond the data.
    for (dds::RawWriter* w : {&radar_raw, &ego_raw}) {
      dds::RawSample junk;
      junk.bytes.resize(8 + rng() % 40);
      for (auto& b : junk.bytes) b = static_cast<std::uint8_t>(rng() | 0x80);
      junk.bytes[0] = 0;
      junk.bytes[1] = 1;
      junk.bytes[2] = 0;
      junk.bytes[3] = 0;
      if (w->write(junk)) ++junk_sent;
    }
  });
  const auto playing = peer.status();  // at most one Status period old: inputs are fresh
  ASSERT_TRUE(playing.has_value());
  EXPECT_EQ(playing->state(), 1) << "ok: the vehicle's own inputs are fresh";
  std::this_thread::sleep_for(500ms);  // two Status periods: every sample counted
  const auto st = peer.status();
  ASSERT_TRUE(st.has_value());
  print(*st);
  EXPECT_GT(junk_sent, 300);
  EXPECT_GT(peer.maps(), 20) << "the map went on";
  const auto* radar = input(*st, topics::kRadarScan);
  const auto* ego = input(*st, topics::kEgoMotion);
  ASSERT_NE(radar, nullptr);
  ASSERT_NE(ego, nullptr);
  // Best effort on loopback may lose a few; most of the junk was seen and counted.
  EXPECT_GT(rejected(*radar, "undecodable") + rejected(*ego, "undecodable"),
            static_cast<std::uint64_t>(junk_sent) * 8 / 10);
  EXPECT_GT(rejected(*radar, "undecodable"), 0u);
  EXPECT_GT(rejected(*ego, "undecodable"), 0u);
  EXPECT_GT(radar->accepted(), 20u) << "the vehicle's own scans were used";
}

}  // namespace
}  // namespace pfsd
