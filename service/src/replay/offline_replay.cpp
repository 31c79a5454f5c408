#include "pfsd/replay/offline_replay.hpp"

#include <chrono>
#include <memory>
#include <unordered_map>

#include "pfs/pipeline/map_pipeline.hpp"
#include "pfs_msgs/msg/DisparityImagePubSubTypes.h"
#include "pfs_msgs/msg/EgoMotionPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapV2VPubSubTypes.h"
#include "pfs_msgs/msg/RadarScanPubSubTypes.h"
#include "geometry_msgs/msg/PoseWithCovarianceStampedPubSubTypes.h"
#include "pfsd/daemon/inputs.hpp"
#include "pfsd/daemon/v2v_sender.hpp"
#include "sensor_msgs/msg/LaserScanPubSubTypes.h"
#include "pfsd/dds/cdr.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/topics.hpp"
#include "pfsd/formats/mcap.hpp"
#include "pfsd/formats/recording.hpp"

namespace pfsd {

std::uint64_t OfflineReplayStats::rejected_total() const {
  std::uint64_t n = 0;
  for (const auto& [reason, count] : rejected) n += count;
  return n;
}

namespace {

enum class Kind { kNone, kRadar, kStereo, kEgo, kLaser, kGlobalPose };

/// Owns the measurements the pipeline holds and writes what it makes.
struct Driver : pfs::PipelineSink {
  const DaemonConfig& config;
  pfs::MapPipeline pipeline;
  V2vSender v2v;
  std::unique_ptr<RecordingWriter> out;
  OfflineReplayStats& stats;
  std::unordered_map<const void*, std::unique_ptr<pfs::RadarScan>> radars;
  std::unordered_map<const void*, std::unique_ptr<pfs::DisparityImage>> images;
  std::unordered_map<const void*, std::unique_ptr<pfs::LaserScan>> lasers;
  std::uint64_t now_ns = 0;
  pfs_msgs::msg::PfsMap map_msg;
  RadarGeometryCheck radar_check;  ///< as pfsd's radar input

  Driver(const DaemonConfig& c, const std::string& out_path, OfflineReplayStats& s)
      : config(c), pipeline(pipeline_options(c)), v2v(c), stats(s), radar_check(c.radar) {
    if (!out_path.empty()) out = std::make_unique<RecordingWriter>(out_path);
  }

  void rejected(const pfs::Measurement&, pfs::SampleError e) override {
    ++stats.rejected[pfs::to_string(e)];
  }
  void done(const pfs::Measurement& m) override {
    radars.erase(m.radar);
    images.erase(m.disparity);
    lasers.erase(m.laser);
  }
  void map(const pfs::Measurement&, const pfs::PipelineMap& made) override {
    ++stats.maps;
    const double ms = made.extraction.timing.total_us * 1e-3;
    stats.extraction_ms_sum += ms;
    stats.extraction_ms_max = std::max(stats.extraction_ms_max, ms);
    if (out) {
      to_msg(made.map, map_parameters(config), false, config.service.world_frame_id, map_msg);
      out->write_msg<pfs_msgs::msg::PfsMapPubSubType>(topics::kPfsMap, map_msg, now_ns, now_ns);
    }
    if (config.v2v.enabled && v2v.due(made.map.stamp_ns)) {
      try {
        const pfs_msgs::msg::PfsMapV2V& msg = v2v.encode(made.map, made.shared);
        if (made.shared) ++stats.maps_with_shared_frame;
        if (out)
          out->write_msg<pfs_msgs::msg::PfsMapV2VPubSubType>(topics::kPfsV2v, msg, now_ns, now_ns);
        ++stats.v2v;
        if (const std::optional<int> points = v2v.sent(made.map.stamp_ns, true))
          pipeline.extractor().set_control_points(*points);
      } catch (const std::logic_error&) {
        ++stats.rejected["v2v_encoding_failed"];
      }
    }
    v2v.map_done();
  }

  template <class Msg, class PubSub, class Core>
  bool decode(const mcap::MessageView& m, Msg& msg, Core& core) {
    if (!dds::deserialize<PubSub>(m.data, msg)) {
      ++stats.rejected["cdr_malformed"];
      return false;
    }
    if (const CheckResult r = from_msg(msg, core)) {
      ++stats.rejected[std::string(reason_name(r->reason))];
      return false;
    }
    return true;
  }
};

}  // namespace

OfflineReplayStats replay_offline(const std::string& in, const std::string& out,
                                  const DaemonConfig& config,
                                  const std::function<void(double)>& progress) {
  OfflineReplayStats stats;
  mcap::Reader reader(in);
  stats.truncated = reader.truncated();
  Driver d(config, out, stats);
  std::unordered_map<std::uint16_t, Kind> kinds;
  for (const auto& [id, ch] : reader.channels()) {
    Kind k = Kind::kNone;
    if (ch.message_encoding == "cdr") {
      if (ch.topic == topics::kRadarScan) k = Kind::kRadar;
      if (ch.topic == topics::kDisparity) k = Kind::kStereo;
      if (ch.topic == topics::kEgoMotion) k = Kind::kEgo;
      if (ch.topic == topics::kLaserScan) k = config.laser.enabled ? Kind::kLaser : Kind::kNone;
      if (ch.topic == topics::kGlobalPose)
        k = config.shared_frame.enabled ? Kind::kGlobalPose : Kind::kNone;
    }
    kinds[id] = k;
  }
  std::uint64_t first = 0, last = 0;
  if (const auto& st = reader.statistics()) {
    first = st->message_start_time_ns;
    last = st->message_end_time_ns;
  }
  pfs_msgs::msg::RadarScan radar_msg;
  pfs_msgs::msg::DisparityImage image_msg;
  pfs_msgs::msg::EgoMotion ego_msg;
  sensor_msgs::msg::LaserScan laser_msg;
  geometry_msgs::msg::PoseWithCovarianceStamped global_msg;
  pfs::GlobalPose global;
  pfs::EgoMotion ego;
  std::uint64_t seen_first = 0;
  auto next_progress = std::chrono::steady_clock::now();
  reader.for_each_message(
      [&](const mcap::MessageView& m) {
        ++stats.messages;
        if (seen_first == 0) seen_first = m.log_time_ns;
        d.now_ns = m.log_time_ns;
        const auto now = static_cast<std::int64_t>(m.log_time_ns);
        switch (kinds[m.channel_id]) {
          case Kind::kNone: ++stats.skipped; return true;
          case Kind::kEgo:
            if (d.decode<pfs_msgs::msg::EgoMotion, pfs_msgs::msg::EgoMotionPubSubType>(m, ego_msg, ego)) {
              ++stats.inputs;
              const pfs::SampleError e = d.pipeline.add_ego_motion(ego);
              if (e != pfs::SampleError::kNone) ++stats.rejected[pfs::to_string(e)];
            }
            break;
          case Kind::kGlobalPose:
            // As pfsd: admission's checks, then the fit (after the ego-motion logged before it).
            if (d.decode<geometry_msgs::msg::PoseWithCovarianceStamped,
                         geometry_msgs::msg::PoseWithCovarianceStampedPubSubType>(m, global_msg,
                                                                                  global)) {
              ++stats.inputs;
              pfs::SampleError e = check_global_pose(config.shared_frame,
                                                     global_msg.header().frame_id(), global);
              if (e == pfs::SampleError::kNone) e = d.pipeline.add_global_pose(global);
              if (e != pfs::SampleError::kNone) ++stats.rejected[pfs::to_string(e)];
            }
            break;
          case Kind::kRadar: {
            auto scan = std::make_unique<pfs::RadarScan>();
            if (d.decode<pfs_msgs::msg::RadarScan, pfs_msgs::msg::RadarScanPubSubType>(m, radar_msg, *scan)) {
              ++stats.inputs;
              const pfs::SampleError e = d.radar_check.check(radar_msg.header().frame_id(), *scan);
              if (e != pfs::SampleError::kNone) {
                ++stats.rejected[pfs::to_string(e)];
              } else if (d.pipeline.push(pfs::Measurement::of(*scan, now))) {
                const void* key = scan.get();
                d.radars.emplace(key, std::move(scan));
              } else {
                ++stats.rejected["queue_overflow"];
              }
            }
            break;
          }
          case Kind::kLaser: {
            auto scan = std::make_unique<pfs::LaserScan>();
            if (d.decode<sensor_msgs::msg::LaserScan, sensor_msgs::msg::LaserScanPubSubType>(m, laser_msg, *scan)) {
              ++stats.inputs;
              scan->mounting = config.laser.mounting;  // configured, as in pfsd
              if (d.pipeline.push(pfs::Measurement::of(*scan, now))) {
                const void* key = scan.get();
                d.lasers.emplace(key, std::move(scan));
              } else {
                ++stats.rejected["queue_overflow"];
              }
            }
            break;
          }
          case Kind::kStereo: {
            auto image = std::make_unique<pfs::DisparityImage>();
            if (d.decode<pfs_msgs::msg::DisparityImage, pfs_msgs::msg::DisparityImagePubSubType>(m, image_msg, *image)) {
              ++stats.inputs;
              if (d.pipeline.push(pfs::Measurement::of(*image, now))) {
                const void* key = image.get();
                d.images.emplace(key, std::move(image));
              } else {
                ++stats.rejected["queue_overflow"];
              }
            }
            break;
          }
        }
        d.pipeline.process(now, d);
        if (progress && last > first && std::chrono::steady_clock::now() >= next_progress) {
          progress(static_cast<double>(m.log_time_ns - first) / static_cast<double>(last - first));
          next_progress = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
        }
        last = std::max(last, m.log_time_ns);
        return true;
      },
      mcap::Order::kLogTime);
  // The end of the recording: no more ego-motion will come.
  d.pipeline.flush(static_cast<std::int64_t>(d.now_ns), d);
  if (d.out) d.out->close();
  stats.recording_s = seen_first > 0 ? static_cast<double>(d.now_ns - seen_first) * 1e-9 : 0.0;
  if (progress) progress(1.0);
  return stats;
}

}  // namespace pfsd
