// `pfs convert`: the built binary on the real recordings in tests/fixtures, read back with
// pfsd's MCAP reader and the CDR of the generated types; its exit statuses on bad input.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>

#include "pfs_msgs/msg/EgoMotionPubSubTypes.h"
#include "pfs_msgs/msg/RadarScanPubSubTypes.h"
#include "pfsd/dds/cdr.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/topics.hpp"
#include "pfsd/formats/carmen.hpp"
#include "pfsd/formats/comma2k19.hpp"
#include "pfsd/formats/idl_schema.hpp"
#include "pfsd/formats/mcap.hpp"
#include "sensor_msgs/msg/LaserScanPubSubTypes.h"
#include "test_files.hpp"

namespace pfsd {
namespace {

using pfsd::testing::read_file;
using pfsd::testing::TempDir;

const std::string kPfs = PFS_BINARY_DIR "/service/pfs";
const std::string kComma = PFS_FIXTURE_DIR "/comma2k19";
const std::string kFr079 = PFS_FIXTURE_DIR "/fr079/fr079_excerpt.clf.bz2";

struct PfsRun {
  int status = -1;
  std::string err;
};

PfsRun pfs(const TempDir& dir, const std::string& args) {
  const std::string err = dir.file("stderr.txt");
  const std::string cmd = "'" + kPfs + "' " + args + " >/dev/null 2>'" + err + "'";
  const int rc = std::system(cmd.c_str());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, read_file(err)};
}

TEST(CliConvert, Comma2k19ToMcapAndBack) {
  TempDir dir;
  const std::string out = dir.file("c.mcap");
  const PfsRun r = pfs(dir, "convert comma2k19 '" + kComma + "' '" + out + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("1200 scans with 10100 tracks"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("IMU vertical axis z"), std::string::npos) << r.err;

  RecordedInputs direct;
  comma2k19::convert(kComma, comma2k19::Options{}, direct);

  mcap::Reader reader(out);
  std::map<std::string, std::uint16_t> channel_of;
  for (const auto& [id, c] : reader.channels()) {
    EXPECT_EQ(c.message_encoding, "cdr");
    const mcap::Schema& s = reader.schemas().at(c.schema_id);
    EXPECT_EQ(s.encoding, "ros2idl");
    const std::string text(s.data.begin(), s.data.end());
    EXPECT_EQ(text, idl::ros2idl_schema(s.name));
    EXPECT_NE(text.find("IDL: std_msgs/msg/Header"), std::string::npos) << s.name;
    channel_of[c.topic] = id;
  }
  ASSERT_EQ(channel_of.size(), 2u);
  ASSERT_TRUE(channel_of.count(topics::kRadarScan));
  ASSERT_TRUE(channel_of.count(topics::kEgoMotion));
  EXPECT_EQ(
      reader.schemas().at(reader.channels().at(channel_of[topics::kRadarScan]).schema_id).name,
      "pfs_msgs/msg/RadarScan");

  std::size_t radar = 0, ego = 0;
  std::uint64_t last_log_time = 0;
  reader.for_each_message([&](const mcap::MessageView& m) {
    EXPECT_GE(m.log_time_ns, last_log_time);  // written in log-time order
    last_log_time = m.log_time_ns;
    if (m.channel_id == channel_of[topics::kRadarScan]) {
      pfs_msgs::msg::RadarScan msg;
      EXPECT_TRUE(dds::deserialize<pfs_msgs::msg::RadarScanPubSubType>(m.data, msg));
      pfs::RadarScan scan;
      EXPECT_FALSE(from_msg(msg, scan).has_value());
      const pfs::RadarScan& want = direct.radar_scans.at(radar).value;
      EXPECT_EQ(scan.stamp_ns, want.stamp_ns);
      EXPECT_EQ(m.publish_time_ns, static_cast<std::uint64_t>(want.stamp_ns));
      EXPECT_EQ(m.log_time_ns, static_cast<std::uint64_t>(direct.radar_scans[radar].log_time_ns));
      EXPECT_EQ(msg.header().frame_id(), "radar");
      EXPECT_EQ(scan.detections.size(), want.detections.size());
      if (!scan.detections.empty()) {
        EXPECT_NEAR(scan.detections[0].range_m, want.detections[0].range_m, 1e-4);  // float
        EXPECT_NEAR(scan.detections[0].range_rate_mps, want.detections[0].range_rate_mps, 1e-5);
      }
      EXPECT_NEAR(scan.mounting.x_m, 3.6, 1e-6);
      ++radar;
    } else {
      pfs_msgs::msg::EgoMotion msg;
      EXPECT_TRUE(dds::deserialize<pfs_msgs::msg::EgoMotionPubSubType>(m.data, msg));
      pfs::EgoMotion e;
      EXPECT_FALSE(from_msg(msg, e).has_value());
      const pfs::EgoMotion& want = direct.ego.at(ego).value;
      EXPECT_EQ(e.stamp_ns, want.stamp_ns);
      EXPECT_NEAR(e.speed_mps, want.speed_mps, 1e-5);
      EXPECT_NEAR(e.yaw_rate_radps, want.yaw_rate_radps, 1e-6);
      ++ego;
    }
    return true;
  });
  EXPECT_EQ(radar, 1200u);
  EXPECT_EQ(ego, 4972u);
}

TEST(CliConvert, CarmenToMcapAndBack) {
  TempDir dir;
  const std::string out = dir.file("fr079.mcap");
  const PfsRun r =
      pfs(dir, "convert carmen '" + kFr079 + "' '" + out + "' --laser-frame front_laser");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("500 scans"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("laser at x -0.040"), std::string::npos) << r.err;

  RecordedInputs direct;
  carmen::convert(kFr079, carmen::Options{}, direct);
  mcap::Reader reader(out);
  std::map<std::string, std::uint16_t> channel_of;
  for (const auto& [id, c] : reader.channels()) channel_of[c.topic] = id;
  ASSERT_EQ(channel_of.size(), 2u);
  ASSERT_TRUE(channel_of.count(topics::kLaserScan));
  EXPECT_EQ(
      reader.schemas().at(reader.channels().at(channel_of[topics::kLaserScan]).schema_id).name,
      "sensor_msgs/msg/LaserScan");
  std::size_t laser = 0, ego = 0;
  reader.for_each_message([&](const mcap::MessageView& m) {
    if (m.channel_id == channel_of[topics::kLaserScan]) {
      sensor_msgs::msg::LaserScan msg;
      EXPECT_TRUE(dds::deserialize<sensor_msgs::msg::LaserScanPubSubType>(m.data, msg));
      pfs::LaserScan scan;
      EXPECT_FALSE(from_msg(msg, scan).has_value());
      const pfs::LaserScan& want = direct.laser_scans.at(laser).value;
      EXPECT_EQ(msg.header().frame_id(), "front_laser");
      EXPECT_EQ(scan.stamp_ns, want.stamp_ns);
      EXPECT_EQ(scan.ranges_m.size(), 360u);
      EXPECT_NEAR(scan.angle_min_rad, -M_PI / 2, 1e-6);
      EXPECT_EQ(scan.ranges_m[100], want.ranges_m[100]);
      ++laser;
    } else {
      ++ego;
    }
    return true;
  });
  EXPECT_EQ(laser, 500u);
  EXPECT_EQ(ego, direct.ego.size());
}

TEST(CliConvert, BadInputIsExit2NamingFileAndLine) {
  TempDir dir;
  for (const char* f : {"can_radar.csv", "imu_accelerometer.csv", "imu_gyro.csv"})
    std::filesystem::copy_file(kComma + "/" + f, dir.path() / "seg" / f,
                               (std::filesystem::create_directories(dir.path() / "seg"),
                                std::filesystem::copy_options::overwrite_existing));
  dir.write("seg/can_speed.csv", "t_s,speed_mps\n46408.6,8.0\n46408.7,fast\n");
  const std::string out = dir.file("c.mcap");
  PfsRun r = pfs(dir, "convert comma2k19 '" + dir.file("seg") + "' '" + out + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("can_speed.csv:3: column speed_mps: not a number: 'fast'"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));  // no half recording left behind

  dir.write("bad.clf", "ODOM 0 0 0 0 0 0 1.0 h 0\nFLASER 2 1.0\n");
  r = pfs(dir, "convert carmen '" + dir.file("bad.clf") + "' '" + out + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("bad.clf:2: FLASER with 2 beams"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));

  r = pfs(dir, "convert comma2k19 '" + dir.file("nothing") + "' '" + out + "'");
  EXPECT_EQ(r.status, 2) << r.err;
  r = pfs(dir, "convert carmen '" + dir.file("bad.clf") + "' '" + out + "' --scan-rate 0");
  EXPECT_EQ(r.status, 2) << r.err;
}

}  // namespace
}  // namespace pfsd
