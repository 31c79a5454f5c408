// How many vehicles pfsd hears on the V2V network. The V2V topic is keyed by vehicle id, so its
// reader keeps one DDS instance per vehicle; with Fast DDS's default resource limits it kept
// 10, and an instance whose writer lives is never freed: ten ids (forged ones, or just the
// first ten vehicles in range) locked every other vehicle out. pfsd (the Daemon, on its own
// thread) subscribes on the V2V domain while 20 vehicles publish. DDS domains 210-213 belong to
// this file.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <thread>
#include <vector>

#include "../unit/v2v_test_maps.hpp"
#include "pfs/v2v_codec.hpp"
#include "pfs_msgs/msg/PfsMapV2VPubSubTypes.h"
#include "pfsd/daemon/daemon.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/dds.hpp"
#include "pfsd/dds/msg_bounds.hpp"
#include "pfsd/dds/topics.hpp"
#include "support/daemon_thread.hpp"

namespace pfsd {
namespace {

using namespace std::chrono_literals;
using V2vWriter = dds::Writer<pfs_msgs::msg::PfsMapV2V, pfs_msgs::msg::PfsMapV2VPubSubType>;

// Each test its own pair of domains (ctest runs them in parallel): in-vehicle, V2V.
struct Domains {
  int vehicle;
  int v2v;
};
constexpr Domains kAllHeard{210, 211};
constexpr Domains kLimit{212, 213};

std::string write_config(const Domains& d, const std::string& extra) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("pfsd_v2v_capacity_" + std::to_string(d.v2v) + ".yaml");
  std::ofstream(path) << "service:\n  domain_id: " << d.vehicle
                      << "\n  transport: loopback\n  vehicle_id: 5\n"
                      << "  qos_file: " << PFS_SOURCE_DIR << "/config/qos/pfsd_qos.xml\n"
                      << "v2v:\n  domain_id: " << d.v2v << "\n  subscribe: true\n"
                      << extra;
  return path.string();
}

using pfs_test::DaemonThread;

/// `vehicles` other vehicles on one V2V participant, a writer each (one instance each, as real
/// vehicles have), publishing a valid encoded map under their own id.
class Fleet {
 public:
  Fleet(const Domains& d, int vehicles) : participant_(options(d.v2v)) {
    std::mt19937_64 rng(3);
    const pfs::PfsMap map = pfs::v2v_test::road_map(rng, pfs::v2v_test::Spacing::kCurvature, 0.02);
    pfs::V2vEncodeOptions eo;
    eo.max_bytes = bounds::kV2vPayloadBytes;
    for (int v = 0; v < vehicles; ++v) {
      const auto id = static_cast<std::uint32_t>(100 + v);
      std::vector<std::uint8_t> bytes;
      pfs::encode_v2v(map, id, eo, bytes);
      msgs_.emplace_back();
      to_msg(id, bytes, msgs_.back());
      writers_.push_back(std::make_unique<V2vWriter>(
          participant_, topics::kPfsV2v, profiles::kV2vWriter, dds::WriterTweaks{true, false}));
    }
  }
  bool wait_matched() const {
    for (const auto& w : writers_) {
      if (!w->wait_for_readers(1, 10s)) return false;
    }
    return true;
  }
  /// One sample from every vehicle.
  void publish_round() {
    for (std::size_t v = 0; v < writers_.size(); ++v) writers_[v]->write(msgs_[v]);
  }

 private:
  static dds::ParticipantOptions options(int domain) {
    dds::ParticipantOptions o;
    o.domain_id = domain;
    o.name = "fleet";
    o.profile = profiles::kV2vParticipant;
    o.transport = dds::Transport::kLoopbackOnly;
    o.max_message_size = 1400;
    return o;
  }
  dds::Participant participant_;
  std::vector<pfs_msgs::msg::PfsMapV2V> msgs_;
  std::vector<std::unique_ptr<V2vWriter>> writers_;
};

class V2vCapacity : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dds::disable_intraprocess_delivery();
    dds::load_profiles(PFS_SOURCE_DIR "/config/qos/pfsd_qos.xml");
  }
};

// 20 vehicles, 10 rounds of one sample each, 100 ms apart (pfsd takes every sample at once, so
// the reader's history never holds more than one per vehicle). A reader limited to 10
// instances can deliver at most 10 samples a round, however many arrive.
TEST_F(V2vCapacity, TwentyVehiclesAreAllHeard) {
  constexpr int kVehicles = 20;
  constexpr int kRounds = 10;
  DaemonThread pfsd(write_config(kAllHeard, ""));
  Fleet fleet(kAllHeard, kVehicles);
  ASSERT_TRUE(fleet.wait_matched());
  std::this_thread::sleep_for(200ms);  // the reader's side of discovery too
  for (int r = 0; r < kRounds; ++r) {
    fleet.publish_round();
    std::this_thread::sleep_for(100ms);
  }
  const auto deadline = std::chrono::steady_clock::now() + 3s;
  while (pfsd.stats().v2v_received.load() < kVehicles * kRounds &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(20ms);
  }
  const std::uint64_t received = pfsd.stats().v2v_received.load();
  // Best effort on loopback loses a sample now and then; 10 vehicles' worth is the old limit.
  EXPECT_GE(received, static_cast<std::uint64_t>(kVehicles * kRounds * 9 / 10))
      << "received " << received << " of " << kVehicles * kRounds
      << " samples: more vehicles than the V2V reader keeps apart";
  EXPECT_EQ(pfsd.stats().v2v_rejected.load(), 0u);
}

// The limit is the configuration's: with v2v.max_vehicles 8, the ninth vehicle on is not heard
// (so the setting is what reaches the reader's QoS).
TEST_F(V2vCapacity, MaxVehiclesIsTheReadersInstanceLimit) {
  constexpr int kVehicles = 12;
  constexpr int kRounds = 5;
  DaemonThread pfsd(write_config(kLimit, "  max_vehicles: 8\n"));
  Fleet fleet(kLimit, kVehicles);
  ASSERT_TRUE(fleet.wait_matched());
  std::this_thread::sleep_for(200ms);
  for (int r = 0; r < kRounds; ++r) {
    fleet.publish_round();
    std::this_thread::sleep_for(100ms);
  }
  std::this_thread::sleep_for(300ms);
  const std::uint64_t received = pfsd.stats().v2v_received.load();
  EXPECT_LE(received, static_cast<std::uint64_t>(8 * kRounds));
  EXPECT_GE(received, static_cast<std::uint64_t>(8 * kRounds * 8 / 10));
}

TEST(ReaderTweaks, MaxInstancesSetsAllThreeLimitsConsistently) {
  dds::fdds::DataReaderQos qos;
  qos.history().kind = dds::fdds::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = 2;
  const dds::fdds::DataReaderQos q = dds::apply_reader_tweaks(qos, dds::ReaderTweaks{64});
  EXPECT_EQ(q.resource_limits().max_instances, 64);
  EXPECT_EQ(q.resource_limits().max_samples_per_instance, 2);
  EXPECT_EQ(q.resource_limits().max_samples, 128);
  EXPECT_LE(q.resource_limits().allocated_samples, q.resource_limits().max_samples);
  // 0: the profile's limits stay.
  const dds::fdds::DataReaderQos same = dds::apply_reader_tweaks(qos, {});
  EXPECT_EQ(same.resource_limits().max_instances, qos.resource_limits().max_instances);
}

}  // namespace
}  // namespace pfsd
