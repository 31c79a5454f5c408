// The radio side in a process of its own (issue #18, item 2): pfsd with v2v.radio: separate maps
// the inner-city scene over DDS while its radio process pfsd-radio sends its V2V samples to a
// fleet listener on the V2V domain. The radio process is stopped (SIGSTOP, a hang), continued,
// killed (SIGKILL, a crash) and started again: the maps must keep flowing throughout, pfsd's
// Status must say the radio is down within its timeout and up again when it returns, and the
// V2V samples must come again.
//
// Domain ids of this file: 184 (vehicle), 185 (V2V).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <thread>

#include "pfs/sim/simulator.hpp"
#include "pfs_msgs/msg/DisparityImagePubSubTypes.h"
#include "pfs_msgs/msg/EgoMotionPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapPubSubTypes.h"
#include "pfs_msgs/msg/RadarScanPubSubTypes.h"
#include "pfs_msgs/msg/StatusPubSubTypes.h"
#include "pfsd/daemon/v2v_receiver.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/dds.hpp"
#include "pfsd/dds/raw_io.hpp"
#include "pfsd/dds/topic_table.hpp"
#include "pfsd/dds/topics.hpp"
#include "pfsd/formats/scenario_loader.hpp"
#include "support/child_process.hpp"
#include "support/daemon_thread.hpp"
#include "support/dds_peer.hpp"

namespace pfsd {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

constexpr int kVehicleDomain = 184;
constexpr int kV2vDomain = 185;
constexpr std::uint32_t kVehicleId = 5;

std::int64_t now_wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

fs::path write_config() {
  const fs::path path = fs::temp_directory_path() / "pfsd_v2v_radio_184.yaml";
  std::ofstream(path) << "service:\n  domain_id: " << kVehicleDomain
                      << "\n  transport: loopback\n  vehicle_id: " << kVehicleId
                      << "\n  status_period_s: 0.2\n"
                      << "  qos_file: " << PFS_SOURCE_DIR << "/config/qos/pfsd_qos.xml\n"
                      << "pipeline:\n  check_future_stamps: false\n  cycle_budget_ms: 1000\n"
                      << "v2v:\n  domain_id: " << kV2vDomain
                      << "\n  radio: separate\n  subscribe: true\n";
  return path;
}

/// The vehicle's sensors and a Status and map listener (vehicle domain), and a fleet listener of
/// V2V samples (V2V domain).
class Peer {
 public:
  Peer()
      : vehicle_(pfs_test::loopback_participant(kVehicleDomain, "radio.peer")),
        radar_(vehicle_, topics::kRadarScan, profiles::kSensorRadarWriter),
        disparity_(vehicle_, topics::kDisparity, profiles::kSensorDisparityWriter),
        ego_(vehicle_, topics::kEgoMotion, profiles::kEgoMotionWriter),
        maps_(vehicle_, topics::kPfsMap, profiles::kMapReader,
              [this](const pfs_msgs::msg::PfsMap&, const dds::fdds::SampleInfo&) { ++map_count_; }),
        status_(vehicle_, topics::kStatus, profiles::kStatusReader,
                [this](const pfs_msgs::msg::Status& s, const dds::fdds::SampleInfo&) {
                  std::lock_guard<std::mutex> lock(mutex_);
                  last_status_ = s;
                }),
        fleet_(fleet_options()),
        v2v_(fleet_, *topics::find(topics::kPfsV2v),
             [this](const dds::RawSample& s, const dds::fdds::SampleInfo&) {
               pfs_msgs::msg::PfsMapV2V msg;
               if (read_v2v_sample(s.bytes, msg) && msg.vehicle_id() == kVehicleId) ++v2v_count_;
             },
             v2v_options()) {}

  static dds::ParticipantOptions fleet_options() {
    dds::ParticipantOptions o = pfs_test::loopback_participant(kV2vDomain, "radio.fleet");
    o.profile = profiles::kV2vParticipant;
    o.max_message_size = 1400;
    return o;
  }
  static dds::RawOptions v2v_options() {
    dds::RawOptions o;
    o.profile = profiles::kV2vReader;
    o.max_bytes = 4096;
    return o;
  }

  void publish(const pfs::sim::Simulator& sim, const pfs::sim::SimEvent& e) {
    switch (e.kind) {
      case pfs::sim::SimEventKind::kEgoMotion:
        to_msg(*e.ego_motion, "base_link", ego_msg_);
        ego_.write(ego_msg_);
        break;
      case pfs::sim::SimEventKind::kRadarScan:
        to_msg(*e.radar_scan, sim.scenario().radars[e.sensor_index].name, radar_msg_);
        radar_.write(radar_msg_);
        break;
      case pfs::sim::SimEventKind::kDisparityImage:
        to_msg(*e.disparity, "stereo", disparity_msg_);
        disparity_.write(disparity_msg_);
        break;
      case pfs::sim::SimEventKind::kGlobalPose:  // this test's scene has no GNSS
        break;
    }
  }

  int maps() const { return map_count_.load(); }
  int v2v_samples() const { return v2v_count_.load(); }
  int radio_state() {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_status_ ? last_status_->radio_state() : -1;
  }
  std::string summary() {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_status_ ? last_status_->summary().to_string() : "";
  }
  bool wait_matched() {
    return radar_.wait_for_readers(1, 10s) && ego_.wait_for_readers(1, 10s) &&
           maps_.wait_for_writers(1, 10s) && status_.wait_for_writers(1, 10s);
  }

 private:
  // The state the readers' callbacks touch comes first: a reader may call back (pfsd's
  // transient-local Status) before the members declared after it exist.
  std::atomic<int> map_count_{0};
  std::atomic<int> v2v_count_{0};
  std::mutex mutex_;
  std::optional<pfs_msgs::msg::Status> last_status_;
  pfs_msgs::msg::RadarScan radar_msg_;
  pfs_msgs::msg::DisparityImage disparity_msg_;
  pfs_msgs::msg::EgoMotion ego_msg_;
  dds::Participant vehicle_;
  dds::Writer<pfs_msgs::msg::RadarScan, pfs_msgs::msg::RadarScanPubSubType> radar_;
  dds::Writer<pfs_msgs::msg::DisparityImage, pfs_msgs::msg::DisparityImagePubSubType> disparity_;
  dds::Writer<pfs_msgs::msg::EgoMotion, pfs_msgs::msg::EgoMotionPubSubType> ego_;
  dds::Reader<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType> maps_;
  dds::Reader<pfs_msgs::msg::Status, pfs_msgs::msg::StatusPubSubType> status_;
  dds::Participant fleet_;
  dds::RawReader v2v_;
};

/// Plays the scene in real time on a thread of its own until stopped.
class Player {
 public:
  explicit Player(Peer& peer) : peer_(peer), thread_([this] { play(); }) {}
  ~Player() {
    stop_.store(true);
    thread_.join();
  }

 private:
  void play() {
    pfs::sim::Scenario scenario = load_scenario(resolve_scenario("inner_city"));
    scenario.start_stamp_ns = now_wall_ns();
    scenario.duration_s = 120.0;
    pfs::sim::Simulator sim(scenario, pfs::sim::SimulatorOptions{});
    pfs::sim::SimEvent e;
    const auto start = Clock::now();
    while (!stop_.load() && sim.next(e)) {
      std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>(sim.time_s())));
      peer_.publish(sim, e);
    }
  }
  Peer& peer_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

template <class Predicate>
bool eventually(Predicate p, std::chrono::milliseconds timeout) {
  return dds::wait_until(p, timeout);
}

TEST(V2vRadio, TheMapsFlowWhileTheRadioProcessHangsDiesAndComesBack) {
  pfs_test::load_shipped_profiles();
  dds::disable_intraprocess_delivery();
  const fs::path config = write_config();
  const std::string radio_bin = std::string(PFS_BINARY_DIR) + "/service/pfsd-radio";
  const fs::path log = fs::temp_directory_path() / "pfsd_v2v_radio_184.log";
  auto radio = std::make_unique<pfs_test::Proc>(std::vector<std::string>{radio_bin, "-c", config},
                                                log);
  ASSERT_TRUE(radio->started());
  pfs_test::DaemonThread pfsd(config.string());
  Peer peer;
  ASSERT_TRUE(peer.wait_matched());
  Player player(peer);

  // Up: pfsd's samples reach the fleet through the radio process.
  ASSERT_TRUE(eventually([&] { return peer.v2v_samples() >= 10 && peer.radio_state() == 1; }, 15s))
      << "V2V samples " << peer.v2v_samples() << ", radio_state " << peer.radio_state() << ", "
      << peer.summary();

  const auto maps_go_on = [&](const char* when) {
    const int before = peer.maps();
    std::this_thread::sleep_for(1s);
    EXPECT_GT(peer.maps(), before + 10) << when << ": the maps go on";
  };

  // A hang: down within its timeout (3 status periods of 0.2 s, at least 0.5 s), maps flow.
  radio->signal(SIGSTOP);
  EXPECT_TRUE(eventually([&] { return peer.radio_state() == 2; }, 3s)) << peer.summary();
  EXPECT_NE(peer.summary().find("[radio down]"), std::string::npos) << peer.summary();
  maps_go_on("radio stopped");
  const int v2v_while_stopped = peer.v2v_samples();
  std::this_thread::sleep_for(500ms);
  EXPECT_LE(peer.v2v_samples(), v2v_while_stopped + 1) << "no radio, no V2V samples";

  // The hang ends: up again, samples again.
  radio->signal(SIGCONT);
  EXPECT_TRUE(eventually([&] { return peer.radio_state() == 1; }, 3s)) << peer.summary();
  const int v2v_continued = peer.v2v_samples();
  EXPECT_TRUE(eventually([&] { return peer.v2v_samples() >= v2v_continued + 5; }, 5s));

  // A crash: down, maps flow.
  radio->signal(SIGKILL);
  radio->wait();
  EXPECT_TRUE(eventually([&] { return peer.radio_state() == 2; }, 3s)) << peer.summary();
  maps_go_on("radio killed");

  // A new radio process (systemd's Restart=always): up, samples again.
  radio = std::make_unique<pfs_test::Proc>(std::vector<std::string>{radio_bin, "-c", config}, log);
  EXPECT_TRUE(eventually([&] { return peer.radio_state() == 1; }, 15s)) << peer.summary();
  const int v2v_restarted = peer.v2v_samples();
  EXPECT_TRUE(eventually([&] { return peer.v2v_samples() >= v2v_restarted + 5; }, 10s));
  maps_go_on("radio restarted");

  // SIGTERM: the radio process stops cleanly.
  radio->signal(SIGTERM);
  int status = -1;
  EXPECT_TRUE(radio->exited_within(3000, status));
  EXPECT_EQ(status, 0);
}

TEST(V2vRadio, TheRadioProcessRefusesAConfigurationWithoutASeparateRadio) {
  const fs::path config = fs::temp_directory_path() / "pfsd_v2v_radio_in_process.yaml";
  std::ofstream(config) << "service:\n  domain_id: " << kVehicleDomain
                        << "\n  qos_file: " << PFS_SOURCE_DIR << "/config/qos/pfsd_qos.xml\n"
                        << "v2v:\n  radio: in_process\n";
  const fs::path log = fs::temp_directory_path() / "pfsd_v2v_radio_in_process.log";
  pfs_test::Proc radio({std::string(PFS_BINARY_DIR) + "/service/pfsd-radio", "-c", config}, log);
  EXPECT_EQ(radio.wait(), 2);
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("v2v.radio"), std::string::npos) << text;
}

}  // namespace
}  // namespace pfsd
