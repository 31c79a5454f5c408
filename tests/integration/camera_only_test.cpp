// A camera-only vehicle over DDS on loopback (issue #24): pfsd configured without a required
// radar (pipeline.radar_required false) gets ego-motion and disparity images only, makes its
// maps from the images and says "ok"; the same feed with the radar required (the default) is
// "degraded" with the radar stale, and a camera arriving at a third of its expected rate is
// "degraded" with the stereo input rate_low.
//
// Domain ids of this file: 203.
#include <gtest/gtest.h>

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
#include "pfs_msgs/msg/StatusPubSubTypes.h"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/dds.hpp"
#include "pfsd/dds/topics.hpp"
#include "pfsd/formats/scenario_loader.hpp"
#include "support/daemon_thread.hpp"

namespace pfsd {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
constexpr int kDomain = 203;

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string write_config(const std::string& name, const std::string& pipeline_extra) {
  const auto path = std::filesystem::temp_directory_path() / ("pfsd_camera_only_" + name + ".yaml");
  std::ofstream(path) << "service:\n  domain_id: " << kDomain
                      << "\n  transport: loopback\n  status_period_s: 0.2\n"
                      << "  qos_file: " << PFS_SOURCE_DIR << "/config/qos/pfsd_qos.xml\n"
                      << "v2v:\n  enabled: false\n"
                      << "pipeline:\n  check_future_stamps: false\n  cycle_budget_ms: 1000\n"
                      << "  stereo_required: true\n  stereo_expected_rate_hz: 20\n"
                      << "  rate_window_s: 1\n"
                      // Low below 12 Hz: a loaded test machine publishes the full feed late
                      // now and then, while a third of it (6.7 Hz) is well below.
                      << "  min_rate_fraction: 0.6\n"
                      << pipeline_extra;
  return path.string();
}

/// The camera's side: ego-motion and disparity writers, map and Status readers.
class Camera {
 public:
  Camera()
      : participant_(options()),
        disparity_(participant_, topics::kDisparity, profiles::kSensorDisparityWriter),
        ego_(participant_, topics::kEgoMotion, profiles::kEgoMotionWriter),
        maps_(participant_, topics::kPfsMap, profiles::kMapReader,
              [this](const pfs_msgs::msg::PfsMap&, const dds::fdds::SampleInfo&) {
                std::lock_guard<std::mutex> lock(mutex_);
                ++map_count_;
              }),
        status_(participant_, topics::kStatus, profiles::kStatusReader,
                [this](const pfs_msgs::msg::Status& s, const dds::fdds::SampleInfo&) {
                  std::lock_guard<std::mutex> lock(mutex_);
                  last_status_ = s;
                }) {}

  static dds::ParticipantOptions options() {
    dds::ParticipantOptions o;
    o.domain_id = kDomain;
    o.name = "camera_only.peer";
    o.transport = dds::Transport::kLoopbackOnly;
    return o;
  }
  bool wait_matched() {
    return disparity_.wait_for_readers(1, 10s) && ego_.wait_for_readers(1, 10s) &&
           status_.wait_for_writers(1, 10s);
  }

  /// Plays the scene's ego-motion and images (its radar scans are left out) in real time for
  /// `duration_s`, publishing one image in `image_every`. Returns the images published.
  int play(pfs::sim::Simulator& sim, double duration_s, int image_every) {
    pfs::sim::SimEvent e;
    const auto start = Clock::now();
    int images = 0, seen = 0;
    while (sim.next(e) && sim.time_s() <= duration_s) {
      std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>(sim.time_s())));
      if (e.kind == pfs::sim::SimEventKind::kEgoMotion) {
        to_msg(*e.ego_motion, "base_link", ego_msg_);
        ego_.write(ego_msg_);
      } else if (e.kind == pfs::sim::SimEventKind::kDisparityImage &&
                 seen++ % image_every == 0) {
        to_msg(*e.disparity, "stereo", disparity_msg_);
        disparity_.write(disparity_msg_);
        ++images;
      }
    }
    return images;
  }

  int maps() {
    std::lock_guard<std::mutex> lock(mutex_);
    return map_count_;
  }
  std::optional<pfs_msgs::msg::Status> status() {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_status_;
  }

 private:
  dds::Participant participant_;
  dds::Writer<pfs_msgs::msg::DisparityImage, pfs_msgs::msg::DisparityImagePubSubType> disparity_;
  dds::Writer<pfs_msgs::msg::EgoMotion, pfs_msgs::msg::EgoMotionPubSubType> ego_;
  std::mutex mutex_;
  int map_count_ = 0;
  std::optional<pfs_msgs::msg::Status> last_status_;
  pfs_msgs::msg::DisparityImage disparity_msg_;
  pfs_msgs::msg::EgoMotion ego_msg_;
  dds::Reader<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType> maps_;
  dds::Reader<pfs_msgs::msg::Status, pfs_msgs::msg::StatusPubSubType> status_;
};

struct Outcome {
  int images = 0;
  int maps = 0;
  pfs_msgs::msg::Status status;
};

Outcome run(const std::string& name, const std::string& pipeline_extra, int image_every) {
  static const bool loaded = [] {
    dds::load_profiles(PFS_SOURCE_DIR "/config/qos/pfsd_qos.xml");
    return true;
  }();
  (void)loaded;
  pfs::sim::Scenario scenario = load_scenario(resolve_scenario("inner_city_stereo"));
  scenario.start_stamp_ns = wall_ns();
  pfs::sim::Simulator sim(scenario, pfs::sim::SimulatorOptions{});
  pfs_test::DaemonThread pfsd(write_config(name, pipeline_extra));
  Camera camera;
  EXPECT_TRUE(camera.wait_matched());
  Outcome o;
  o.images = camera.play(sim, 4.0, image_every);
  // The Status of the camera still running (a rate window that reaches past the end of the
  // feed sees the camera stop).
  const auto st = camera.status();
  std::this_thread::sleep_for(500ms);  // the last images are mapped
  o.maps = camera.maps();
  EXPECT_TRUE(st.has_value()) << "no Status received";
  if (st) o.status = *st;
  std::printf("[ %-8s ] %d images, %d maps: %s\n", name.c_str(), o.images, o.maps,
              o.status.summary().c_str());
  return o;
}

const pfs_msgs::msg::InputStatus* input(const pfs_msgs::msg::Status& s, const char* topic) {
  for (const auto& in : s.inputs())
    if (in.topic() == topic) return &in;
  ADD_FAILURE() << "no input " << topic << " in Status";
  return nullptr;
}

TEST(CameraOnly, ImagesMakeTheMapsAndStatusIsOk) {
  const Outcome o = run("ok", "  radar_required: false\n", 1);
  ASSERT_GT(o.images, 40);  // 4 s at 20 Hz
  EXPECT_GE(o.maps, o.images * 7 / 10);
  EXPECT_EQ(o.status.state(), 1) << o.status.summary();
  if (const auto* radar = input(o.status, topics::kRadarScan)) {
    EXPECT_FALSE(radar->stale());
  }
  if (const auto* stereo = input(o.status, topics::kDisparity)) {
    EXPECT_FALSE(stereo->rate_low());
    EXPECT_FLOAT_EQ(stereo->expected_rate_hz(), 20.0f);
    EXPECT_GT(stereo->accepted(), static_cast<std::uint64_t>(o.images * 7 / 10));
  }
}

TEST(CameraOnly, WithTheRadarRequiredTheSameFeedIsDegraded) {
  const Outcome o = run("required", "", 1);
  EXPECT_GE(o.maps, o.images * 7 / 10);  // the images still make maps
  EXPECT_EQ(o.status.state(), 2) << o.status.summary();
  if (const auto* radar = input(o.status, topics::kRadarScan)) {
    EXPECT_TRUE(radar->stale());
  }
}

TEST(CameraOnly, ACameraLosingImagesIsDegradedNotSilentlyStale) {
  const Outcome o = run("lossy", "  radar_required: false\n", 3);  // a third of 20 Hz arrives
  EXPECT_EQ(o.status.state(), 2) << o.status.summary();
  if (const auto* stereo = input(o.status, topics::kDisparity)) {
    EXPECT_FALSE(stereo->stale());
    EXPECT_TRUE(stereo->rate_low());
  }
  EXPECT_NE(o.status.summary().to_string().find("[stereo "), std::string::npos);
}

}  // namespace
}  // namespace pfsd
