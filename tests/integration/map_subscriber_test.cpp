// MapSubscriber over real DDS (UDP loopback, shipped QoS profiles): a full map and a V2V sample
// reach the callback as query objects that answer like a MapQuery of the map that was sent;
// the age is measured on the subscriber's clock; a malformed map is counted, not delivered.
// Domain ids of this file: 206, 207.
#include "pfsd/dds/map_subscriber.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <random>

#include "../unit/v2v_test_maps.hpp"
#include "pfs/v2v_codec.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/msg_bounds.hpp"

namespace pfsd {
namespace {

using namespace std::chrono_literals;

dds::ParticipantOptions loopback(int domain, const char* name) {
  dds::ParticipantOptions o;
  o.domain_id = domain;
  o.name = name;
  o.transport = dds::Transport::kLoopbackOnly;
  return o;
}

struct Inbox {
  std::mutex m;
  std::condition_variable cv;
  std::vector<dds::MapUpdate> got;
  void push(const dds::MapUpdate& u) {
    std::lock_guard<std::mutex> lock(m);
    got.push_back(u);
    cv.notify_all();
  }
  bool wait(std::size_t n, std::chrono::milliseconds t) {
    std::unique_lock<std::mutex> lock(m);
    return cv.wait_for(lock, t, [&] { return got.size() >= n; });
  }
};

// The received query answers like one built from the sent map, at random points.
void expect_same_region(const pfs::MapQuery& got, const pfs::PfsMap& sent, double tol_m) {
  const pfs::MapQuery want(sent);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-45.0, 45.0);
  int differ = 0, free = 0;
  for (int i = 0; i < 2000; ++i) {
    const pfs::Vec2 p(u(rng), u(rng));
    free += want.is_free(p);
    if (got.is_free(p) != want.is_free(p)) {
      ++differ;
      EXPECT_LT(std::abs(want.signed_distance(p)), tol_m) << p.transpose();
    }
  }
  EXPECT_GT(free, 100);
  EXPECT_LT(differ, 20);
}

class MapSubscriberTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { dds::load_profiles(PFS_SOURCE_DIR "/config/qos/pfsd_qos.xml"); }
};

TEST_F(MapSubscriberTest, FullMapArrivesAsQueryWithAgeAndFrame) {
  std::mt19937_64 rng(206);
  pfs::PfsMap map = pfs::v2v_test::star_map(rng, pfs::v2v_test::Spacing::kCurvature, 0.05);
  pfs_msgs::msg::PfsMap msg;
  to_msg(map, pfs::PfsMapParameters{}, false, "odom", msg);

  dds::Participant pub(loopback(206, "pub"));
  dds::Participant sub(loopback(206, "sub"));
  Inbox inbox;
  dds::MapSubscriberOptions o;
  o.now = [&] { return map.stamp_ns + 40'000'000; };  // 40 ms after the stamp
  dds::MapSubscriber subscriber(sub, o, [&](const dds::MapUpdate& u) { inbox.push(u); });
  dds::Writer<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType> writer(
      pub, topics::kPfsMap, profiles::kMapWriter);
  ASSERT_TRUE(writer.wait_for_readers(1, 10s));
  // A map beyond the IDL's meaning (NaN control point) is refused before the good one.
  pfs_msgs::msg::PfsMap bad = msg;
  bad.control_points()[3].x(std::numeric_limits<double>::quiet_NaN());
  ASSERT_TRUE(writer.write(bad));
  // Keep-last 1: the good map would replace the bad one in the writer's history.
  EXPECT_TRUE(dds::wait_until([&] { return subscriber.rejected() == 1; }, 10s));
  EXPECT_EQ(subscriber.latest(), nullptr);
  ASSERT_TRUE(writer.write(msg));
  ASSERT_TRUE(inbox.wait(1, 10s));
  const dds::MapUpdate& u = inbox.got.front();
  ASSERT_NE(u.query, nullptr);
  EXPECT_EQ(u.stamp_ns, map.stamp_ns);
  EXPECT_NEAR(u.age_s, 0.040, 1e-9);
  EXPECT_EQ(u.frame_id, "odom");
  EXPECT_NEAR(u.map_pose_in_world.x_m, map.map_pose_in_world.x_m, 1e-6);
  EXPECT_EQ(u.query->map().primitives.size(), map.primitives.size());
  expect_same_region(*u.query, map, 1e-3);
  EXPECT_EQ(subscriber.accepted(), 1u);
  ASSERT_NE(subscriber.latest(), nullptr);
  EXPECT_EQ(subscriber.latest()->stamp_ns, map.stamp_ns);
}

TEST_F(MapSubscriberTest, V2vSampleIsDecodedIntoAQuery) {
  std::mt19937_64 rng(207);
  const pfs::PfsMap map = pfs::v2v_test::road_map(rng, pfs::v2v_test::Spacing::kCurvature, 0.02);
  std::vector<std::uint8_t> bytes;
  pfs::V2vEncodeOptions eo;
  eo.max_bytes = bounds::kV2vPayloadBytes;
  pfs::V2vEncodeReport report;
  pfs::encode_v2v(map, 42, eo, bytes, &report);
  pfs_msgs::msg::PfsMapV2V msg;
  to_msg(42, bytes, msg);

  dds::Participant pub(loopback(207, "pub"));
  dds::Participant sub(loopback(207, "sub"));
  Inbox inbox;
  dds::MapSubscriberOptions o;
  o.source = dds::MapSubscriberOptions::Source::kV2v;
  dds::MapSubscriber subscriber(sub, o, [&](const dds::MapUpdate& u) { inbox.push(u); });
  dds::Writer<pfs_msgs::msg::PfsMapV2V, pfs_msgs::msg::PfsMapV2VPubSubType> writer(
      pub, topics::kPfsV2v, profiles::kV2vWriter);
  ASSERT_TRUE(writer.wait_for_readers(1, 10s));
  // Best effort: repeat until it arrives.
  for (int i = 0; i < 50 && !inbox.wait(1, 100ms); ++i) writer.write(msg);
  ASSERT_FALSE(inbox.got.empty());
  const dds::MapUpdate& u = inbox.got.front();
  EXPECT_EQ(u.vehicle_id, 42u);
  EXPECT_EQ(u.frame_id, "shared");
  EXPECT_EQ(u.stamp_ns, map.stamp_ns);
  EXPECT_GT(u.age_s, 0.0);  // a 2023 stamp seen on today's system clock
  // The decoded map differs from the sent one by the codec's error.
  expect_same_region(*u.query, map, report.max_curve_error_m + report.max_primitive_error_m + 2e-3);
}

}  // namespace
}  // namespace pfsd
