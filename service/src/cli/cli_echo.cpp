// `pfs echo TOPIC`: subscribes to one of pfsd's topics and prints every sample as a JSON line.
#include <atomic>
#include <cmath>
#include <type_traits>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include "nav_msgs/msg/OccupancyGridPubSubTypes.h"
#include "pfs/v2v_codec.hpp"
#include "pfs_msgs/msg/DisparityImagePubSubTypes.h"
#include "pfs_msgs/msg/EgoMotionPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapV2VPubSubTypes.h"
#include "pfs_msgs/msg/RadarScanPubSubTypes.h"
#include "pfs_msgs/msg/StatusPubSubTypes.h"
#include "pfsd/cli/cli.hpp"
#include "pfsd/cli/cli_common.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/dds.hpp"
#include "pfsd/formats/map_json.hpp"
#include "pfsd/dds/topics.hpp"

namespace pfsd::cli {
namespace {

/// A JSON object written field by field.
class Json {
 public:
  Json() { s_.precision(10); }
  template <class T>
  Json& num(const char* key, T v) {
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(static_cast<double>(v))) {
        field(key) << "null";
        return *this;
      }
    }
    field(key) << v;
    return *this;
  }
  Json& str(const char* key, std::string_view v) {
    std::ostream& o = field(key);
    o << '"';
    for (char c : v) {
      if (c == '"' || c == '\\') {
        o << '\\' << c;
      } else if (static_cast<unsigned char>(c) < 0x20) {
        char buf[8];
        std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
        o << buf;
      } else {
        o << c;
      }
    }
    o << '"';
    return *this;
  }
  Json& boolean(const char* key, bool v) {
    field(key) << (v ? "true" : "false");
    return *this;
  }
  Json& raw(const char* key, const std::string& json) {
    field(key) << json;
    return *this;
  }
  std::string done() {
    s_ << (first_ ? "{}" : "}");
    return s_.str();
  }

 private:
  std::ostream& field(const char* key) {
    s_ << (first_ ? "{" : ", ") << '"' << key << "\": ";
    first_ = false;
    return s_;
  }
  std::ostringstream s_;
  bool first_ = true;
};

// Maps print as map_json.cpp writes them (one line), the format of `pfs extract --json`.
std::string map_json(const pfs::PfsMap& map) { return map_to_json_line(map); }

std::string to_json(const pfs_msgs::msg::PfsMap& msg) {
  pfs::PfsMap map;
  if (auto r = from_msg(msg, map)) {
    return Json().str("rejected", reason_name(r->reason)).str("detail", r->detail).done();
  }
  std::string j = map_json(map);
  j.pop_back();
  return j + ", \"inputs_stale\": " + (msg.inputs_stale() ? "true" : "false") + "}";
}

// The envelope is only the key; stamp, reference pose and step come from the decoded payload.
std::string to_json(const pfs_msgs::msg::PfsMapV2V& msg) {
  Json j;
  j.num("vehicle_id", msg.vehicle_id()).num("payload_bytes", msg.payload().size());
  pfs::PfsMap map;
  pfs::V2vHeader header;
  if (auto r = decode_msg(msg, map, header)) {
    return j.str("rejected", reason_name(r->reason)).str("detail", r->detail).done();
  }
  j.num("stamp_ns", header.stamp_ns).num("position_step_m", header.position_step_m);
  j.num("max_position_error_m", pfs::v2v_max_position_error_m(header.position_step_m));
  j.num("max_error_m", header.max_error_m);  // achieved curve / primitive error (format 3)
  return j.raw("map", map_json(map)).done();
}

std::string to_json(const pfs_msgs::msg::Status& msg) {
  Json j;
  pfs::StampNs stamp = 0;
  from_msg_time(msg.header().stamp(), stamp);
  j.num("stamp_ns", stamp).num("vehicle_id", msg.vehicle_id()).num("state", int{msg.state()});
  j.str("summary", msg.summary().c_str());
  std::string inputs = "[";
  for (std::size_t i = 0; i < msg.inputs().size(); ++i) {
    const auto& in = msg.inputs()[i];
    Json k;
    k.str("topic", in.topic().c_str()).num("rate_hz", in.rate_hz()).num("received", in.received());
    k.num("accepted", in.accepted()).boolean("stale", in.stale()).num("age_s", in.age_s());
    std::string rej = "{";
    for (std::size_t r = 0; r < in.rejected().size(); ++r) {
      rej += (r ? ", \"" : "\"") + std::string(in.rejected()[r].reason().c_str()) +
             "\": " + std::to_string(in.rejected()[r].count());
    }
    k.raw("rejected", rej + "}");
    inputs += (i ? ", " : "") + k.done();
  }
  j.raw("inputs", inputs + "]");
  j.num("cycles", msg.cycles()).num("overruns", msg.overruns());
  j.num("pipeline_ms_p50", msg.pipeline_ms_p50()).num("pipeline_ms_p99", msg.pipeline_ms_p99());
  j.num("latency_ms_p50", msg.latency_ms_p50()).num("latency_ms_p99", msg.latency_ms_p99());
  j.num("map_rate_hz", msg.map_rate_hz()).num("maps_published", msg.maps_published());
  j.num("v2v_published", msg.v2v_published()).num("v2v_bytes_per_s", msg.v2v_bytes_per_s());
  j.num("v2v_sample_bytes", msg.v2v_sample_bytes()).num("v2v_error_m", msg.v2v_error_m());
  j.num("v2v_above_target", msg.v2v_above_target()).num("control_points", msg.control_points());
  return j.done();
}

std::string to_json(const pfs_msgs::msg::RadarScan& msg) {
  pfs::RadarScan scan;
  if (auto r = from_msg(msg, scan)) {
    return Json().str("rejected", reason_name(r->reason)).str("detail", r->detail).done();
  }
  Json j;
  j.num("stamp_ns", scan.stamp_ns).str("frame_id", msg.header().frame_id());
  j.num("fov_azimuth_rad", scan.fov_azimuth_rad).num("range_max_m", scan.range_max_m);
  std::ostringstream d;
  d << '[';
  for (std::size_t i = 0; i < scan.detections.size(); ++i) {
    const auto& x = scan.detections[i];
    d << (i ? ", " : "") << '[' << x.range_m << ", " << x.azimuth_rad << ", " << x.range_rate_mps
      << ']';
  }
  d << ']';
  return j.raw("detections_range_azimuth_rate", d.str()).done();
}

std::string to_json(const pfs_msgs::msg::DisparityImage& msg) {
  pfs::DisparityImage img;
  if (auto r = from_msg(msg, img)) {
    return Json().str("rejected", reason_name(r->reason)).str("detail", r->detail).done();
  }
  std::size_t valid = 0;
  for (auto v : img.data) valid += v != img.invalid_value;
  Json j;
  j.num("stamp_ns", img.stamp_ns).str("frame_id", msg.header().frame_id());
  j.num("width", img.width).num("height", img.height).num("valid_pixels", valid);
  return j.num("fx", img.fx_px).num("baseline_m", img.baseline_m).done();
}

std::string to_json(const pfs_msgs::msg::EgoMotion& msg) {
  pfs::EgoMotion e;
  if (auto r = from_msg(msg, e)) {
    return Json().str("rejected", reason_name(r->reason)).str("detail", r->detail).done();
  }
  return Json()
      .num("stamp_ns", e.stamp_ns)
      .num("speed_mps", e.speed_mps)
      .num("yaw_rate_radps", e.yaw_rate_radps)
      .done();
}

std::string to_json(const nav_msgs::msg::OccupancyGrid& msg) {
  OccupancyGridData g;
  if (auto r = from_msg(msg, g)) {
    return Json().str("rejected", reason_name(r->reason)).str("detail", r->detail).done();
  }
  std::size_t known = 0, occupied = 0;
  for (auto v : g.data) {
    known += v >= 0;
    occupied += v >= 65;
  }
  return Json()
      .num("stamp_ns", g.stamp_ns)
      .num("width", g.width)
      .num("height", g.height)
      .num("resolution_m", g.resolution_m)
      .raw("origin", "[" + std::to_string(g.origin.x_m) + ", " + std::to_string(g.origin.y_m) + "]")
      .num("known_cells", known)
      .num("occupied_cells", occupied)
      .done();
}

template <class Msg, class PubSub>
int echo(const DdsCliOptions& o, const char* topic, const char* profile, int count,
         double timeout_s) {
  dds::Participant participant(o.participant("pfs.echo"));
  std::mutex out_mutex;
  std::atomic<int> printed{0};
  dds::Reader<Msg, PubSub> reader(participant, topic, profile,
                                  [&](const Msg& msg, const dds::fdds::SampleInfo&) {
                                    const std::string line = to_json(msg);
                                    std::lock_guard<std::mutex> lock(out_mutex);
                                    if (count > 0 && printed.load() >= count) return;
                                    std::cout << line << std::endl;
                                    printed.fetch_add(1);
                                  });
  const auto start = std::chrono::steady_clock::now();
  while (!stop_requested() && (count <= 0 || printed.load() < count)) {
    if (timeout_s > 0 && std::chrono::steady_clock::now() - start >
                             std::chrono::duration<double>(timeout_s)) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (count > 0 && printed.load() < count) {
    std::cerr << "pfs echo: " << printed.load() << " of " << count << " samples received on "
              << topic << " before the timeout\n";
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace

void add_echo_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<DdsCliOptions>();
  auto topic = std::make_shared<std::string>();
  auto count = std::make_shared<int>(0);
  auto timeout = std::make_shared<double>(0.0);
  CLI::App* sub = app.add_subcommand("echo", "Print the samples of a pfsd topic as JSON lines");
  sub->add_option("topic", *topic,
                  "topic: rt/pfs/map, rt/pfs/v2v, rt/pfs/status, rt/pfs/grid, "
                  "rt/sensors/radar/scan, rt/sensors/stereo/disparity, rt/vehicle/ego_motion "
                  "(the rt/ prefix may be left out)")
      ->required();
  sub->add_option("-n,--count", *count, "exit after this many samples (0 = until Ctrl-C)");
  sub->add_option("-t,--timeout", *timeout, "give up after this many seconds (0 = never)");
  opts->add_to(*sub);
  sub->callback([opts, topic, count, timeout, &exit_code] {
    install_stop_handler();
    std::string t = *topic;
    if (t.rfind("rt/", 0) != 0) t = "rt/" + (t.rfind('/', 0) == 0 ? t.substr(1) : t);
    opts->load();
    if (t == topics::kPfsMap) {
      exit_code = echo<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType>(
          *opts, topics::kPfsMap, profiles::kMapReader, *count, *timeout);
    } else if (t == topics::kPfsV2v) {
      exit_code = echo<pfs_msgs::msg::PfsMapV2V, pfs_msgs::msg::PfsMapV2VPubSubType>(
          *opts, topics::kPfsV2v, profiles::kV2vReader, *count, *timeout);
    } else if (t == topics::kStatus) {
      exit_code = echo<pfs_msgs::msg::Status, pfs_msgs::msg::StatusPubSubType>(
          *opts, topics::kStatus, profiles::kStatusReader, *count, *timeout);
    } else if (t == topics::kGrid) {
      exit_code = echo<nav_msgs::msg::OccupancyGrid, nav_msgs::msg::OccupancyGridPubSubType>(
          *opts, topics::kGrid, profiles::kGridReader, *count, *timeout);
    } else if (t == topics::kRadarScan) {
      exit_code = echo<pfs_msgs::msg::RadarScan, pfs_msgs::msg::RadarScanPubSubType>(
          *opts, topics::kRadarScan, profiles::kSensorRadarReader, *count, *timeout);
    } else if (t == topics::kDisparity) {
      exit_code = echo<pfs_msgs::msg::DisparityImage, pfs_msgs::msg::DisparityImagePubSubType>(
          *opts, topics::kDisparity, profiles::kSensorDisparityReader, *count, *timeout);
    } else if (t == topics::kEgoMotion) {
      exit_code = echo<pfs_msgs::msg::EgoMotion, pfs_msgs::msg::EgoMotionPubSubType>(
          *opts, topics::kEgoMotion, profiles::kEgoMotionReader, *count, *timeout);
    } else {
      std::cerr << "pfs echo: unknown topic '" << *topic << "'\n";
      exit_code = kExitConfigError;
    }
  });
}

}  // namespace pfsd::cli
