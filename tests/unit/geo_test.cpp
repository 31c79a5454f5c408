// WGS84 <-> ECEF <-> ENU (pfs/geo.hpp) and the V2V sample's shared-frame pose (format 5): known
// answers, round trips, and a map placed by a receiver whose ENU origin is not the sender's.
#include "pfs/geo.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <vector>

#include "pfs/v2v_codec.hpp"
#include "v2v_test_maps.hpp"

namespace {

using pfs::Pose2;
using pfs::Vec2;
using pfs::geo::EnuFrame;
using pfs::geo::Wgs84;

constexpr double kDeg = M_PI / 180.0;
const Wgs84 kKarlsruhe{49.0, 8.4, 115.0};

TEST(Geo, EcefKnownAnswersAndRoundTrip) {
  const Eigen::Vector3d e = pfs::geo::to_ecef({0.0, 0.0, 0.0});
  EXPECT_NEAR(e.x(), pfs::geo::kWgs84A_m, 1e-6);
  EXPECT_NEAR(e.y(), 0.0, 1e-6);
  EXPECT_NEAR(e.z(), 0.0, 1e-6);
  // The pole lies at the semi-minor axis b = a (1 - f).
  EXPECT_NEAR(pfs::geo::to_ecef({90.0, 0.0, 0.0}).z(),
              pfs::geo::kWgs84A_m * (1.0 - pfs::geo::kWgs84F), 1e-6);
  for (const Wgs84 p : {kKarlsruhe, Wgs84{-33.9, 151.2, 40.0}, Wgs84{64.1, -21.9, -20.0},
                        Wgs84{0.0, 179.9, 0.0}}) {
    const Wgs84 q = pfs::geo::from_ecef(pfs::geo::to_ecef(p));
    EXPECT_NEAR(q.latitude_deg, p.latitude_deg, 1e-11);
    EXPECT_NEAR(q.longitude_deg, p.longitude_deg, 1e-11);
    EXPECT_NEAR(q.altitude_m, p.altitude_m, 1e-6);
  }
}

TEST(Geo, EnuRoundTripsAndMeasuresDistances) {
  const EnuFrame f(kKarlsruhe);
  EXPECT_LT(f.to_enu(kKarlsruhe.latitude_deg, kKarlsruhe.longitude_deg).norm(), 1e-6);
  for (const Vec2& p : {Vec2(1000.0, 500.0), Vec2(-3000.0, 7000.0), Vec2(10.0, -10000.0)}) {
    const Wgs84 g = f.to_wgs84(p);
    EXPECT_LT((f.to_enu(g.latitude_deg, g.longitude_deg) - p).norm(), 1e-6);
    // The tangent plane rises d^2 / 2R above the ellipsoid.
    EXPECT_NEAR(g.altitude_m - kKarlsruhe.altitude_m, p.squaredNorm() / (2.0 * 6.371e6),
                0.01 * p.squaredNorm() / (2.0 * 6.371e6));
  }
  // One unit of the sample's latitude (1e-7 deg) is 1.11 cm north, of its longitude 1.11 cm *
  // cos(latitude) east.
  const Vec2 north = f.to_enu(kKarlsruhe.latitude_deg + 1e-7, kKarlsruhe.longitude_deg);
  const Vec2 east = f.to_enu(kKarlsruhe.latitude_deg, kKarlsruhe.longitude_deg + 1e-7);
  EXPECT_NEAR(north.y(), 0.01112, 0.0001);
  EXPECT_NEAR(east.x(), 0.01112 * std::cos(49.0 * kDeg), 0.0001);
  EXPECT_THROW(EnuFrame({91.0, 0.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(EnuFrame({0.0, std::numeric_limits<double>::quiet_NaN(), 0.0}),
               std::invalid_argument);
}

TEST(Geo, HeadingsRoundTripAndFollowTheMeridianConvergence) {
  const EnuFrame f(kKarlsruhe);
  const Vec2 far_east(10000.0, 0.0);
  const Wgs84 g = f.to_wgs84(far_east);
  // Due east in the origin's plane, 10 km east, points slightly south of the local east there:
  // the local frame is turned by about dlon * sin(lat).
  const double dlon_rad = (g.longitude_deg - kKarlsruhe.longitude_deg) * kDeg;
  const double heading = f.heading_at(far_east, 0.0);
  EXPECT_NEAR(heading, -dlon_rad * std::sin(49.0 * kDeg), 2e-5);
  EXPECT_GT(std::abs(heading), 1e-3);  // 1.8 mrad: not negligible for a 50 m map (9 cm)
  for (const double yaw : {-3.0, -1.0, 0.0, 0.5, 2.9}) {
    EXPECT_NEAR(f.yaw_in_frame(g.latitude_deg, g.longitude_deg, f.heading_at(far_east, yaw)), yaw,
                1e-12);
  }
}

TEST(V2vSharedFrame, ConfidenceClassesAreUpperBounds) {
  EXPECT_EQ(pfs::v2v_position_class(0.0), 7);  // not set: unknown, never "exact"
  EXPECT_EQ(pfs::v2v_position_class(-1.0), 7);
  EXPECT_EQ(pfs::v2v_heading_class(0.0), 7);
  EXPECT_EQ(pfs::v2v_position_class(0.001), 0);
  EXPECT_EQ(pfs::v2v_position_class(0.1), 0);
  EXPECT_EQ(pfs::v2v_position_class(0.1001), 1);
  EXPECT_EQ(pfs::v2v_position_class(0.5), 2);
  EXPECT_EQ(pfs::v2v_position_class(10.0), 6);
  EXPECT_EQ(pfs::v2v_position_class(10.5), 7);
  EXPECT_EQ(pfs::v2v_position_class(1e6), 7);
  EXPECT_EQ(pfs::v2v_position_class(std::numeric_limits<double>::quiet_NaN()), 7);
  EXPECT_EQ(pfs::v2v_heading_class(0.5 * kDeg), 2);
  EXPECT_EQ(pfs::v2v_heading_class(0.6 * kDeg), 3);
  EXPECT_EQ(pfs::v2v_heading_class(std::numeric_limits<double>::infinity()), 7);
  for (int c = 0; c < 7; ++c) {
    EXPECT_EQ(pfs::v2v_position_class(pfs::v2v_position_of_class(c)), c);
    EXPECT_EQ(pfs::v2v_heading_class(pfs::v2v_heading_of_class(c)), c);
  }
  EXPECT_TRUE(std::isinf(pfs::v2v_position_of_class(7)));
}

pfs::PfsMap square_map() {
  pfs::PfsMap map;
  map.stamp_ns = 1'700'000'000'000'000'000LL;
  map.map_pose_in_world = Pose2{812.5, -77.0, 0.4};  // the sender's odometry pose: not sent
  map.degree = 2;
  for (const Vec2& p : {Vec2(-20, -10), Vec2(30, -12), Vec2(35, 15), Vec2(-5, 25), Vec2(-25, 8)})
    map.control_points.push_back(p);
  map.attributes.assign(map.control_points.size(), pfs::BoundaryAttribute::kObstacle);
  return map;
}

// A sender with its ENU origin 3 km from the receiver's: the receiver places the sample's map
// where the sender had it, within the format's quantisation (lat/lon 5.6 mm, heading 7.5e-7 rad
// over 40 m, control points 1.9 cm).
TEST(V2vSharedFrame, AReceiverWithAnotherOriginPlacesTheMap) {
  const EnuFrame sender_frame(kKarlsruhe);
  const EnuFrame receiver_frame(
      sender_frame.to_wgs84(Vec2(-2000.0, 2200.0)));  // ~3 km north-west
  const pfs::PfsMap map = square_map();
  const Pose2 map_pose_in_sender_enu{1500.0, -400.0, 2.2};
  const pfs::V2vSharedPose shared =
      pfs::shared_pose_of(sender_frame, map_pose_in_sender_enu, 0.4, 0.3 * kDeg);
  std::vector<std::uint8_t> bytes;
  pfs::encode_v2v(map, 7, shared, {}, bytes);
  EXPECT_LE(bytes.size(), pfs::kV2vDefaultMaxBytes);
  pfs::PfsMap out;
  pfs::V2vHeader h;
  ASSERT_TRUE(pfs::decode_v2v(bytes, out, h).ok());
  ASSERT_TRUE(h.shared.valid);
  EXPECT_EQ(h.vehicle_id, 7u);
  EXPECT_NEAR(h.shared.latitude_deg, shared.latitude_deg, 0.5e-7 + 1e-12);
  EXPECT_NEAR(h.shared.longitude_deg, shared.longitude_deg, 0.5e-7 + 1e-12);
  EXPECT_DOUBLE_EQ(h.shared.sigma_position_m, 0.5);  // class bound
  EXPECT_NEAR(h.shared.sigma_heading_rad, 0.5 * kDeg, 1e-12);
  EXPECT_EQ(out.map_pose_in_world.x_m, 0.0);  // the odometry pose is not carried
  const Pose2 placed = pfs::pose_in_enu(receiver_frame, h.shared);
  double worst = 0.0;
  for (std::size_t i = 0; i < map.control_points.size(); ++i) {
    const Vec2 truth_in_sender = map_pose_in_sender_enu.transform(map.control_points[i]);
    const Wgs84 g = sender_frame.to_wgs84(truth_in_sender);
    const Vec2 truth = receiver_frame.to_enu(g.latitude_deg, g.longitude_deg);
    worst = std::max(worst, (placed.transform(out.control_points[i]) - truth).norm());
  }
  EXPECT_LT(worst, 0.0191 + 0.008 + 40.0 * M_PI / (1 << 22) + 1e-3);
  std::printf("[ v2v shared ] %zu bytes; placed 3 km away: worst control point %.4f m\n",
              bytes.size(), worst);
}

TEST(V2vSharedFrame, BadSharedPosesAreRefusedAndOutOfRangeFieldsRejected) {
  const pfs::PfsMap map = square_map();
  std::vector<std::uint8_t> bytes;
  pfs::V2vSharedPose bad;
  bad.valid = true;
  bad.latitude_deg = 90.5;
  EXPECT_THROW(pfs::encode_v2v(map, 7, bad, {}, bytes), std::invalid_argument);
  EXPECT_TRUE(bytes.empty());
  bad.latitude_deg = 0.0;
  bad.heading_rad = std::numeric_limits<double>::infinity();
  EXPECT_THROW(pfs::encode_v2v(map, 7, bad, {}, bytes), std::invalid_argument);

  // The poles and the antimeridian are representable.
  pfs::V2vSharedPose edge;
  edge.valid = true;
  edge.latitude_deg = -90.0;
  edge.longitude_deg = 180.0;
  ASSERT_GT(pfs::encode_v2v(map, 7, edge, {}, bytes), 0u);
  pfs::PfsMap out;
  pfs::V2vHeader h;
  ASSERT_TRUE(pfs::decode_v2v(bytes, out, h).ok());
  EXPECT_NEAR(h.shared.latitude_deg, -90.0, 1e-12);
  EXPECT_NEAR(h.shared.longitude_deg, 180.0, 1e-12);
  EXPECT_TRUE(std::isinf(h.shared.sigma_position_m));  // not set: unknown
  EXPECT_TRUE(std::isinf(h.shared.sigma_heading_rad));

  // A latitude field beyond 90 degrees (id 7: bits 8..16, stamp 17..80, flag 81, latitude
  // 82..112) is out of range, whatever the CRC says.
  std::vector<std::uint8_t> c = bytes;
  pfs::v2v_test::set_bits(c, 82, 31, 1'800'000'001u);
  pfs::v2v_test::fix_crc(c);
  EXPECT_EQ(pfs::decode_v2v(c, out, h).error, pfs::V2vDecodeError::kOutOfRange);
  c = bytes;
  pfs::v2v_test::set_bits(c, 113, 32, 3'600'000'001u);  // longitude beyond 180 degrees
  pfs::v2v_test::fix_crc(c);
  EXPECT_EQ(pfs::decode_v2v(c, out, h).error, pfs::V2vDecodeError::kOutOfRange);
}

}  // namespace
