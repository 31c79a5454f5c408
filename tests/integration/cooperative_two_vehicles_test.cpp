// Two pfsd over DDS on the left-turn crossroads with a second car from the right (issue #20,
// "done when"): `pfs sim left_turn_v2v --vehicle all` publishes each vehicle's sensors and global
// pose on its own domain; pfsd A (the ego, cooperative.enabled) and pfsd B exchange V2V samples
// of format 5 on a shared V2V domain. A must place B's maps (rt/pfs/v2v/received) and publish a
// cooperative map (rt/pfs/map/cooperative) that covers more than its ego map (B sees the
// crossroads and the south road before A does), and the ego map must stay A's own.
// What the maps are worth against the truth is measured offline on the same scene by
// `pfs eval-coop` (the same pipeline, codec, placement and fusion code): docs/v2v.md.
//
// Domain ids of this file: 228 (vehicle A), 229 (vehicle B), 230 (V2V).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include "pfs/metrics.hpp"
#include "pfs_msgs/msg/PfsMapPubSubTypes.h"
#include "pfs_msgs/msg/ReceivedPfsMapPubSubTypes.h"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/dds.hpp"
#include "pfsd/dds/topics.hpp"
#include "support/child_process.hpp"
#include "support/daemon_thread.hpp"
#include "support/dds_peer.hpp"

namespace pfsd {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

constexpr int kDomainA = 228;
constexpr int kDomainB = 229;
constexpr int kV2vDomain = 230;

fs::path write_config(const std::string& name, int domain, int vehicle_id, bool cooperative) {
  const fs::path path = fs::temp_directory_path() / ("pfsd_coop_" + name + ".yaml");
  std::ofstream(path) << "service:\n  domain_id: " << domain
                      << "\n  transport: loopback\n  vehicle_id: " << vehicle_id
                      << "\n  status_period_s: 0.5\n"
                      << "  qos_file: " << PFS_SOURCE_DIR << "/config/qos/pfsd_qos.xml\n"
                      << "pipeline:\n  check_future_stamps: false\n  cycle_budget_ms: 1000\n"
                      << "v2v:\n  domain_id: " << kV2vDomain << "\n  subscribe: true\n"
                      // Under the sanitizers pfs sim publishing two vehicles falls behind real
                      // time, so its stamps age on the wall clock by seconds: the test is about
                      // the plumbing, not the ages (the defaults refuse maps older than 1 s).
                      << "  receive:\n    max_age_s: 60\n"
                      << "shared_frame:\n  enabled: true\n  latitude_deg: 48.3985\n  longitude_deg: 9.9915\n"
                      << "  altitude_m: 480\n"
                      << "cooperative:\n  enabled: " << (cooperative ? "true" : "false")
                      << "\n  max_age_s: 60\n  age_time_constant_s: 3600\n";
  return path;
}

// Free area of a map (map frame), m^2, on a 160 m x 160 m raster at 0.25 m around its origin.
double free_area_m2(const pfs_msgs::msg::PfsMap& msg) {
  pfs::PfsMap map;
  if (from_msg(msg, map)) return -1.0;
  map.map_pose_in_world = pfs::Pose2{};
  static const float kUnknown = 0.5f;
  const pfs::GridView view{&kUnknown, 640, 640, 640, 0.25, pfs::Vec2(-80.0, -80.0)};
  cv::Mat raster;
  pfs::rasterize_pfs_free(map, view, raster);
  return static_cast<double>(cv::countNonZero(raster)) * 0.25 * 0.25;
}

std::int64_t stamp_of(const pfs_msgs::msg::PfsMap& m) {
  return static_cast<std::int64_t>(m.header().stamp().sec()) * 1'000'000'000 +
         m.header().stamp().nanosec();
}

TEST(CooperativeTwoVehicles, TheEgoPlacesTheOtherCarsMapsAndItsCooperativeMapCoversMore) {
  pfs_test::load_shipped_profiles();
  const fs::path config_a = write_config("a", kDomainA, 1, true);
  const fs::path config_b = write_config("b", kDomainB, 2, false);

  std::mutex mutex;
  std::map<std::int64_t, double> ego_area, coop_area;
  int received = 0;
  double worst_sigma = 0.0;
  dds::Participant listener(pfs_test::loopback_participant(kDomainA, "coop.listener"));
  dds::Reader<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType> ego_maps(
      listener, topics::kPfsMap, profiles::kMapReader,
      [&](const pfs_msgs::msg::PfsMap& m, const dds::fdds::SampleInfo&) {
        const double a = free_area_m2(m);
        std::lock_guard<std::mutex> lock(mutex);
        ego_area[stamp_of(m)] = a;
      });
  dds::Reader<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType> coop_maps(
      listener, topics::kPfsMapCooperative, profiles::kMapReader,
      [&](const pfs_msgs::msg::PfsMap& m, const dds::fdds::SampleInfo&) {
        const double a = free_area_m2(m);
        std::lock_guard<std::mutex> lock(mutex);
        coop_area[stamp_of(m)] = a;
      });
  dds::Reader<pfs_msgs::msg::ReceivedPfsMap, pfs_msgs::msg::ReceivedPfsMapPubSubType> placed(
      listener, topics::kV2vReceived, profiles::kMapReader,
      [&](const pfs_msgs::msg::ReceivedPfsMap& m, const dds::fdds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        if (m.vehicle_id() == 2) ++received;
        worst_sigma = std::max(worst_sigma, static_cast<double>(m.placement_sigma_m()));
      });

  {
    pfs_test::DaemonThread a(config_a.string());
    pfs_test::DaemonThread b(config_b.string());
    std::this_thread::sleep_for(1s);  // both daemons' readers up before the first sample
    pfs_test::Proc sim({std::string(PFS_BINARY_DIR) + "/service/pfs", "sim", "left_turn_v2v",
                        "--vehicle", "all", "--domain", std::to_string(kDomainA), "--transport",
                        "loopback", "--duration", "17"},
                       fs::temp_directory_path() / "pfsd_coop_sim.log");
    ASSERT_TRUE(sim.started());
    int status = -1;
    ASSERT_TRUE(sim.exited_within(90'000, status)) << "pfs sim did not finish";
    EXPECT_EQ(status, 0);
    std::this_thread::sleep_for(1s);
    a.stop();
    b.stop();
  }
  std::lock_guard<std::mutex> lock(mutex);
  ASSERT_GT(ego_area.size(), 20u);
  ASSERT_GT(coop_area.size(), 20u);
  EXPECT_GT(received, 20) << "placed maps of vehicle 2 on rt/pfs/v2v/received";
  EXPECT_LT(worst_sigma, 5.0);
  double best_gain = -1e9, sum_gain = 0.0;
  int paired = 0;
  for (const auto& [stamp, coop] : coop_area) {
    const auto it = ego_area.find(stamp);
    if (it == ego_area.end()) continue;
    ++paired;
    best_gain = std::max(best_gain, coop - it->second);
    sum_gain += coop - it->second;
  }
  std::printf("[ coop dds ] %zu ego maps, %zu cooperative maps (%d paired), %d placed maps of B; "
              "cooperative minus ego area: best %.0f m2, mean %.0f m2\n",
              ego_area.size(), coop_area.size(), paired, received, best_gain,
              paired > 0 ? sum_gain / paired : 0.0);
  ASSERT_GT(paired, 20);
  EXPECT_GT(best_gain, 150.0);
}

}  // namespace
}  // namespace pfsd
