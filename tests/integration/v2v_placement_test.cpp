// Another vehicle's map placed in pfsd's odometry frame, over DDS: pfsd (vehicle 5, shared frame
// configured) gets ego-motion and global poses from a peer on the in-vehicle domain, and V2V
// samples of vehicle 2 (format v5, with its map frame's pose in WGS84) on the V2V domain. On
// rt/pfs/v2v/received the map must come out keyed by vehicle 2, its map frame where the two
// vehicles' shared poses put it in our odometry frame (within the codec's quantisation), and
// Status must say the shared frame is ok; a sample without a shared frame is counted under
// no_shared_frame. DDS domains 186 (vehicle) and 187 (V2V) belong to this file.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <thread>

#include "geometry_msgs/msg/PoseWithCovarianceStampedPubSubTypes.h"
#include "pfs/geo.hpp"
#include "pfs/v2v_codec.hpp"
#include "pfs_msgs/msg/EgoMotionPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapV2VPubSubTypes.h"
#include "pfs_msgs/msg/ReceivedPfsMapPubSubTypes.h"
#include "pfs_msgs/msg/StatusPubSubTypes.h"
#include "pfsd/daemon/inputs.hpp"
#include "pfsd/dds/cdr.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/dds.hpp"
#include "pfsd/dds/msg_bounds.hpp"
#include "pfsd/dds/raw_io.hpp"
#include "pfsd/dds/topic_table.hpp"
#include "pfsd/dds/topics.hpp"
#include "support/daemon_thread.hpp"
#include "support/dds_peer.hpp"

namespace pfsd {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

constexpr int kVehicleDomain = 186;
constexpr int kV2vDomain = 187;
constexpr std::uint32_t kOwnId = 5;
constexpr std::uint32_t kSenderId = 2;
const pfs::geo::Wgs84 kOrigin{48.1351, 11.5820, 520.0};
/// Our T_shared_odom (what the global poses say) and the sender's map frame in the shared frame.
const pfs::Pose2 kEgoSharedFromOdom{-120.0, 35.0, 0.6};
const pfs::Pose2 kSenderMapInShared{-60.0, 75.0, 2.5};

fs::path write_config() {
  const fs::path path = fs::temp_directory_path() / "pfsd_v2v_placement_186.yaml";
  std::ofstream(path) << "service:\n  domain_id: " << kVehicleDomain
                      << "\n  transport: loopback\n  vehicle_id: " << kOwnId
                      << "\n  status_period_s: 0.2\n"
                      << "  qos_file: " << PFS_SOURCE_DIR << "/config/qos/pfsd_qos.xml\n"
                      << "v2v:\n  domain_id: " << kV2vDomain << "\n  subscribe: true\n"
                      << "shared_frame:\n  enabled: true\n  latitude_deg: " << kOrigin.latitude_deg
                      << "\n  longitude_deg: " << kOrigin.longitude_deg
                      << "\n  altitude_m: " << kOrigin.altitude_m << "\n";
  return path;
}

std::int64_t now_ns() { return wall_ns(); }

class Peer {
 public:
  Peer()
      : vehicle_(pfs_test::loopback_participant(kVehicleDomain, "placement.peer")),
        ego_(vehicle_, topics::kEgoMotion, profiles::kEgoMotionWriter),
        global_(vehicle_, topics::kGlobalPose, profiles::kGlobalPoseWriter),
        received_(vehicle_, topics::kV2vReceived, profiles::kV2vReceivedReader,
                  [this](const pfs_msgs::msg::ReceivedPfsMap& m, const dds::fdds::SampleInfo&) {
                    std::lock_guard<std::mutex> lock(mutex_);
                    last_received_ = m;
                  }),
        status_(vehicle_, topics::kStatus, profiles::kStatusReader,
                [this](const pfs_msgs::msg::Status& s, const dds::fdds::SampleInfo&) {
                  std::lock_guard<std::mutex> lock(mutex_);
                  last_status_ = s;
                }),
        fleet_(fleet_options()),
        v2v_(fleet_, *topics::find(topics::kPfsV2v), v2v_options()) {}

  static dds::ParticipantOptions fleet_options() {
    dds::ParticipantOptions o = pfs_test::loopback_participant(kV2vDomain, "placement.fleet");
    o.profile = profiles::kV2vParticipant;
    o.max_message_size = 1400;
    return o;
  }
  static dds::RawOptions v2v_options() {
    dds::RawOptions o;
    o.max_bytes = 4096;
    return o;
  }
  bool wait_matched() {
    return ego_.wait_for_readers(1, 10s) && global_.wait_for_readers(1, 10s) &&
           received_.wait_for_writers(1, 10s) && status_.wait_for_writers(1, 10s) &&
           dds::wait_until([&] { return v2v_.matched() >= 1; }, 10s);
  }

  /// Standing still at the odometry origin: ego-motion at 0 m/s, and the global pose of
  /// T_shared_odom (the vehicle frame is the odometry origin).
  void ego_and_global(std::int64_t stamp_ns, bool with_global) {
    pfs::EgoMotion e;
    e.stamp_ns = stamp_ns;
    to_msg(e, "base_link", ego_msg_);
    ego_.write(ego_msg_);
    if (!with_global) return;
    pfs::GlobalPose g;
    g.stamp_ns = stamp_ns;
    g.pose_in_shared = kEgoSharedFromOdom;
    g.var_x_m2 = g.var_y_m2 = 0.25;
    g.var_yaw_rad2 = 1e-4;
    to_msg(g, "enu", global_msg_);
    global_.write(global_msg_);
  }

  void send_v2v(const pfs::PfsMap& map, const pfs::V2vSharedPose& shared) {
    pfs::V2vEncodeOptions eo;
    eo.max_bytes = bounds::kV2vPayloadBytes;
    pfs::encode_v2v(map, kSenderId, shared, eo, payload_);
    to_msg(kSenderId, payload_, v2v_msg_);
    dds::serialize_reusing(v2v_msg_, sample_.bytes);
    v2v_.write(sample_);
  }

  std::optional<pfs_msgs::msg::ReceivedPfsMap> received() {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_received_;
  }
  std::optional<pfs_msgs::msg::Status> status() {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_status_;
  }

 private:
  // The state the readers' callbacks touch comes first (pfsd's transient-local samples may
  // arrive while the later members are still being made).
  std::mutex mutex_;
  std::optional<pfs_msgs::msg::ReceivedPfsMap> last_received_;
  std::optional<pfs_msgs::msg::Status> last_status_;
  pfs_msgs::msg::EgoMotion ego_msg_;
  geometry_msgs::msg::PoseWithCovarianceStamped global_msg_;
  pfs_msgs::msg::PfsMapV2V v2v_msg_;
  std::vector<std::uint8_t> payload_;
  dds::RawSample sample_;
  dds::Participant vehicle_;
  dds::Writer<pfs_msgs::msg::EgoMotion, pfs_msgs::msg::EgoMotionPubSubType> ego_;
  dds::Writer<geometry_msgs::msg::PoseWithCovarianceStamped,
              geometry_msgs::msg::PoseWithCovarianceStampedPubSubType>
      global_;
  dds::Reader<pfs_msgs::msg::ReceivedPfsMap, pfs_msgs::msg::ReceivedPfsMapPubSubType> received_;
  dds::Reader<pfs_msgs::msg::Status, pfs_msgs::msg::StatusPubSubType> status_;
  dds::Participant fleet_;
  dds::RawWriter v2v_;
};

pfs::PfsMap sender_map(std::int64_t stamp_ns) {
  pfs::PfsMap m;
  m.stamp_ns = stamp_ns;
  m.map_pose_in_world = {777.0, -55.0, 1.0};  // the sender's odometry: private to it
  for (int k = 0; k < 12; ++k) {
    const double a = 2.0 * M_PI * k / 12;
    m.control_points.emplace_back(15.0 + 12.0 * std::cos(a), 8.0 * std::sin(a));
    m.attributes.push_back(pfs::BoundaryAttribute::kObstacle);
  }
  return m;
}

TEST(V2vPlacement, AnotherVehiclesMapComesOutPlacedInOurOdometryFrame) {
  pfs_test::load_shipped_profiles();
  dds::disable_intraprocess_delivery();
  const fs::path config = write_config();
  pfs_test::DaemonThread pfsd(config.string());
  Peer peer;
  ASSERT_TRUE(peer.wait_matched());
  const pfs::geo::EnuFrame enu(kOrigin);
  const pfs::V2vSharedPose shared = pfs::shared_pose_of(enu, kSenderMapInShared, 0.4, 0.005);
  // 3 s at 50 Hz of ego-motion, global poses at 10 Hz, a V2V sample at 5 Hz; until placed.
  const auto deadline = std::chrono::steady_clock::now() + 8s;
  int tick = 0;
  bool sent_without_frame = false;
  while (std::chrono::steady_clock::now() < deadline) {
    const std::int64_t now = now_ns();
    peer.ego_and_global(now, tick % 5 == 0);
    if (tick % 10 == 5) peer.send_v2v(sender_map(now), shared);
    if (tick == 60 && !sent_without_frame) {
      peer.send_v2v(sender_map(now), pfs::V2vSharedPose{});  // no shared frame
      sent_without_frame = true;
    }
    ++tick;
    std::this_thread::sleep_for(20ms);
    const auto r = peer.received();
    const auto s = peer.status();
    if (r && tick > 80 && s && pfs_test::status_input(*s, topics::kV2vReceived) != nullptr &&
        pfs_test::rejected_count(*pfs_test::status_input(*s, topics::kV2vReceived),
                                 "no_shared_frame") >= 1)
      break;
  }
  const auto r = peer.received();
  ASSERT_TRUE(r) << "no map on rt/pfs/v2v/received";
  EXPECT_EQ(r->vehicle_id(), kSenderId);
  // Where the truth puts the sender's map frame in our odometry frame.
  const pfs::Pose2 truth = kEgoSharedFromOdom.inverse().compose(kSenderMapInShared);
  const auto& pose = r->pfs_map().map_pose_in_world();
  // 1e-7 degree is 1.1 cm; the fit of noise-free global poses adds nothing measurable.
  EXPECT_NEAR(pose.x(), truth.x_m, 0.03);
  EXPECT_NEAR(pose.y(), truth.y_m, 0.03);
  EXPECT_NEAR(pfs::Pose2::wrap_angle(pose.theta() - truth.yaw_rad), 0.0, 2e-3);
  ASSERT_EQ(r->pfs_map().control_points().size(), 12u);
  // A control point, through the placed pose, lands where the truth puts it.
  const pfs::Pose2 placed{pose.x(), pose.y(), pose.theta()};
  const pfs::Vec2 p_map{r->pfs_map().control_points()[0].x(), r->pfs_map().control_points()[0].y()};
  const pfs::Vec2 expected = truth.transform({27.0, 0.0});
  EXPECT_LT((placed.transform(p_map) - expected).norm(), 0.1);
  EXPECT_GE(r->placement_sigma_m(), 0.4f);
  EXPECT_GE(r->age_s(), 0.0f);
  EXPECT_LT(r->age_s(), 1.0f);
  const auto s = peer.status();
  ASSERT_TRUE(s);
  EXPECT_EQ(s->shared_frame_state(), 1) << s->summary().to_string();
  EXPECT_GT(s->v2v_placed(), 0u);
  EXPECT_EQ(s->v2v_vehicles(), 1u);
  const auto* in = pfs_test::status_input(*s, topics::kV2vReceived);
  ASSERT_NE(in, nullptr);
  EXPECT_EQ(pfs_test::rejected_count(*in, "no_shared_frame"), 1u) << s->summary().to_string();
  pfsd.stop();
  fs::remove(config);
}

}  // namespace
}  // namespace pfsd
