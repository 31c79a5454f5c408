// Conversions between core and IDL types: round trips, and every rejection reason.
#include "pfsd/conversions.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "pfsd/msg_bounds.hpp"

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

}  // namespace
}  // namespace pfsd
