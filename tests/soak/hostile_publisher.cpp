// A hostile publisher for the soak test (tests/soak/soak.sh, docs/security.md): beside a valid
// stream it sends, round robin at --rate samples a second, the kinds of malformed and absurd
// samples the hostile-inputs review sent (issue #18), on pfsd's input topics and on V2V, and at
// the end prints how many of each kind it wrote as one JSON line.
//
//   hostile_publisher --domain D --v2v-domain V --transport loopback --rate 20 --duration 300
//                     --vehicle-id 1
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "pfs_msgs/msg/DisparityImagePubSubTypes.h"
#include "pfs_msgs/msg/EgoMotionPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapV2VPubSubTypes.h"
#include "pfs_msgs/msg/RadarScanPubSubTypes.h"
#include "pfsd/cli/cli_common.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/dds.hpp"
#include "pfsd/dds/raw_io.hpp"
#include "pfsd/dds/topic_table.hpp"
#include "pfsd/dds/topics.hpp"

namespace pfsd {
namespace {

std::int64_t wall_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

pfs::RadarScan plausible_scan(std::int64_t stamp) {
  pfs::RadarScan s;
  s.stamp_ns = stamp;
  s.mounting.x_m = 3.7;
  s.mounting.z_m = 0.5;
  s.fov_azimuth_rad = 0.25;  // within front_far's 17 deg: only the attack of each kind is wrong
  s.fov_elevation_rad = 0.1;
  s.range_min_m = 0.5;
  s.range_max_m = 150.0;
  s.range_accuracy_m = 0.1;
  s.azimuth_accuracy_rad = 0.005;
  for (int i = 0; i < 32; ++i) {
    pfs::RadarDetection d;
    d.range_m = 10.0 + i;
    d.azimuth_rad = -0.1 + 0.2 * i / 31.0;
    s.detections.push_back(d);
  }
  return s;
}

int run(int argc, char** argv) {
  CLI::App app{"hostile samples for the soak test"};
  cli::DdsCliOptions dds_opt;
  dds_opt.add_to(app);
  int v2v_domain = 0;
  double rate = 20.0, duration_s = 60.0;
  std::uint32_t vehicle_id = 1;
  app.add_option("--v2v-domain", v2v_domain, "DDS domain of V2V");
  app.add_option("--rate", rate, "hostile samples a second, all kinds together");
  app.add_option("--duration", duration_s, "seconds");
  app.add_option("--vehicle-id", vehicle_id, "the target's vehicle id (forged on V2V)");
  CLI11_PARSE(app, argc, argv);
  cli::install_stop_handler();
  dds_opt.load();

  dds::Participant participant(dds_opt.participant("hostile"));
  dds::ParticipantOptions vo = dds_opt.participant("hostile.v2v");
  vo.domain_id = v2v_domain;
  dds::Participant v2v_participant(vo);
  dds::Writer<pfs_msgs::msg::RadarScan, pfs_msgs::msg::RadarScanPubSubType> radar(
      participant, topics::kRadarScan, profiles::kSensorRadarWriter);
  dds::Writer<pfs_msgs::msg::EgoMotion, pfs_msgs::msg::EgoMotionPubSubType> ego(
      participant, topics::kEgoMotion, profiles::kEgoMotionWriter);
  dds::Writer<pfs_msgs::msg::DisparityImage, pfs_msgs::msg::DisparityImagePubSubType> disparity(
      participant, topics::kDisparity, profiles::kSensorDisparityWriter);
  dds::Writer<pfs_msgs::msg::PfsMapV2V, pfs_msgs::msg::PfsMapV2VPubSubType> v2v(
      v2v_participant, topics::kPfsV2v, profiles::kV2vWriter);
  // Bytes that are no CDR sample at all, under the radar and ego-motion types (what the typed
  // readers' generated deserialisation gets: a bad encapsulation, truncated data). On a
  // participant of their own: a participant keeps one type per topic, and the typed writers'
  // topics above carry the generated type, not the raw one.
  dds::Participant raw_participant(dds_opt.participant("hostile.raw"));
  dds::RawWriter radar_raw(raw_participant, *topics::find(topics::kRadarScan));
  dds::RawWriter ego_raw(raw_participant, *topics::find(topics::kEgoMotion));

  std::mt19937 rng(7);
  std::map<std::string, std::uint64_t> sent;
  pfs_msgs::msg::RadarScan radar_msg;
  pfs_msgs::msg::EgoMotion ego_msg;
  pfs_msgs::msg::DisparityImage image_msg;
  pfs_msgs::msg::PfsMapV2V v2v_msg;
  const std::vector<std::string> kinds = {"radar_nan",  "radar_accuracy", "radar_wide",
                                          "ego_future", "ego_absurd",     "disparity_mismatch",
                                          "v2v_garbage", "v2v_own_id",   "raw_junk"};
  const auto period = std::chrono::duration<double>(1.0 / std::max(rate, 0.1));
  const auto start = std::chrono::steady_clock::now();
  auto next = start;
  for (std::size_t i = 0; !cli::stop_requested(); ++i) {
    if (std::chrono::steady_clock::now() - start > std::chrono::duration<double>(duration_s)) break;
    const std::string& kind = kinds[i % kinds.size()];
    const std::int64_t now = wall_now_ns();
    bool ok = false;
    if (kind.rfind("radar", 0) == 0) {
      pfs::RadarScan s = plausible_scan(now);
      if (kind == "radar_nan") s.detections[3].range_m = std::numeric_limits<double>::quiet_NaN();
      if (kind == "radar_accuracy") {
        s.range_accuracy_m = 100.0;
        s.azimuth_accuracy_rad = 3.0;
      }
      if (kind == "radar_wide") {  // the front radar claiming 360 deg and 1000 m, seeing nothing
        s.fov_azimuth_rad = 2.0 * M_PI;
        s.range_max_m = 1000.0;
        s.detections.clear();
      }
      to_msg(s, "front_far", radar_msg);
      ok = radar.write(radar_msg);
    } else if (kind.rfind("ego", 0) == 0) {
      pfs::EgoMotion e;
      e.stamp_ns = kind == "ego_future" ? now + 3'600'000'000'000 : now;
      e.speed_mps = kind == "ego_absurd" ? 1e6 : 8.0;
      to_msg(e, "base_link", ego_msg);
      ok = ego.write(ego_msg);
    } else if (kind == "disparity_mismatch") {
      pfs::DisparityImage im;
      im.stamp_ns = now;
      im.width = 640;
      im.height = 480;
      im.data.assign(100, 1000);  // not width x height
      im.fx_px = im.fy_px = 700.0;
      im.cx_px = 320.0;
      im.cy_px = 240.0;
      im.baseline_m = 0.5;
      to_msg(im, "stereo", image_msg);
      ok = disparity.write(image_msg);
    } else if (kind == "raw_junk") {
      dds::RawSample junk;
      junk.bytes.resize(4 + rng() % 60);
      for (auto& b : junk.bytes) b = static_cast<std::uint8_t>(rng());
      if (rng() % 2 == 0) {  // a valid encapsulation (CDR little endian), truncated data
        junk.bytes[0] = 0;
        junk.bytes[1] = 1;
      }
      ok = (rng() % 2 == 0 ? radar_raw : ego_raw).write(junk);
    } else {
      std::vector<std::uint8_t> junk(20 + rng() % 160);
      for (auto& b : junk) b = static_cast<std::uint8_t>(rng());
      const std::uint32_t id = kind == "v2v_own_id" ? vehicle_id : 1000u + static_cast<std::uint32_t>(rng() % 50);
      to_msg(id, junk, v2v_msg);
      ok = v2v.write(v2v_msg);
    }
    if (ok) ++sent[kind];
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::this_thread::sleep_until(next);
  }
  std::printf("{\"sent\": {");
  bool first = true;
  for (const auto& [k, n] : sent) {
    std::printf("%s\"%s\": %llu", first ? "" : ", ", k.c_str(), static_cast<unsigned long long>(n));
    first = false;
  }
  std::printf("}}\n");
  return 0;
}

}  // namespace
}  // namespace pfsd

int main(int argc, char** argv) { return pfsd::run(argc, argv); }
