// Other vehicles' maps placed in our odometry frame: the known answer (two vehicles' shared
// poses -> the received map's points land at the truth), each refusal by its reason, and the
// bounded table under a flood of forged vehicle ids.
#include "pfsd/daemon/v2v_placer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "pfs/v2v_codec.hpp"
#include "pfsd/daemon/received_maps.hpp"

namespace pfsd {
namespace {

constexpr std::int64_t kS = 1'000'000'000;
constexpr std::int64_t kNow = 1'700'000'000 * kS;  // the shared (wall) clock

/// Our T_shared_odom, and an estimator that knows it (noise-free poses along a straight drive).
const pfs::Pose2 kEgoSharedFromOdom{-250.0, 80.0, 0.4};

pfs::SharedFrameEstimator ego_fit(std::int64_t last_stamp_ns = kNow) {
  pfs::SharedFrameEstimator est{pfs::SharedFrameOptions{}};
  for (int i = 0; i < 50; ++i) {
    const pfs::Pose2 odom{1.0 * i, 0.0, 0.0};
    pfs::GlobalPose g;
    g.stamp_ns = last_stamp_ns - (49 - i) * kS / 10;
    g.pose_in_shared = kEgoSharedFromOdom.compose(odom);
    g.var_x_m2 = g.var_y_m2 = 0.25;
    g.var_yaw_rad2 = 0.01;
    EXPECT_EQ(est.add(g, odom), pfs::SampleError::kNone);
  }
  return est;
}

pfs::PfsMap sender_map(std::int64_t stamp_ns) {
  pfs::PfsMap m;
  m.stamp_ns = stamp_ns;
  m.map_pose_in_world = {12345.0, -678.0, 2.0};  // the sender's own odometry: means nothing here
  for (int k = 0; k < 8; ++k) {
    const double a = 2.0 * M_PI * k / 8;
    m.control_points.emplace_back(10.0 + 8.0 * std::cos(a), 6.0 * std::sin(a));
    m.attributes.push_back(pfs::BoundaryAttribute::kObstacle);
  }
  m.primitives.push_back(pfs::Primitive::circle({12.0, 1.0}, 0.5));
  return m;
}

DaemonConfig config_with(int max_vehicles = 4) {
  DaemonConfig c;
  c.v2v.receive.max_vehicles = max_vehicles;
  return c;
}

pfs::SenderSharedPose sender_at(const pfs::Pose2& map_pose_in_shared) {
  return {true, map_pose_in_shared, 0.5, 0.01};
}

std::uint64_t count(const InputHealth& h, pfs::SampleError e) {
  return h.rejected_count(RejectCatalogue::index(e));
}

TEST(V2vPlacer, TheReceivedMapsPointsLandAtTheTruth) {
  V2vPlacer placer(config_with());
  const pfs::SharedFrameEstimator ego = ego_fit();
  // The sender's map frame in the shared frame: 60 m east, 40 m north of our origin, facing west.
  const pfs::Pose2 sender_in_shared{-190.0, 120.0, M_PI - 0.1};
  const pfs::PfsMap m = sender_map(kNow - kS / 10);
  const pfs::PlacedMap* placed =
      placer.place(m, 42, sender_at(sender_in_shared), ego, {49.0, 0.0, 0.0}, kNow);
  ASSERT_NE(placed, nullptr);
  EXPECT_EQ(placed->vehicle_id, 42u);
  EXPECT_EQ(placed->stamp_ns, m.stamp_ns);
  EXPECT_NEAR(placed->age_s, 0.1, 1e-9);
  // Every control point and the circle, through the placed pose, where the truth puts them in
  // our odometry frame: T_shared_odom^-1 (sender pose (p)).
  ASSERT_EQ(placed->map.control_points.size(), m.control_points.size());
  for (std::size_t k = 0; k < m.control_points.size(); ++k) {
    const pfs::Vec2 got = placed->map.map_pose_in_world.transform(placed->map.control_points[k]);
    const pfs::Vec2 truth =
        kEgoSharedFromOdom.inverse_transform(sender_in_shared.transform(m.control_points[k]));
    EXPECT_LT((got - truth).norm(), 1e-6) << k;
  }
  const pfs::Vec2 c = placed->map.map_pose_in_world.transform(placed->map.primitives[0].center_m);
  EXPECT_LT((c - kEgoSharedFromOdom.inverse_transform(sender_in_shared.transform({12.0, 1.0})))
                .norm(),
            1e-6);
  // The geometry stays in the sender's map frame.
  EXPECT_EQ(placed->map.control_points[3], m.control_points[3]);
  // Both uncertainties: at least the sender's class.
  EXPECT_GE(placed->sigma_position_m, 0.5);
  EXPECT_LT(placed->sigma_position_m, 0.7);
  EXPECT_GE(placed->sigma_yaw_rad, 0.01);
  // The message carries it, keyed by the sender.
  const pfs_msgs::msg::ReceivedPfsMap& msg = placer.to_message(*placed);
  EXPECT_EQ(msg.vehicle_id(), 42u);
  EXPECT_NEAR(msg.pfs_map().map_pose_in_world().x(), placed->map.map_pose_in_world.x_m, 1e-9);
  EXPECT_EQ(msg.pfs_map().control_points().size(), 8u);
  pfs::PlacedMap back;
  ASSERT_FALSE(from_msg(msg, back));
  EXPECT_EQ(back.vehicle_id, 42u);
  EXPECT_EQ(placer.health().accepted_count(), 1u);
  EXPECT_EQ(placer.placed(), 1u);
}

TEST(V2vPlacer, ThroughTheCodecThePointsLandWithinItsQuantisation) {
  // Both vehicles' shared poses go through format 5 (WGS84 at 1e-7 deg, heading classes): the
  // sender encodes its map frame's ENU pose, we decode it in our own ENU plane.
  const pfs::geo::EnuFrame enu(pfs::geo::Wgs84{48.1351, 11.5820, 520.0});
  const pfs::Pose2 sender_in_shared{-190.0, 120.0, M_PI - 0.1};
  pfs::PfsMap m = sender_map(kNow - kS / 10);
  std::vector<std::uint8_t> bytes;
  pfs::encode_v2v(m, 42, pfs::shared_pose_of(enu, sender_in_shared, 0.4, 0.005), {}, bytes);
  pfs::PfsMap decoded;
  pfs::V2vHeader header;
  ASSERT_TRUE(pfs::decode_v2v(bytes, decoded, header).ok());
  ASSERT_TRUE(header.shared.valid);
  V2vPlacer placer(config_with());
  const pfs::SharedFrameEstimator ego = ego_fit();
  const pfs::PlacedMap* placed = placer.place(decoded, header.vehicle_id,
                                              sender_pose(header, &enu), ego, {49.0, 0.0, 0.0},
                                              kNow);
  ASSERT_NE(placed, nullptr);
  double worst = 0.0;
  for (std::size_t k = 0; k < m.control_points.size(); ++k) {
    const pfs::Vec2 got = placed->map.map_pose_in_world.transform(placed->map.control_points[k]);
    const pfs::Vec2 truth =
        kEgoSharedFromOdom.inverse_transform(sender_in_shared.transform(m.control_points[k]));
    worst = std::max(worst, (got - truth).norm());
  }
  // 1e-7 deg of latitude is 1.1 cm, the control-point lattice 1.9 cm, the heading's quantum
  // over the map's 18 m extent a few mm.
  EXPECT_LT(worst, 0.05);
  EXPECT_GT(worst, 0.0);
  // The class upper bounds: at least what was sent.
  EXPECT_GE(placed->sigma_position_m, 0.4);
  // Without an ENU plane of our own the sender's pose cannot be read: no_own_shared_frame.
  const pfs::SharedFrameEstimator none{pfs::SharedFrameOptions{}};
  EXPECT_EQ(placer.place(decoded, 42, sender_pose(header, nullptr), none, {}, kNow), nullptr);
  EXPECT_EQ(count(placer.health(), pfs::SampleError::kNoOwnSharedFrame), 1u);
}

TEST(V2vPlacer, EachRefusalHasItsReason) {
  DaemonConfig c = config_with();
  c.v2v.receive.max_age_s = 1.0;
  c.v2v.receive.max_distance_m = 300.0;
  V2vPlacer placer(c);
  const pfs::SharedFrameEstimator ego = ego_fit();
  const pfs::SharedFrameEstimator none{pfs::SharedFrameOptions{}};
  const pfs::SharedFrameEstimator stale = ego_fit(kNow - 10 * kS);
  const pfs::Pose2 near{-200.0, 100.0, 0.0};
  const pfs::Pose2 me{49.0, 0.0, 0.0};
  const auto place = [&](const pfs::PfsMap& m, const pfs::SenderSharedPose& s,
                         const pfs::SharedFrameEstimator& e) {
    return placer.place(m, 7, s, e, me, kNow) != nullptr;
  };
  EXPECT_FALSE(place(sender_map(kNow - 2 * kS), sender_at(near), ego));
  EXPECT_EQ(count(placer.health(), pfs::SampleError::kTooOld), 1u);
  EXPECT_FALSE(place(sender_map(kNow + kS), sender_at(near), ego));
  EXPECT_EQ(count(placer.health(), pfs::SampleError::kStampInFuture), 1u);
  EXPECT_FALSE(place(sender_map(kNow), pfs::SenderSharedPose{}, ego));
  EXPECT_EQ(count(placer.health(), pfs::SampleError::kNoSharedFrame), 1u);
  pfs::SenderSharedPose vague = sender_at(near);
  vague.sigma_position_m = std::numeric_limits<double>::infinity();  // class "unknown"
  EXPECT_FALSE(place(sender_map(kNow), vague, ego));
  vague = sender_at(near);
  vague.sigma_yaw_rad = 0.5;
  EXPECT_FALSE(place(sender_map(kNow), vague, ego));
  EXPECT_EQ(count(placer.health(), pfs::SampleError::kUncertain), 2u);
  EXPECT_FALSE(place(sender_map(kNow), sender_at(near), none));
  EXPECT_FALSE(place(sender_map(kNow), sender_at(near), stale));
  EXPECT_EQ(count(placer.health(), pfs::SampleError::kNoOwnSharedFrame), 2u);
  EXPECT_FALSE(place(sender_map(kNow), sender_at({5000.0, 0.0, 0.0}), ego));
  EXPECT_EQ(count(placer.health(), pfs::SampleError::kTooFar), 1u);
  EXPECT_TRUE(place(sender_map(kNow), sender_at(near), ego));
  EXPECT_EQ(placer.health().rejected_total(), 8u);
  EXPECT_EQ(placer.health().accepted_count(), 1u);
}

TEST(V2vPlacer, AThousandForgedVehicleIdsKeepTheTableBounded) {
  V2vPlacer placer(config_with(16));
  const pfs::SharedFrameEstimator ego = ego_fit();
  const pfs::PfsMap m = sender_map(kNow);
  const std::size_t capacity_before = placer.maps().capacity();
  // A real vehicle first, then 1000 forged ids, then the real one again.
  ASSERT_NE(placer.place(m, 1, sender_at({-200.0, 100.0, 0.0}), ego, {}, kNow), nullptr);
  for (std::uint32_t id = 1000; id < 2000; ++id) {
    ASSERT_NE(placer.place(m, id, sender_at({-200.0, 100.0, 0.0}), ego, {}, kNow + id), nullptr);
    ASSERT_LE(placer.maps().size(), 16u);
  }
  EXPECT_EQ(placer.maps().size(), 16u);
  EXPECT_EQ(placer.maps().capacity(), capacity_before);
  EXPECT_EQ(placer.maps().evictions(), 1001u - 16u);
  // The stalest went first: the table holds the 16 newest forged ids, and vehicle 1 is back in
  // as soon as it is heard again.
  for (const pfs::PlacedMap& p : placer.maps().current()) EXPECT_GE(p.vehicle_id, 1984u);
  ASSERT_NE(placer.place(m, 1, sender_at({-200.0, 100.0, 0.0}), ego, {}, kNow + 5000), nullptr);
  EXPECT_EQ(placer.maps().size(), 16u);
}

TEST(ReceivedMaps, ReplacesAVehiclesMapAndExpiresOldOnes) {
  ReceivedMaps maps(3, 16);
  const auto put = [&](std::uint32_t id, std::int64_t placed_ns) {
    maps.scratch().vehicle_id = id;
    maps.scratch().placed_ns = placed_ns;
    maps.commit();
  };
  put(1, 10);
  put(2, 20);
  put(1, 30);
  EXPECT_EQ(maps.size(), 2u);
  put(3, 40);
  put(4, 50);  // full: vehicle 2 (placed at 20) is the stalest
  EXPECT_EQ(maps.size(), 3u);
  EXPECT_EQ(maps.evictions(), 1u);
  bool has2 = false;
  for (const auto& p : maps.current()) has2 = has2 || p.vehicle_id == 2;
  EXPECT_FALSE(has2);
  maps.expire(45 + kS, 1.0);  // older than 1 s at 45 + 1 s: 1 (30) and 3 (40)
  ASSERT_EQ(maps.size(), 1u);
  EXPECT_EQ(maps.current()[0].vehicle_id, 4u);
}

}  // namespace
}  // namespace pfsd
