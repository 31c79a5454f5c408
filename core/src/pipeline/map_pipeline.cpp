#include "pfs/pipeline/map_pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pfs {

const char* to_string(Sensor sensor) {
  switch (sensor) {
    case Sensor::kRadar: return "radar";
    case Sensor::kLaser: return "laser";
    case Sensor::kStereo: return "stereo";
  }
  return "unknown";
}

const char* to_string(MapSkip skip) {
  switch (skip) {
    case MapSkip::kStampNotAfterLastMap: return "stamp_not_after_last_map";
    case MapSkip::kRateLimit: return "map_rate_limit";
    case MapSkip::kCount: break;
  }
  return "unknown";
}

Sensor Measurement::sensor() const {
  if (radar != nullptr) return Sensor::kRadar;
  if (laser != nullptr) return Sensor::kLaser;
  return Sensor::kStereo;
}

StampNs Measurement::stamp_ns() const {
  if (radar != nullptr) return radar->stamp_ns;
  if (laser != nullptr) return laser->stamp_ns;
  return disparity->stamp_ns;
}

void MapPipelineOptions::validate() const {
  mapping.validate();
  if (!(max_ego_wait_s >= 0.0) || !std::isfinite(max_ego_wait_s))
    throw std::invalid_argument("max_ego_wait_s must be finite and >= 0");
  if (!(scan_timeout_s >= 0.0) || !std::isfinite(scan_timeout_s))
    throw std::invalid_argument("scan_timeout_s must be finite and >= 0");
  if (max_pending == 0 || max_pending > 100000)
    throw std::invalid_argument("max_pending must be within 1..100000");
  if (!(max_map_rate_hz >= 0.0) || !std::isfinite(max_map_rate_hz))
    throw std::invalid_argument("max_map_rate_hz must be finite and >= 0");
  shared_frame.validate();
}

namespace {
const MapPipelineOptions& validated(const MapPipelineOptions& o) {
  o.validate();
  return o;
}
}  // namespace

MapPipeline::MapPipeline(const MapPipelineOptions& options)
    : options_(validated(options)),
      mapper_(options_.mapping),
      extractor_(options_.extractor),
      shared_frame_(options_.shared_frame) {
  pending_.reserve(options_.max_pending);
  // 1 ms of slack, so that a 100 Hz limit does not skip a map stamped 9.999 ms after the last.
  constexpr std::int64_t kRateSlackNs = 1'000'000;
  if (options_.max_map_rate_hz > 0.0) {
    min_map_interval_ns_ = std::max<std::int64_t>(
        0, static_cast<std::int64_t>(std::llround(1e9 / options_.max_map_rate_hz)) - kRateSlackNs);
  }
  map_out_.control_points.reserve(static_cast<std::size_t>(options_.extractor.control_points));
  map_out_.attributes.reserve(static_cast<std::size_t>(options_.extractor.control_points));
  map_out_.primitives.reserve(16);
}

SampleError MapPipeline::add_ego_motion(const EgoMotion& sample, std::optional<StampNs> now_ns) {
  return mapper_.add_ego_motion(sample, now_ns);
}

SampleError MapPipeline::add_global_pose(const GlobalPose& sample,
                                         std::optional<StampNs> now_ns) {
  if (now_ns && seconds_between(*now_ns, sample.stamp_ns) >
                    options_.mapping.ego_motion.max_future_s) {
    return SampleError::kStampInFuture;
  }
  const EgoPoseResult odom = mapper_.ego_motion().pose_at(sample.stamp_ns);
  if (!odom.ok()) return odom.error;
  return shared_frame_.add(sample, odom.pose_in_world);
}

std::optional<SharedPlacement> MapPipeline::shared_placement(StampNs stamp_ns,
                                                             const Pose2& map_pose_in_world) const {
  const std::optional<SharedFrameEstimate>& e = shared_frame_.estimate();
  if (!e) return std::nullopt;
  const double age_s = std::abs(seconds_between(e->stamp_ns, stamp_ns));
  if (age_s > options_.shared_frame.max_age_s) return std::nullopt;
  SharedPlacement p;
  p.map_pose_in_shared = e->shared_from_odom.compose(map_pose_in_world);
  p.sigma_position_m = shared_frame_.sigma_position_at(map_pose_in_world.position());
  p.sigma_yaw_rad = e->sigma_yaw_rad;
  p.age_s = age_s;
  return p;
}

bool MapPipeline::push(const Measurement& m) {
  if (pending_.size() >= options_.max_pending) return false;
  pending_.push_back(m);
  return true;
}

bool MapPipeline::ready(const Measurement& m, std::int64_t now_ns) const {
  const EgoMotionBuffer& ego = mapper_.ego_motion();
  const StampNs stamp = m.stamp_ns();
  if (ego.covers(stamp) || (!ego.empty() && stamp < ego.oldest_stamp_ns())) return true;
  return seconds_between(m.arrival_ns, now_ns) > options_.max_ego_wait_s;
}

bool MapPipeline::map_due(Sensor sensor, std::int64_t now_ns) const {
  if (sensor != Sensor::kStereo) return true;
  // An image makes a map only while the scans that normally do are silent.
  return !last_scan_inserted_ns_ ||
         seconds_between(*last_scan_inserted_ns_, now_ns) > options_.scan_timeout_s;
}

bool MapPipeline::extraction_due(const Measurement& m, PipelineSink& sink) {
  const StampNs stamp = m.stamp_ns();
  std::optional<StampNs>& last = last_extraction_stamp_ns_;
  // A last stamp newer than anything the ego-motion history can place belongs to a history that
  // has since restarted (a looped replay went back in time): the order starts again, as the
  // mapper's recentring does (GridMapper::prepare).
  const EgoMotionBuffer& ego = mapper_.ego_motion();
  if (last && *last > ego.latest_stamp_ns() && !ego.covers(*last)) last.reset();
  if (!last) return true;
  MapSkip why = MapSkip::kCount;
  if (stamp <= *last) {
    why = MapSkip::kStampNotAfterLastMap;
  } else if (min_map_interval_ns_ > 0 && stamp - *last < min_map_interval_ns_) {
    why = MapSkip::kRateLimit;
  } else {
    return true;
  }
  ++skipped_[static_cast<std::size_t>(why)];
  sink.map_skipped(m, why);
  return false;
}

int MapPipeline::process(std::int64_t now_ns, PipelineSink& sink) {
  return run(now_ns, false, sink);
}

int MapPipeline::flush(std::int64_t now_ns, PipelineSink& sink) { return run(now_ns, true, sink); }

int MapPipeline::run(std::int64_t now_ns, bool all, PipelineSink& sink) {
  int processed = 0;
  while (!pending_.empty()) {
    // Oldest stamp first; on equal stamps the sensor order (radar, laser, stereo).
    const auto oldest = std::min_element(
        pending_.begin(), pending_.end(), [](const Measurement& a, const Measurement& b) {
          const StampNs sa = a.stamp_ns(), sb = b.stamp_ns();
          return sa < sb || (sa == sb && a.sensor() < b.sensor());
        });
    if (!all && !ready(*oldest, now_ns)) break;
    const Measurement m = *oldest;
    pending_.erase(oldest);  // a handful of entries: cheaper than a heap
    handle(m, now_ns, sink);
    ++processed;
  }
  return processed;
}

void MapPipeline::handle(const Measurement& m, std::int64_t now_ns, PipelineSink& sink) {
  sink.started(m);
  const Sensor sensor = m.sensor();
  MapperUpdate u;
  switch (sensor) {
    case Sensor::kRadar: u = mapper_.insert_radar(*m.radar); break;
    case Sensor::kLaser: u = mapper_.insert_laser(*m.laser); break;
    case Sensor::kStereo: u = mapper_.insert_disparity(*m.disparity); break;
  }
  if (!u.ok()) {
    sink.rejected(m, u.error);
    sink.done(m);
    return;
  }
  sink.inserted(m, u);
  bool due = map_due(sensor, now_ns);
  if (sensor != Sensor::kStereo) last_scan_inserted_ns_ = now_ns;
  if (due) due = extraction_due(m, sink);
  if (due) {
    const StampNs stamp = m.stamp_ns();
    const EgoPoseResult pose = mapper_.ego_motion().pose_at(stamp);
    if (pose.ok()) {  // always after a successful insertion; stay safe
      last_extraction_stamp_ns_ = stamp;
      const GridView view = mapper_.grid().to_free_probability(free_probability_);
      const ExtractionResult* result = nullptr;
      try {
        result = &extractor_.extract(view, pose.pose_in_world);
      } catch (const std::invalid_argument& e) {
        sink.extraction_failed(m, e.what());
      }
      if (result != nullptr) {
        // Into the map frame: the ego pose at the measurement's stamp.
        transform_map(result->map, pose.pose_in_world.inverse(), map_out_);
        map_out_.stamp_ns = stamp;
        map_out_.map_pose_in_world = pose.pose_in_world;
        sink.map(m, PipelineMap{map_out_, pose, *result, view,
                                shared_placement(stamp, pose.pose_in_world)});
      }
    }
  }
  sink.done(m);
}

}  // namespace pfs
