#include "pfsd/daemon/inputs.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>

#include "pfsd/daemon/tuning.hpp"
#include "pfsd/dds/msg_bounds.hpp"
#include "pfsd/dds/topics.hpp"

namespace pfsd {

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::int64_t mono_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

bool source_clock_plausible(std::int64_t source_ns, std::int64_t arrival_ns) {
  return source_ns <= arrival_ns + tuning::kSourceClockMaxAheadNs &&
         arrival_ns - source_ns <= tuning::kSourceClockMaxAgeNs;
}

RateLimitedLog::RateLimitedLog(std::int64_t period_ns) : period_ns_(period_ns) {}

void RateLimitedLog::warn(const std::string& what) {
  const std::int64_t now = mono_ns();
  std::lock_guard<std::mutex> lock(mutex_);
  if (last_ns_ != 0 && now - last_ns_ < period_ns_) {
    ++suppressed_;
    ++suppressed_total_;
    return;
  }
  if (suppressed_ > 0) {
    spdlog::warn("{} ({} more since the last report)", what, suppressed_);
  } else {
    spdlog::warn("{}", what);
  }
  suppressed_ = 0;
  last_ns_ = now;
}

std::uint64_t RateLimitedLog::suppressed_total() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return suppressed_total_;
}

template <class T>
std::int64_t Input<T>::tuning_reject_period() {
  return tuning::kRejectLogPeriodNs;
}
template class Input<pfs::RadarScan>;
template class Input<pfs::DisparityImage>;
template class Input<pfs::EgoMotion>;
template class Input<pfs::LaserScan>;
template class Input<pfs::GlobalPose>;

pfs::SampleError check_global_pose(const SharedFrameConfig& config, std::string_view frame_id,
                                   const pfs::GlobalPose& g) {
  if (frame_id != config.frame_id) return pfs::SampleError::kFrameMismatch;
  // The larger axis of the (x, y) covariance: a receiver claiming 1e6 m knows nothing, and
  // would only take a slot.
  const double half_sum = 0.5 * (g.var_x_m2 + g.var_y_m2);
  const double half_diff = 0.5 * (g.var_x_m2 - g.var_y_m2);
  const double var_max = half_sum + std::hypot(half_diff, g.cov_xy_m2);
  if (!(std::sqrt(var_max) <= config.max_sigma_m)) return pfs::SampleError::kUncertain;
  return pfs::SampleError::kNone;
}

Inputs::Inputs(const DaemonConfig& config)
    : radar(topics::kRadarScan, config.pipeline.radar_timeout_s, config.pipeline.radar_required,
            static_cast<std::size_t>(config.pipeline.input_queue_slots),
            [](pfs::RadarScan& s) { s.detections.reserve(bounds::kRadarDetections); }),
      stereo(topics::kDisparity, config.pipeline.stereo_timeout_s,
             config.pipeline.stereo_required,
             static_cast<std::size_t>(config.pipeline.input_queue_slots),
             [&config](pfs::DisparityImage& s) {
               s.data.reserve(config.mapping.limits.max_image_pixels);
             }),
      ego(topics::kEgoMotion, config.pipeline.ego_timeout_s, true,
          static_cast<std::size_t>(config.pipeline.input_queue_slots) *
              tuning::kEgoSlotsPerSensorSlot),
      laser(topics::kLaserScan, config.laser.timeout_s,
            config.laser.enabled && config.laser.required,
            config.laser.enabled ? static_cast<std::size_t>(config.pipeline.input_queue_slots) : 1,
            [&config](pfs::LaserScan& s) {
              if (config.laser.enabled) s.ranges_m.reserve(config.mapping.limits.max_laser_beams);
            }),
      global_pose(topics::kGlobalPose, config.shared_frame.timeout_s, false,
                  config.shared_frame.enabled
                      ? static_cast<std::size_t>(config.shared_frame.queue_slots)
                      : 1),
      laser_enabled(config.laser.enabled),
      shared_frame_enabled(config.shared_frame.enabled) {
  // A LaserScan message carries no mounting: pfsd's one laser is mounted by configuration.
  const pfs::MountingPose mounting = config.laser.mounting;
  laser.set_complete([mounting](pfs::LaserScan& s) { s.mounting = mounting; });
  // A radar scan's geometry must agree with its configured sensor's (docs/pfsd.md).
  radar.set_check([check = RadarGeometryCheck(config.radar)](std::string_view frame_id,
                                                             const pfs::RadarScan& s) {
    return check.check(frame_id, s);
  });
  stereo.set_limits(config.mapping.limits);
  // Ego-motion builds the pose history: one writer at a time (docs/pfsd.md, "Inputs").
  ego.set_single_writer(config.pipeline.ego_timeout_s);
  laser.set_limits(config.mapping.limits);
  // A global pose in another frame, or too vague to use, is refused before it takes a slot.
  global_pose.set_check([c = config.shared_frame](std::string_view frame_id,
                                                  const pfs::GlobalPose& g) {
    return check_global_pose(c, frame_id, g);
  });
}

void Inputs::set_notify(const std::function<void()>& notify) {
  radar.queue().set_notify(notify);
  stereo.queue().set_notify(notify);
  ego.queue().set_notify(notify);
  laser.queue().set_notify(notify);
  global_pose.queue().set_notify(notify);
}

bool Inputs::stale(std::int64_t now_ns) const {
  return radar.health().stale(now_ns) || stereo.health().stale(now_ns) ||
         ego.health().stale(now_ns) || (laser_enabled && laser.health().stale(now_ns));
}

std::uint64_t Inputs::rejected_total() const {
  return radar.health().rejected_total() + stereo.health().rejected_total() +
         ego.health().rejected_total() + laser.health().rejected_total() +
         global_pose.health().rejected_total();
}

}  // namespace pfsd
