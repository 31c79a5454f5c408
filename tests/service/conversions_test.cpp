// Conversions between core and IDL types: round trips, and every rejection reason.
#include "pfsd/dds/conversions.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "../unit/v2v_test_maps.hpp"
#include "pfs/v2v_codec.hpp"
#include "pfs_msgs/msg/PfsMapV2VPubSubTypes.h"
#include "pfsd/dds/msg_bounds.hpp"

namespace pfsd {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

TEST(Conversions, TimeRoundTripsAndRejectsMalformedStamps) {
  for (pfs::StampNs t : {0LL, 1LL, 999'999'999LL, 1'000'000'000LL, 1'700'000'000'123'456'789LL}) {
    pfs::StampNs back = -1;
    ASSERT_FALSE(from_msg_time(to_msg_time(t), back).has_value());
    EXPECT_EQ(back, t);
  }
  builtin_interfaces::msg::Time bad;
  bad.sec(1);
  bad.nanosec(1'000'000'000);
  pfs::StampNs out;
  ASSERT_TRUE(from_msg_time(bad, out).has_value());
  EXPECT_EQ(from_msg_time(bad, out)->reason, RejectReason::kBadStamp);
  bad.sec(-5);
  bad.nanosec(0);
  EXPECT_EQ(from_msg_time(bad, out)->reason, RejectReason::kBadStamp);
}

TEST(Conversions, PoseRoundTripsThroughTheQuaternion) {
  const pfs::MountingPose p{1.0, -2.0, 0.5, 0.1, -0.2, 2.5};
  geometry_msgs::msg::Pose msg;
  to_msg_pose(p, msg);
  pfs::MountingPose back;
  ASSERT_FALSE(from_msg_pose(msg, back).has_value());
  EXPECT_NEAR(back.roll_rad, 0.1, 1e-12);
  EXPECT_NEAR(back.pitch_rad, -0.2, 1e-12);
  EXPECT_NEAR(back.yaw_rad, 2.5, 1e-12);
  EXPECT_DOUBLE_EQ(back.z_m, 0.5);
}

TEST(Conversions, PoseWithANonUnitQuaternionIsRejected) {
  geometry_msgs::msg::Pose msg;
  msg.orientation().w(0.5);  // norm 0.5
  pfs::MountingPose out;
  ASSERT_TRUE(from_msg_pose(msg, out).has_value());
  EXPECT_EQ(from_msg_pose(msg, out)->reason, RejectReason::kBadPose);
  msg.orientation().w(kNan);
  EXPECT_EQ(from_msg_pose(msg, out)->reason, RejectReason::kNonFinite);
}

pfs_msgs::msg::RadarScan valid_scan_msg() {
  pfs::RadarScan s;
  s.stamp_ns = 10;
  s.fov_azimuth_rad = 0.3;
  s.range_max_m = 100;
  s.detections.push_back({12.0, 0.01, 0.0, 0.5, 3.0});
  pfs_msgs::msg::RadarScan msg;
  to_msg(s, "radar", msg);
  return msg;
}

TEST(Conversions, RadarScanRejections) {
  pfs::RadarScan out;
  auto msg = valid_scan_msg();
  ASSERT_FALSE(from_msg(msg, out).has_value());

  msg.detections()[0].range_m(std::numeric_limits<float>::infinity());
  EXPECT_EQ(from_msg(msg, out)->reason, RejectReason::kNonFinite);

  msg = valid_scan_msg();
  msg.detections().resize(bounds::kRadarDetections + 1);
  EXPECT_EQ(from_msg(msg, out)->reason, RejectReason::kBoundExceeded);

  msg = valid_scan_msg();
  msg.header().frame_id(std::string(bounds::kFrameIdChars + 1, 'x'));
  EXPECT_EQ(from_msg(msg, out)->reason, RejectReason::kBoundExceeded);

  pfs::RadarScan too_many;
  too_many.detections.resize(bounds::kRadarDetections + 1);
  EXPECT_THROW(to_msg(too_many, "radar", msg), std::invalid_argument);
}

TEST(Conversions, DisparityImageRejections) {
  pfs::DisparityImage img;
  img.width = 4;
  img.height = 3;
  img.data.assign(12, 100);
  img.fx_px = img.fy_px = 500;
  img.baseline_m = 0.2;
  pfs_msgs::msg::DisparityImage msg;
  to_msg(img, "cam", msg);
  pfs::DisparityImage out;
  ASSERT_FALSE(from_msg(msg, out).has_value());
  EXPECT_EQ(out.data, img.data);

  msg.data().resize(11);
  EXPECT_EQ(from_msg(msg, out)->reason, RejectReason::kSizeMismatch);
  msg.data().resize(12);
  msg.baseline_m(0.0f);
  EXPECT_EQ(from_msg(msg, out)->reason, RejectReason::kOutOfRange);
  msg.baseline_m(0.2f);
  msg.fx(std::numeric_limits<float>::quiet_NaN());
  EXPECT_EQ(from_msg(msg, out)->reason, RejectReason::kNonFinite);
  // A huge width x height that overflows 32 bits must not pass as a match.
  msg.fx(500.0f);
  msg.width(65536);
  msg.height(65536);
  EXPECT_EQ(from_msg(msg, out)->reason, RejectReason::kSizeMismatch);
}

TEST(Conversions, EgoMotionRejectsNonFiniteValues) {
  pfs_msgs::msg::EgoMotion msg;
  to_msg(pfs::EgoMotion{5, 1.0, 0.1, false, 0.0}, "base_link", msg);
  pfs::EgoMotion out;
  ASSERT_FALSE(from_msg(msg, out).has_value());
  msg.yaw_rate_radps(kNan);
  EXPECT_EQ(from_msg(msg, out)->reason, RejectReason::kNonFinite);
  // An acceleration flagged absent is ignored, whatever it holds.
  msg.yaw_rate_radps(0.0);
  msg.acceleration_mps2(kNan);
  EXPECT_FALSE(from_msg(msg, out).has_value());
}

TEST(Conversions, GlobalPoseRoundTripsAndRejectsBadCovariances) {
  pfs::GlobalPose in;
  in.stamp_ns = 1'700'000'000'000'000'000LL;
  in.pose_in_shared = {1234.5, -678.25, 2.5};
  in.var_x_m2 = 0.25;
  in.cov_xy_m2 = 0.05;
  in.var_y_m2 = 0.16;
  in.var_yaw_rad2 = 1e-4;
  geometry_msgs::msg::PoseWithCovarianceStamped msg;
  to_msg(in, "enu", msg);
  EXPECT_EQ(msg.header().frame_id(), "enu");
  EXPECT_EQ(msg.pose().covariance()[14], -1.0);  // z: not estimated
  pfs::GlobalPose out;
  ASSERT_FALSE(from_msg(msg, out).has_value());
  EXPECT_EQ(out.stamp_ns, in.stamp_ns);
  EXPECT_NEAR(out.pose_in_shared.x_m, 1234.5, 1e-9);
  EXPECT_NEAR(out.pose_in_shared.y_m, -678.25, 1e-9);
  EXPECT_NEAR(out.pose_in_shared.yaw_rad, 2.5, 1e-9);
  EXPECT_EQ(out.var_x_m2, 0.25);
  EXPECT_EQ(out.cov_xy_m2, 0.05);
  EXPECT_EQ(out.var_y_m2, 0.16);
  EXPECT_EQ(out.var_yaw_rad2, 1e-4);

  auto bad = msg;
  bad.pose().covariance()[0] = -1.0;
  EXPECT_EQ(from_msg(bad, out)->reason, RejectReason::kOutOfRange);
  bad = msg;
  bad.pose().covariance()[1] = bad.pose().covariance()[6] = 1.0;  // |cov| > sqrt(0.25 * 0.16)
  EXPECT_EQ(from_msg(bad, out)->reason, RejectReason::kOutOfRange);
  bad = msg;
  bad.pose().covariance()[6] = 0.0;  // not symmetric
  EXPECT_EQ(from_msg(bad, out)->reason, RejectReason::kOutOfRange);
  bad = msg;
  bad.pose().covariance()[35] = kNan;
  EXPECT_EQ(from_msg(bad, out)->reason, RejectReason::kNonFinite);
  bad = msg;
  bad.pose().pose().orientation().w(2.0);
  EXPECT_EQ(from_msg(bad, out)->reason, RejectReason::kBadPose);
}

// A 270-degree scanner at 0.25 degrees with REP 117's special readings.
pfs::LaserScan laser_scan() {
  pfs::LaserScan s;
  s.stamp_ns = 1'700'000'000'123'456'789LL;
  s.angle_min_rad = -2.35619449f;  // float values, so the round trip is exact
  s.angle_increment_rad = 0.004363323f;
  s.time_increment_s = 1.7361e-05f;
  s.scan_time_s = 0.025f;
  s.range_min_m = 0.02f;
  s.range_max_m = 30.0f;
  for (int i = 0; i < 1081; ++i) s.ranges_m.push_back(0.5f + 0.01f * static_cast<float>(i));
  s.ranges_m[10] = std::numeric_limits<float>::quiet_NaN();
  s.ranges_m[11] = std::numeric_limits<float>::infinity();
  s.ranges_m[12] = -std::numeric_limits<float>::infinity();
  return s;
}

TEST(Conversions, LaserScanRoundTrips) {
  const pfs::LaserScan in = laser_scan();
  sensor_msgs::msg::LaserScan msg;
  msg.intensities().assign(5, 1.0f);  // a reused message: to_msg clears them
  to_msg(in, "laser_front", msg);
  EXPECT_EQ(msg.header().frame_id(), "laser_front");
  EXPECT_TRUE(msg.intensities().empty());
  EXPECT_FLOAT_EQ(msg.angle_max(),
                  static_cast<float>(in.angle_min_rad + 1080 * in.angle_increment_rad));
  pfs::LaserScan out;
  out.mounting = {1.0, 0.2, 0.4, 0.0, 0.0, 0.1};  // configured: from_msg leaves it alone
  ASSERT_FALSE(from_msg(msg, out).has_value());
  EXPECT_EQ(out.stamp_ns, in.stamp_ns);
  EXPECT_EQ(out.angle_min_rad, in.angle_min_rad);
  EXPECT_EQ(out.angle_increment_rad, in.angle_increment_rad);
  EXPECT_EQ(out.time_increment_s, in.time_increment_s);
  EXPECT_EQ(out.scan_time_s, in.scan_time_s);
  EXPECT_EQ(out.range_min_m, in.range_min_m);
  EXPECT_EQ(out.range_max_m, in.range_max_m);
  ASSERT_EQ(out.ranges_m.size(), in.ranges_m.size());
  for (std::size_t i = 0; i < in.ranges_m.size(); ++i) {
    if (std::isnan(in.ranges_m[i])) {
      EXPECT_TRUE(std::isnan(out.ranges_m[i])) << i;  // REP 117 codes survive
    } else {
      EXPECT_EQ(out.ranges_m[i], in.ranges_m[i]) << i;
    }
  }
  EXPECT_EQ(out.mounting.x_m, 1.0);
  EXPECT_EQ(out.mounting.yaw_rad, 0.1);
  // Reading into the same scan again reuses its buffer.
  const float* buffer = out.ranges_m.data();
  ASSERT_FALSE(from_msg(msg, out).has_value());
  EXPECT_EQ(out.ranges_m.data(), buffer);
}

TEST(Conversions, LaserScanRejections) {
  sensor_msgs::msg::LaserScan msg;
  to_msg(laser_scan(), "laser", msg);
  pfs::LaserScan out;
  ASSERT_FALSE(from_msg(msg, out).has_value());
  // The configured beam limit, on ranges and on intensities.
  EXPECT_EQ(from_msg(msg, out, 1080)->reason, RejectReason::kBoundExceeded);
  EXPECT_FALSE(from_msg(msg, out, 1081).has_value());
  msg.intensities().assign(1082, 0.0f);
  EXPECT_EQ(from_msg(msg, out, 1081)->reason, RejectReason::kBoundExceeded);
  msg.intensities().clear();
  // A limit above the project's own is capped at it.
  sensor_msgs::msg::LaserScan huge = msg;
  huge.ranges().assign(bounds::kLaserBeams + 1, 1.0f);
  EXPECT_EQ(from_msg(huge, out, bounds::kLaserBeams * 2)->reason, RejectReason::kBoundExceeded);
  for (auto spoil : std::vector<void (*)(sensor_msgs::msg::LaserScan&)>{
           [](sensor_msgs::msg::LaserScan& m) { m.angle_min(NAN); },
           [](sensor_msgs::msg::LaserScan& m) { m.angle_max(INFINITY); },
           [](sensor_msgs::msg::LaserScan& m) { m.angle_increment(NAN); },
           [](sensor_msgs::msg::LaserScan& m) { m.time_increment(NAN); },
           [](sensor_msgs::msg::LaserScan& m) { m.scan_time(-INFINITY); },
           [](sensor_msgs::msg::LaserScan& m) { m.range_min(NAN); },
           [](sensor_msgs::msg::LaserScan& m) { m.range_max(INFINITY); }}) {
    sensor_msgs::msg::LaserScan bad = msg;
    spoil(bad);
    ASSERT_TRUE(from_msg(bad, out).has_value());
    EXPECT_EQ(from_msg(bad, out)->reason, RejectReason::kNonFinite);
  }
  sensor_msgs::msg::LaserScan bad = msg;
  bad.header().stamp().nanosec(2'000'000'000u);
  EXPECT_EQ(from_msg(bad, out)->reason, RejectReason::kBadStamp);
  bad = msg;
  bad.header().frame_id(std::string(bounds::kFrameIdChars + 1, 'x'));
  EXPECT_EQ(from_msg(bad, out)->reason, RejectReason::kBoundExceeded);
  // Writers check the limit too.
  pfs::LaserScan too_many;
  too_many.ranges_m.assign(bounds::kLaserBeams + 1, 1.0f);
  EXPECT_THROW(to_msg(too_many, "laser", msg), std::invalid_argument);
}

TEST(Conversions, PfsMapRejections) {
  pfs::PfsMap map;
  for (int i = 0; i < 5; ++i) {
    map.control_points.emplace_back(i, i * i);
    map.attributes.push_back(pfs::BoundaryAttribute::kObstacle);
  }
  pfs_msgs::msg::PfsMap msg;
  to_msg(map, {}, true, "odom", msg);
  EXPECT_TRUE(msg.inputs_stale());
  pfs::PfsMap out;
  ASSERT_FALSE(from_msg(msg, out).has_value());

  auto bad = msg;
  bad.attributes().pop_back();
  EXPECT_EQ(from_msg(bad, out)->reason, RejectReason::kSizeMismatch);
  bad = msg;
  bad.attributes()[0] = 7;
  EXPECT_EQ(from_msg(bad, out)->reason, RejectReason::kOutOfRange);
  bad = msg;
  bad.degree(5);  // needs more than 5 control points
  EXPECT_EQ(from_msg(bad, out)->reason, RejectReason::kOutOfRange);
  bad = msg;
  bad.control_points()[2].x(kNan);
  EXPECT_EQ(from_msg(bad, out)->reason, RejectReason::kNonFinite);

  map.attributes.pop_back();
  EXPECT_THROW(to_msg(map, {}, false, "odom", msg), std::invalid_argument);
}

TEST(Conversions, EmptyMapIsValid) {
  pfs_msgs::msg::PfsMap msg;
  to_msg(pfs::PfsMap{}, {}, false, "odom", msg);
  pfs::PfsMap out;
  out.control_points.emplace_back(1, 1);
  ASSERT_FALSE(from_msg(msg, out).has_value());
  EXPECT_TRUE(out.empty());
}

TEST(Conversions, OccupancyGridSizeMismatchIsRejected) {
  OccupancyGridData g;
  g.width = 3;
  g.height = 2;
  g.resolution_m = 0.1;
  g.data = {0, 100, -1, 50, 0, 0};
  nav_msgs::msg::OccupancyGrid msg;
  to_msg(g, "odom", msg);
  OccupancyGridData out;
  ASSERT_FALSE(from_msg(msg, out).has_value());
  EXPECT_EQ(out.data, g.data);
  msg.data().pop_back();
  EXPECT_EQ(from_msg(msg, out)->reason, RejectReason::kSizeMismatch);
}

TEST(Conversions, BoundedStringsAreNotSilentlyTruncated) {
  eprosima::fastrtps::fixed_string<31> s;
  EXPECT_TRUE(assign_bounded(s, "short"));
  EXPECT_FALSE(assign_bounded(s, std::string(32, 'x')));
  EXPECT_EQ(std::string(s.c_str()), "short");
}

// --- V2V ------------------------------------------------------------------------------------

// The real CDR bytes of a sample, as the writer hands them to RTPS (encapsulation included):
// what a packet analyser sees as the DATA submessage's serialized payload.
std::uint32_t serialized_bytes(pfs_msgs::msg::PfsMapV2V& msg) {
  pfs_msgs::msg::PfsMapV2VPubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.m_typeSize);
  EXPECT_TRUE(type.serialize(&msg, &payload));
  // Read back: the bytes are the sample.
  pfs_msgs::msg::PfsMapV2V back;
  EXPECT_TRUE(type.deserialize(&payload, &back));
  EXPECT_EQ(back.vehicle_id(), msg.vehicle_id());
  EXPECT_EQ(back.payload(), msg.payload());
  return payload.length;
}

TEST(Conversions, V2vSampleSerialisesWithin200Bytes) {
  // The fullest payload the bound allows: 188 bytes, and 12 of CDR around it.
  pfs_msgs::msg::PfsMapV2V msg;
  to_msg(0xFFFFFFFFu, std::vector<std::uint8_t>(bounds::kV2vPayloadBytes, 0xA5), msg);
  EXPECT_EQ(serialized_bytes(msg), 200u);
  EXPECT_EQ(serialized_bytes(msg), bounds::kV2vSampleBytes);  // what the V2V writer lets through
  pfs_msgs::msg::PfsMapV2VPubSubType type;
  EXPECT_LE(type.getSerializedSizeProvider(&msg)(), 200u);
  EXPECT_LE(type.m_typeSize, 200u + 4u);  // the type's own maximum (+ Fast DDS's 4-byte slack)

  // Worst-case maps (70 control points, 5 primitives, junction shapes) as the daemon encodes
  // them: whatever they need, the serialised sample stays within 200 bytes.
  std::mt19937_64 rng(6);
  pfs::V2vEncodeOptions eo;
  eo.max_bytes = bounds::kV2vPayloadBytes;
  std::vector<std::uint8_t> bytes;
  std::uint32_t largest = 0;
  for (int i = 0; i < 50; ++i) {
    const pfs::PfsMap map =
        pfs::v2v_test::road_map(rng, pfs::v2v_test::Spacing::kCurvature, 0.05);
    ASSERT_EQ(map.control_points.size(), 70u);
    ASSERT_EQ(map.primitives.size(), 5u);
    pfs::encode_v2v(map, 40000u + static_cast<std::uint32_t>(i), eo, bytes);
    to_msg(40000u + static_cast<std::uint32_t>(i), bytes, msg);
    const std::uint32_t n = serialized_bytes(msg);
    EXPECT_EQ(n, 12u + bytes.size());
    largest = std::max(largest, n);
  }
  EXPECT_LE(largest, 200u);
}

TEST(Conversions, V2vEnvelopeRoundTripsAndDecodes) {
  std::mt19937_64 rng(3);
  const pfs::PfsMap map = pfs::v2v_test::star_map(rng, pfs::v2v_test::Spacing::kArcLength, 0.02);
  std::vector<std::uint8_t> bytes;
  pfs::encode_v2v(map, 42, pfs::V2vEncodeOptions{}, bytes);
  V2vEnvelope env;
  env.vehicle_id = 42;
  env.payload = bytes;
  pfs_msgs::msg::PfsMapV2V msg;
  to_msg(env, msg);
  V2vEnvelope back;
  ASSERT_FALSE(from_msg(msg, back).has_value());
  EXPECT_EQ(back.vehicle_id, 42u);
  EXPECT_EQ(back.payload, bytes);

  // Stamp and pose come out of the payload, not the envelope.
  pfs::PfsMap out;
  pfs::V2vHeader header;
  ASSERT_FALSE(decode_msg(msg, out, header).has_value());
  EXPECT_EQ(header.vehicle_id, 42u);
  EXPECT_EQ(out.stamp_ns, map.stamp_ns);
  EXPECT_NEAR(out.map_pose_in_world.x_m, map.map_pose_in_world.x_m, 1e-3);
  ASSERT_EQ(out.control_points.size(), map.control_points.size());
  for (std::size_t i = 0; i < out.control_points.size(); ++i)
    EXPECT_LE((out.control_points[i] - map.control_points[i]).norm(), 0.02);
}

TEST(Conversions, V2vRejections) {
  std::mt19937_64 rng(4);
  const pfs::PfsMap map = pfs::v2v_test::road_map(rng, pfs::v2v_test::Spacing::kArcLength, 0.02);
  std::vector<std::uint8_t> bytes;
  pfs::encode_v2v(map, 5, pfs::V2vEncodeOptions{}, bytes);
  pfs_msgs::msg::PfsMapV2V msg;
  pfs::PfsMap out;
  pfs::V2vHeader header;

  // A key that is not the payload's vehicle: a mis-keyed or forged sample.
  to_msg(6, bytes, msg);
  auto r = decode_msg(msg, out, header);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->reason, RejectReason::kOutOfRange);
  EXPECT_TRUE(out.empty());

  // A corrupted payload names the codec's reason.
  to_msg(5, bytes, msg);
  msg.payload()[10] ^= 0x10;
  r = decode_msg(msg, out, header);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->reason, RejectReason::kDecodeFailed);
  EXPECT_NE(r->detail.find("crc_mismatch"), std::string::npos) << r->detail;

  // Over the bound: the writer refuses, the reader rejects before decoding.
  EXPECT_THROW(to_msg(5, std::vector<std::uint8_t>(bounds::kV2vPayloadBytes + 1, 0), msg),
               std::invalid_argument);
  msg.payload().assign(bounds::kV2vPayloadBytes + 1, 0);
  r = decode_msg(msg, out, header);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->reason, RejectReason::kBoundExceeded);
  V2vEnvelope env;
  EXPECT_EQ(from_msg(msg, env)->reason, RejectReason::kBoundExceeded);
}

}  // namespace
}  // namespace pfsd
