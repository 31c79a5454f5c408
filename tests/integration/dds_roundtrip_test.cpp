// Every message type published and received over real DDS: two participants on UDP loopback
// (no shared memory, intra-process delivery off), each test on its own domain id, with the
// shipped QoS profiles. Conversions from and to core types are applied on both sides, so this
// also checks that what core hands the writer is what the reader hands core.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <limits>
#include <mutex>
#include <optional>
#include <random>

#include "../unit/v2v_test_maps.hpp"
#include "pfs/v2v_codec.hpp"

#include "builtin_interfaces/msg/TimePubSubTypes.h"
#include "nav_msgs/msg/OccupancyGridPubSubTypes.h"
#include "pfs_msgs/msg/DisparityImagePubSubTypes.h"
#include "pfs_msgs/msg/EgoMotionPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapV2VPubSubTypes.h"
#include "pfs_msgs/msg/RadarScanPubSubTypes.h"
#include "pfs_msgs/msg/StatusPubSubTypes.h"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/dds.hpp"
#include "pfsd/dds/msg_bounds.hpp"
#include "pfsd/dds/topics.hpp"
#include "sensor_msgs/msg/LaserScanPubSubTypes.h"

namespace pfsd {
namespace {

using namespace std::chrono_literals;

// Domain ids of this file: 101..120 (other test files use other ranges).
constexpr int kDomainBase = 101;

class DdsRoundTrip : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { dds::load_profiles(PFS_SOURCE_DIR "/config/qos/pfsd_qos.xml"); }

  static dds::ParticipantOptions options(int domain, const char* name, bool flow = false) {
    dds::ParticipantOptions o;
    o.domain_id = domain;
    o.name = name;
    o.transport = dds::Transport::kLoopbackOnly;
    if (flow) o.flow_max_bytes_per_period = 20000;
    return o;
  }

  /// Publishes `sent` until the reader has it (best-effort writers may lose the first samples
  /// while discovery completes) and returns what arrived.
  template <class Msg, class PubSub>
  Msg round_trip(int domain, const char* topic, const char* writer_profile,
                 const char* reader_profile, const Msg& sent, dds::WriterTweaks tweaks = {}) {
    dds::Participant pub(options(domain, "pub", tweaks.use_flow_controller));
    dds::Participant sub(options(domain, "sub"));
    std::mutex m;
    std::condition_variable cv;
    std::optional<Msg> got;
    dds::Reader<Msg, PubSub> reader(sub, topic, reader_profile,
                                    [&](const Msg& msg, const dds::fdds::SampleInfo&) {
                                      std::lock_guard<std::mutex> lock(m);
                                      if (!got) got = msg;
                                      cv.notify_all();
                                    });
    dds::Writer<Msg, PubSub> writer(pub, topic, writer_profile, tweaks);
    EXPECT_TRUE(writer.wait_for_readers(1, 10s)) << "no reader matched on " << topic;
    std::unique_lock<std::mutex> lock(m);
    for (int attempt = 0; attempt < 50 && !got; ++attempt) {
      lock.unlock();
      writer.write(sent);
      lock.lock();
      cv.wait_for(lock, 100ms, [&] { return got.has_value(); });
    }
    if (!got) {
      ADD_FAILURE() << "nothing received on " << topic;
      return Msg();
    }
    return *got;
  }
};

TEST_F(DdsRoundTrip, RadarScan) {
  pfs::RadarScan scan;
  scan.stamp_ns = 1'700'000'000'123'456'789;
  scan.mounting = {3.7, 0.0, 0.5, 0.0, 0.02, 0.1};
  scan.fov_azimuth_rad = 17.0 * M_PI / 180.0;
  scan.fov_elevation_rad = 0.1;
  scan.range_min_m = 0.5;
  scan.range_max_m = 150.0;
  scan.range_accuracy_m = 0.25;
  scan.azimuth_accuracy_rad = 0.005;
  for (int i = 0; i < 64; ++i) {
    scan.detections.push_back({10.0 + i, -0.1 + 0.003 * i, 0.01, -1.5, 5.0});
  }
  pfs_msgs::msg::RadarScan msg;
  to_msg(scan, "radar_front", msg);
  const auto got = round_trip<pfs_msgs::msg::RadarScan, pfs_msgs::msg::RadarScanPubSubType>(
      kDomainBase + 0, topics::kRadarScan, profiles::kSensorRadarWriter,
      profiles::kSensorRadarReader, msg);
  pfs::RadarScan back;
  ASSERT_FALSE(from_msg(got, back).has_value());
  EXPECT_EQ(got.header().frame_id(), "radar_front");
  EXPECT_EQ(back.stamp_ns, scan.stamp_ns);
  ASSERT_EQ(back.detections.size(), scan.detections.size());
  for (std::size_t i = 0; i < scan.detections.size(); ++i) {
    EXPECT_NEAR(back.detections[i].range_m, scan.detections[i].range_m, 1e-5);
    EXPECT_NEAR(back.detections[i].azimuth_rad, scan.detections[i].azimuth_rad, 1e-6);
    EXPECT_NEAR(back.detections[i].range_rate_mps, scan.detections[i].range_rate_mps, 1e-6);
  }
  EXPECT_NEAR(back.mounting.x_m, 3.7, 1e-9);
  EXPECT_NEAR(back.mounting.pitch_rad, 0.02, 1e-9);
  EXPECT_NEAR(back.mounting.yaw_rad, 0.1, 1e-9);
  EXPECT_NEAR(back.fov_azimuth_rad, scan.fov_azimuth_rad, 1e-6);
}

TEST_F(DdsRoundTrip, DisparityImageLargeSampleIsFragmentedAndArrivesWhole) {
  pfs::DisparityImage img;
  img.stamp_ns = 5'000'000'000;
  img.width = 640;
  img.height = 480;
  img.data.resize(img.width * img.height);
  for (std::size_t i = 0; i < img.data.size(); ++i) img.data[i] = static_cast<uint16_t>(i * 7);
  img.fx_px = img.fy_px = 800.0;
  img.cx_px = 320.0;
  img.cy_px = 240.0;
  img.baseline_m = 0.3;
  img.mounting = {1.8, 0.0, 1.3, 0.0, 0.05, 0.0};
  pfs_msgs::msg::DisparityImage msg;
  to_msg(img, "stereo_left", msg);
  const auto got =
      round_trip<pfs_msgs::msg::DisparityImage, pfs_msgs::msg::DisparityImagePubSubType>(
          kDomainBase + 1, topics::kDisparity, profiles::kSensorDisparityWriter,
          profiles::kSensorDisparityReader, msg);
  pfs::DisparityImage back;
  ASSERT_FALSE(from_msg(got, back).has_value());
  EXPECT_EQ(back.width, img.width);
  EXPECT_EQ(back.height, img.height);
  EXPECT_EQ(back.data, img.data);
  EXPECT_NEAR(back.baseline_m, 0.3, 1e-6);
}

TEST_F(DdsRoundTrip, EgoMotion) {
  pfs::EgoMotion ego{123'000'000, 13.9, -0.05, true, 0.4};
  pfs_msgs::msg::EgoMotion msg;
  to_msg(ego, "base_link", msg);
  const auto got = round_trip<pfs_msgs::msg::EgoMotion, pfs_msgs::msg::EgoMotionPubSubType>(
      kDomainBase + 2, topics::kEgoMotion, profiles::kEgoMotionWriter, profiles::kEgoMotionReader,
      msg);
  pfs::EgoMotion back;
  ASSERT_FALSE(from_msg(got, back).has_value());
  EXPECT_EQ(back.stamp_ns, ego.stamp_ns);
  EXPECT_DOUBLE_EQ(back.speed_mps, 13.9);
  EXPECT_DOUBLE_EQ(back.yaw_rate_radps, -0.05);
  EXPECT_TRUE(back.has_acceleration);
  EXPECT_DOUBLE_EQ(back.acceleration_mps2, 0.4);
}

TEST_F(DdsRoundTrip, PfsMapReachesALateJoiner) {
  pfs::PfsMap map;
  map.stamp_ns = 42'000'000'000;
  map.map_pose_in_world = {1000.5, -250.25, 0.3};
  for (int i = 0; i < 70; ++i) {
    const double a = 2 * M_PI * i / 70;
    map.control_points.emplace_back(20 * std::cos(a), 12 * std::sin(a));
    map.attributes.push_back(i % 7 == 0 ? pfs::BoundaryAttribute::kUnknown
                                        : pfs::BoundaryAttribute::kObstacle);
  }
  map.primitives.push_back(pfs::Primitive::circle({3.0, 1.0}, 0.4));
  map.primitives.push_back(pfs::Primitive::rectangle({-5.0, 2.0}, 4.5, 1.8, 0.2));
  pfs::PfsMapParameters params{2.0, 0.16, 1.1, 0.7};
  pfs_msgs::msg::PfsMap msg;
  to_msg(map, params, false, "odom", msg);

  // Transient local: the map is written before the reader exists and still reaches it.
  const int domain = kDomainBase + 3;
  dds::Participant pub(options(domain, "pub"));
  dds::Writer<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType> writer(
      pub, topics::kPfsMap, profiles::kMapWriter);
  ASSERT_TRUE(writer.write(msg));
  dds::Participant sub(options(domain, "sub"));
  std::mutex m;
  std::condition_variable cv;
  std::optional<pfs_msgs::msg::PfsMap> got;
  dds::Reader<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType> reader(
      sub, topics::kPfsMap, profiles::kMapReader,
      [&](const pfs_msgs::msg::PfsMap& s, const dds::fdds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(m);
        got = s;
        cv.notify_all();
      });
  std::unique_lock<std::mutex> lock(m);
  ASSERT_TRUE(cv.wait_for(lock, 10s, [&] { return got.has_value(); }));
  pfs::PfsMap back;
  pfs::PfsMapParameters back_params;
  ASSERT_FALSE(from_msg(*got, back, &back_params).has_value());
  EXPECT_EQ(back.stamp_ns, map.stamp_ns);
  EXPECT_EQ(back.degree, 2);
  ASSERT_EQ(back.control_points.size(), 70u);
  for (std::size_t i = 0; i < 70; ++i) {
    EXPECT_EQ(back.control_points[i], map.control_points[i]);  // full precision: exact
    EXPECT_EQ(back.attributes[i], map.attributes[i]);
  }
  ASSERT_EQ(back.primitives.size(), 2u);
  EXPECT_EQ(back.primitives[1].kind, pfs::Primitive::Kind::kRectangle);
  EXPECT_DOUBLE_EQ(back.primitives[1].length_m, 4.5);
  EXPECT_DOUBLE_EQ(back.map_pose_in_world.x_m, 1000.5);
  EXPECT_FLOAT_EQ(static_cast<float>(back_params.vehicle_radius_m), 1.1f);
}

TEST_F(DdsRoundTrip, V2vSampleThroughTheFlowController) {
  // A real encoded map: the envelope is only the key, everything else travels in the payload.
  std::mt19937_64 rng(11);
  const pfs::PfsMap map = pfs::v2v_test::road_map(rng, pfs::v2v_test::Spacing::kCurvature, 0.02);
  std::vector<std::uint8_t> bytes;
  pfs::V2vEncodeOptions eo;
  eo.max_bytes = bounds::kV2vPayloadBytes;
  pfs::encode_v2v(map, 7, eo, bytes);
  pfs_msgs::msg::PfsMapV2V msg;
  to_msg(7, bytes, msg);
  const auto got = round_trip<pfs_msgs::msg::PfsMapV2V, pfs_msgs::msg::PfsMapV2VPubSubType>(
      kDomainBase + 4, topics::kPfsV2v, profiles::kV2vWriter, profiles::kV2vReader, msg,
      dds::WriterTweaks{true, true});
  EXPECT_EQ(got.payload(), msg.payload());
  pfs::PfsMap back;
  pfs::V2vHeader header;
  ASSERT_FALSE(decode_msg(got, back, header).has_value());
  EXPECT_EQ(header.vehicle_id, 7u);
  EXPECT_EQ(back.stamp_ns, map.stamp_ns);
  EXPECT_NEAR(back.map_pose_in_world.y_m, map.map_pose_in_world.y_m, 1e-3);
  ASSERT_EQ(back.control_points.size(), map.control_points.size());
  const double bound_m = pfs::v2v_max_position_error_m(header.position_step_m) + 1e-9;
  for (std::size_t i = 0; i < back.control_points.size(); ++i)
    EXPECT_LE((back.control_points[i] - map.control_points[i]).norm(), bound_m);
}

TEST_F(DdsRoundTrip, Status) {
  pfs_msgs::msg::Status msg;
  msg.header().stamp(to_msg_time(77'000'000'000));
  msg.vehicle_id(3);
  msg.state(1);
  ASSERT_TRUE(assign_bounded(msg.summary(), "ok: 15.4 Hz map, p50 1.2 ms"));
  pfs_msgs::msg::InputStatus in;
  ASSERT_TRUE(assign_bounded(in.topic(), topics::kRadarScan));
  in.rate_hz(15.4f);
  in.received(100);
  in.accepted(98);
  in.source_clock_off(7);
  in.writer_changes(1);
  pfs_msgs::msg::RejectCount rc;
  ASSERT_TRUE(assign_bounded(rc.reason(), reason_name(RejectReason::kNonFinite)));
  rc.count(2);
  in.rejected().push_back(rc);
  msg.inputs().push_back(in);
  msg.overruns(1);
  msg.latency_ms_p99(4.5f);
  msg.v2v_error_m(0.0152f);
  msg.v2v_above_target(5);
  msg.control_points(54);
  const auto got = round_trip<pfs_msgs::msg::Status, pfs_msgs::msg::StatusPubSubType>(
      kDomainBase + 5, topics::kStatus, profiles::kStatusWriter, profiles::kStatusReader, msg);
  EXPECT_EQ(got.vehicle_id(), 3u);
  EXPECT_EQ(std::string(got.summary().c_str()), "ok: 15.4 Hz map, p50 1.2 ms");
  ASSERT_EQ(got.inputs().size(), 1u);
  EXPECT_EQ(std::string(got.inputs()[0].topic().c_str()), topics::kRadarScan);
  ASSERT_EQ(got.inputs()[0].rejected().size(), 1u);
  EXPECT_EQ(std::string(got.inputs()[0].rejected()[0].reason().c_str()), "non_finite");
  EXPECT_EQ(got.inputs()[0].rejected()[0].count(), 2u);
  EXPECT_EQ(got.inputs()[0].source_clock_off(), 7u);
  EXPECT_EQ(got.inputs()[0].writer_changes(), 1u);
  EXPECT_EQ(got.overruns(), 1u);
  EXPECT_FLOAT_EQ(got.latency_ms_p99(), 4.5f);
  EXPECT_FLOAT_EQ(got.v2v_error_m(), 0.0152f);
  EXPECT_EQ(got.v2v_above_target(), 5u);
  EXPECT_EQ(got.control_points(), 54);
}

TEST_F(DdsRoundTrip, OccupancyGrid) {
  OccupancyGridData grid;
  grid.stamp_ns = 1'000'000'000;
  grid.width = 500;
  grid.height = 500;
  grid.resolution_m = 0.16;
  grid.origin = {-40.0, -40.0, 0.0};
  grid.data.resize(grid.width * grid.height);
  for (std::size_t i = 0; i < grid.data.size(); ++i) {
    grid.data[i] = static_cast<int8_t>(static_cast<int>(i % 102) - 1);
  }
  nav_msgs::msg::OccupancyGrid msg;
  to_msg(grid, "odom", msg);
  const auto got =
      round_trip<nav_msgs::msg::OccupancyGrid, nav_msgs::msg::OccupancyGridPubSubType>(
          kDomainBase + 6, topics::kGrid, profiles::kGridWriter, profiles::kGridReader, msg);
  OccupancyGridData back;
  ASSERT_FALSE(from_msg(got, back).has_value());
  EXPECT_EQ(back.width, 500u);
  EXPECT_EQ(back.data, grid.data);
  EXPECT_NEAR(back.origin.x_m, -40.0, 1e-12);
  EXPECT_NEAR(back.resolution_m, 0.16, 1e-6);
}

TEST_F(DdsRoundTrip, LaserScanWithMoreBeamsThanTheGeneratedDefaultSize) {
  // ranges is unbounded (ROS 2's type): fastddsgen sizes the type for 100 elements, so 1081
  // beams travel only because the history reallocates. REP 117's NaN and +inf survive.
  pfs::LaserScan scan;
  scan.stamp_ns = 1'700'000'000'000'000'001;
  scan.angle_min_rad = -2.35619449f;
  scan.angle_increment_rad = 0.004363323f;
  scan.scan_time_s = 0.025f;
  scan.range_min_m = 0.02f;
  scan.range_max_m = 30.0f;
  for (int i = 0; i < 1081; ++i) scan.ranges_m.push_back(1.0f + 0.02f * static_cast<float>(i));
  scan.ranges_m[7] = std::numeric_limits<float>::quiet_NaN();
  scan.ranges_m[8] = std::numeric_limits<float>::infinity();
  sensor_msgs::msg::LaserScan msg;
  to_msg(scan, "laser_front", msg);
  const auto got = round_trip<sensor_msgs::msg::LaserScan, sensor_msgs::msg::LaserScanPubSubType>(
      kDomainBase + 8, topics::kLaserScan, profiles::kSensorLaserWriter,
      profiles::kSensorLaserReader, msg);
  pfs::LaserScan back;
  ASSERT_FALSE(from_msg(got, back).has_value());
  EXPECT_EQ(got.header().frame_id(), "laser_front");
  EXPECT_EQ(back.stamp_ns, scan.stamp_ns);
  ASSERT_EQ(back.ranges_m.size(), 1081u);
  EXPECT_TRUE(std::isnan(back.ranges_m[7]));
  EXPECT_EQ(back.ranges_m[8], std::numeric_limits<float>::infinity());
  EXPECT_EQ(back.ranges_m[1080], scan.ranges_m[1080]);
  EXPECT_EQ(back.angle_increment_rad, scan.angle_increment_rad);
}

TEST_F(DdsRoundTrip, ASampleOverItsBoundNeverReachesCore) {
  // The generated code does not check the bound of payload (sequence<octet, 188>). Whatever the
  // middleware then does with an oversize sample (Fast DDS refuses it, because its payload pool
  // is sized from the bound; another implementation might deliver it), our own checks stop it on
  // both sides: the writer-side conversion throws and the reader-side check rejects it.
  V2vEnvelope env;
  env.payload.assign(300, 0xAB);
  pfs_msgs::msg::PfsMapV2V msg;
  EXPECT_THROW(to_msg(env, msg), std::invalid_argument);

  msg.vehicle_id(1);
  msg.payload().assign(300, 0xAB);
  V2vEnvelope back;
  const auto rejection = from_msg(msg, back);
  ASSERT_TRUE(rejection.has_value());
  EXPECT_EQ(rejection->reason, RejectReason::kBoundExceeded);
  EXPECT_NE(rejection->detail.find(std::to_string(bounds::kV2vPayloadBytes)), std::string::npos)
      << rejection->detail;

  const int domain = kDomainBase + 7;
  dds::Participant pub(options(domain, "pub", true));
  dds::Participant sub(options(domain, "sub"));
  std::atomic<int> received{0};
  dds::Reader<pfs_msgs::msg::PfsMapV2V, pfs_msgs::msg::PfsMapV2VPubSubType> reader(
      sub, topics::kPfsV2v, profiles::kV2vReader,
      [&](const pfs_msgs::msg::PfsMapV2V& s, const dds::fdds::SampleInfo&) {
        V2vEnvelope e;
        if (!from_msg(s, e).has_value()) received.fetch_add(1);
      });
  dds::Writer<pfs_msgs::msg::PfsMapV2V, pfs_msgs::msg::PfsMapV2VPubSubType> writer(
      pub, topics::kPfsV2v, profiles::kV2vWriter, dds::WriterTweaks{true, true});
  ASSERT_TRUE(writer.wait_for_readers(1, 10s));
  for (int i = 0; i < 5; ++i) {
    writer.write(msg);
    std::this_thread::sleep_for(20ms);
  }
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(received.load(), 0);
}

}  // namespace
}  // namespace pfsd
