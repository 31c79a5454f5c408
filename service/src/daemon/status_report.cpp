#include "pfsd/daemon/status_report.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "pfsd/daemon/tuning.hpp"
#include "pfsd/dds/msg_bounds.hpp"
#include "pfsd/dds/topics.hpp"

namespace pfsd {

StatusReport::StatusReport(const DaemonConfig& config)
    : vehicle_id_(static_cast<std::uint32_t>(config.service.vehicle_id)),
      world_frame_id_(config.service.world_frame_id),
      configured_points_(config.extractor.control_points),
      status_period_s_(config.service.status_period_s),
      pipeline_ms_(tuning::kPercentileWindow),
      latency_ms_(tuning::kPercentileWindow),
      dds_in_ms_(tuning::kPercentileWindow),
      queue_wait_ms_(tuning::kPercentileWindow),
      processing_ms_(tuning::kPercentileWindow),
      write_ms_(tuning::kPercentileWindow),
      radar_arrival_(config.pipeline.radar_expected_rate_hz, config.pipeline.min_rate_fraction,
                     config.pipeline.rate_window_s),
      stereo_arrival_(config.pipeline.stereo_expected_rate_hz, config.pipeline.min_rate_fraction,
                      config.pipeline.rate_window_s),
      ego_arrival_(config.pipeline.ego_expected_rate_hz, config.pipeline.min_rate_fraction,
                   config.pipeline.rate_window_s) {}

void StatusReport::log_rate_changes() {
  const auto one = [](const char* name, const ArrivalRateCheck& a, bool& was_low) {
    if (a.low() == was_low) return;
    was_low = a.low();
    if (was_low) {
      spdlog::warn("{} arrives at {:.1f} Hz, expected {:.1f} Hz: degraded (samples lost on the "
                   "way or rejected; Status inputs[].rate_low)",
                   name, a.rate_hz().value_or(0.0), a.expected_hz());
    } else {
      spdlog::info("{} arrives at {:.1f} Hz again (expected {:.1f} Hz)", name,
                   a.rate_hz().value_or(0.0), a.expected_hz());
    }
  };
  one("radar", radar_arrival_, radar_was_low_);
  one("stereo", stereo_arrival_, stereo_was_low_);
  one("ego-motion", ego_arrival_, ego_was_low_);
}

bool StatusReport::degraded(std::int64_t now, const Snapshot& s) const {
  return s.inputs.stale(now) || radar_arrival_.low() || stereo_arrival_.low() ||
         ego_arrival_.low();
}

void StatusReport::map_done(double cycle_ms, std::int64_t source_ns, std::int64_t now_ns) {
  pipeline_ms_.add(cycle_ms);
  if (source_ns > 0) latency_ms_.add(static_cast<double>(now_ns - source_ns) * 1e-6);
}

void StatusReport::latency_parts(std::int64_t source_ns, std::int64_t arrival_ns,
                                 std::int64_t start_ns, std::int64_t write_start_ns,
                                 std::int64_t write_end_ns, DaemonStats& stats) {
  // A writer without a source timestamp (0) has no DDS-in part; the others are on pfsd's
  // clock alone.
  const std::int64_t in_ns = source_ns > 0 ? arrival_ns - source_ns : 0;
  dds_in_ms_.add(static_cast<double>(in_ns) * 1e-6);
  queue_wait_ms_.add(static_cast<double>(start_ns - arrival_ns) * 1e-6);
  processing_ms_.add(static_cast<double>(write_start_ns - start_ns) * 1e-6);
  write_ms_.add(static_cast<double>(write_end_ns - write_start_ns) * 1e-6);
  stats.dds_in_ns_sum += in_ns;
  stats.queue_wait_ns_sum += start_ns - arrival_ns;
  stats.processing_ns_sum += write_start_ns - start_ns;
  stats.map_write_ns_sum += write_end_ns - write_start_ns;
  ++stats.latency_samples;
}

void StatusReport::log_latency_parts() {
  if (dds_in_ms_.count() == 0) return;
  spdlog::info(
      "latency parts over the last {} maps, p50/p99 ms: DDS in {:.3f}/{:.3f}, queue wait "
      "{:.3f}/{:.3f}, processing {:.3f}/{:.3f}, map write {:.3f}/{:.3f}",
      dds_in_ms_.count(), dds_in_ms_.percentile(0.5), dds_in_ms_.percentile(0.99),
      queue_wait_ms_.percentile(0.5), queue_wait_ms_.percentile(0.99),
      processing_ms_.percentile(0.5), processing_ms_.percentile(0.99), write_ms_.percentile(0.5),
      write_ms_.percentile(0.99));
}

void fill_input_status(pfs_msgs::msg::InputStatus& in, const InputHealth& h, double rate_hz,
                       std::int64_t now, const ArrivalRateCheck* arrival) {
  assign_bounded(in.topic(), h.topic());
  in.rate_hz(static_cast<float>(rate_hz));
  in.received(h.received_count());
  in.accepted(h.accepted_count());
  in.stale(h.stale(now));
  const double age = h.age_s(now);
  in.age_s(std::isfinite(age) ? static_cast<float>(age) : -1.0f);
  in.source_clock_off(h.source_clock_off_count());
  in.writer_changes(h.writer_changes());
  in.expected_rate_hz(arrival ? static_cast<float>(arrival->expected_hz()) : 0.0f);
  in.rate_low(arrival != nullptr && arrival->low());
  in.rejected().clear();
  for (std::size_t i = 0; i < RejectCatalogue::kSize; ++i) {
    const std::uint64_t n = h.rejected_count(i);
    if (n == 0 || in.rejected().size() >= bounds::kRejectReasons) continue;
    pfs_msgs::msg::RejectCount rc;
    assign_bounded(rc.reason(), RejectCatalogue::name(i));
    rc.count(n);
    in.rejected().push_back(rc);
  }
}

std::string StatusReport::summary(std::int64_t now, const Snapshot& s) {
  char points_note[48] = "";
  if (s.control_points != configured_points_)
    std::snprintf(points_note, sizeof points_note, " (%d control points)", s.control_points);
  char late_note[48] = "";
  if (const auto late = s.stats.maps_skipped_stamp_order.load(); late > 0)
    std::snprintf(late_note, sizeof late_note, ", late scans %llu",
                  static_cast<unsigned long long>(late));
  // Other vehicles' samples heard: accepted / rejected (all reasons are in inputs[]).
  char heard_note[64] = "";
  if (s.v2v_in != nullptr)
    std::snprintf(heard_note, sizeof heard_note, ", V2V heard %llu rejected %llu",
                  static_cast<unsigned long long>(s.v2v_in->health().accepted_count()),
                  static_cast<unsigned long long>(s.v2v_in->health().rejected_total()));
  // The shared frame: a vehicle without one says so (its V2V samples carry none).
  char shared_note[64] = "";
  if (s.shared_frame == nullptr) {
    std::snprintf(shared_note, sizeof shared_note, ", no shared frame");
  } else {
    const pfs::SharedFrameState st = s.shared_frame->state(now);
    if (st == pfs::SharedFrameState::kOk) {
      std::snprintf(shared_note, sizeof shared_note, ", shared frame ok %.2f m",
                    s.shared_frame->estimate()->sigma_position_m);
    } else {
      std::snprintf(shared_note, sizeof shared_note, ", shared frame %s", pfs::to_string(st));
    }
  }
  const char* radio_note = "";
  if (s.radio != nullptr && !s.radio->up(mono_ns())) radio_note = " [radio down]";
  if (s.radio != nullptr) {
    if (const auto heard = s.radio->input(mono_ns(), topics::kPfsV2v)) {
      std::uint64_t rejected = 0;
      for (const auto& rc : heard->rejected()) rejected += rc.count();
      std::snprintf(heard_note, sizeof heard_note, ", V2V heard %llu rejected %llu",
                    static_cast<unsigned long long>(heard->accepted()),
                    static_cast<unsigned long long>(rejected));
    }
  }
  // An input below its expected rate: what it delivers against what it should.
  char rate_note[96] = "";
  std::size_t used = 0;
  const auto note_rate = [&](const char* name, const ArrivalRateCheck& a) {
    if (!a.low() || used >= sizeof rate_note) return;
    const int n = std::snprintf(rate_note + used, sizeof rate_note - used, " [%s %.1f of %.0f Hz]",
                                name, a.rate_hz().value_or(0.0), a.expected_hz());
    if (n > 0) used += static_cast<std::size_t>(n);
  };
  note_rate("radar", radar_arrival_);
  note_rate("stereo", stereo_arrival_);
  note_rate("ego", ego_arrival_);
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "%s: map %.1f Hz, pipeline p50 %.2f ms p99 %.2f ms, latency p50 %.2f ms, "
                "V2V %zu B%s%s%s, rejected %llu, overruns %llu%s%s%s%s",
                degraded(now, s) ? "degraded" : "ok", last_map_rate_hz_,
                pipeline_ms_.percentile(0.5), pipeline_ms_.percentile(0.99),
                latency_ms_.percentile(0.5), s.v2v ? s.v2v->last_bytes() : std::size_t{0},
                points_note, heard_note, shared_note,
                static_cast<unsigned long long>(s.inputs.rejected_total()),
                static_cast<unsigned long long>(s.stats.overruns.load()), late_note,
                s.inputs.radar.health().stale(now) ? " [radar stale]" : "", rate_note, radio_note);
  return buf;
}

const pfs_msgs::msg::Status& StatusReport::build(std::int64_t now, const Snapshot& s) {
  const std::int64_t mono = mono_ns();
  const double dt_s = last_build_mono_ns_ == 0
                          ? status_period_s_
                          : static_cast<double>(mono - last_build_mono_ns_) * 1e-9;
  last_build_mono_ns_ = mono;
  const auto arrival = [&](ArrivalRateCheck& a, const InputHealth& h) {
    const double age_s = h.age_s(now);  // since the last accepted sample (wall clock)
    a.update(h.accepted_count(), mono,
             std::isfinite(age_s) ? static_cast<std::int64_t>(age_s * 1e9) : 0);
  };
  arrival(radar_arrival_, s.inputs.radar.health());
  arrival(stereo_arrival_, s.inputs.stereo.health());
  arrival(ego_arrival_, s.inputs.ego.health());
  log_rate_changes();
  last_map_rate_hz_ = map_rate_.update(s.stats.maps_published.load(), now);
  msg_.header().stamp(to_msg_time(now));
  msg_.header().frame_id(world_frame_id_);
  msg_.vehicle_id(vehicle_id_);
  msg_.state(s.stats.cycles == 0 ? 0 : (degraded(now, s) ? 2 : 1));
  const std::size_t sensors = s.inputs.laser_enabled ? 4 : 3;
  // What the radio process heard, as its own Status says (while it is up).
  const std::optional<pfs_msgs::msg::InputStatus> radio_heard =
      s.radio != nullptr ? s.radio->input(mono, topics::kPfsV2v) : std::nullopt;
  const std::size_t heard = s.v2v_in != nullptr || radio_heard ? 1 : 0;
  msg_.inputs().resize(sensors + heard + (s.shared_frame != nullptr ? 1 : 0) +
                       (s.placer != nullptr ? 1 : 0));
  const Inputs& in = s.inputs;
  fill_input_status(msg_.inputs()[0], in.radar.health(),
                    radar_rate_.update(in.radar.health().accepted_count(), now), now, &radar_arrival_);
  fill_input_status(msg_.inputs()[1], in.stereo.health(),
             stereo_rate_.update(in.stereo.health().accepted_count(), now), now,
             &stereo_arrival_);
  fill_input_status(msg_.inputs()[2], in.ego.health(),
             ego_rate_.update(in.ego.health().accepted_count(), now), now, &ego_arrival_);
  if (in.laser_enabled)
    fill_input_status(msg_.inputs()[3], in.laser.health(),
               laser_rate_.update(in.laser.health().accepted_count(), now), now);
  if (s.v2v_in != nullptr)
    fill_input_status(msg_.inputs()[sensors], s.v2v_in->health(),
               v2v_in_rate_.update(s.v2v_in->health().accepted_count(), now), now);
  else if (radio_heard)
    msg_.inputs()[sensors] = *radio_heard;
  std::size_t next = sensors + heard;
  if (s.shared_frame != nullptr) {
    fill_input_status(msg_.inputs()[next++], in.global_pose.health(),
                      global_pose_rate_.update(in.global_pose.health().accepted_count(), now), now);
  }
  if (s.placer != nullptr) {
    fill_input_status(msg_.inputs()[next++], s.placer->health(),
                      placed_rate_.update(s.placer->health().accepted_count(), now), now);
  }
  // The shared frame: none / ok / stale, on our (wall) clock.
  const pfs::SharedFrameState sf =
      s.shared_frame != nullptr ? s.shared_frame->state(now) : pfs::SharedFrameState::kNone;
  msg_.shared_frame_state(static_cast<std::uint8_t>(sf));
  const auto& fit = s.shared_frame != nullptr ? s.shared_frame->estimate() : std::nullopt;
  msg_.shared_frame_sigma_m(fit ? static_cast<float>(fit->sigma_position_m) : -1.0f);
  msg_.shared_frame_sigma_yaw_rad(fit ? static_cast<float>(fit->sigma_yaw_rad) : -1.0f);
  msg_.shared_frame_age_s(fit ? static_cast<float>(s.shared_frame->age_s(now)) : -1.0f);
  msg_.v2v_placed(s.placer != nullptr ? s.placer->placed() : 0);
  msg_.v2v_vehicles(s.placer != nullptr ? static_cast<std::uint32_t>(s.placer->maps().size()) : 0);
  msg_.radio_state(s.radio == nullptr ? 0 : (s.radio->up(mono) ? 1 : 2));
  msg_.cycles(s.stats.cycles);
  msg_.overruns(s.stats.overruns);
  msg_.pipeline_ms_p50(static_cast<float>(pipeline_ms_.percentile(0.5)));
  msg_.pipeline_ms_p99(static_cast<float>(pipeline_ms_.percentile(0.99)));
  msg_.latency_ms_p50(static_cast<float>(latency_ms_.percentile(0.5)));
  msg_.latency_ms_p99(static_cast<float>(latency_ms_.percentile(0.99)));
  msg_.map_rate_hz(static_cast<float>(last_map_rate_hz_));
  msg_.maps_published(s.stats.maps_published);
  msg_.v2v_published(s.stats.v2v_published);
  const std::uint64_t v2v_bytes = s.v2v ? s.v2v->bytes_total() : 0;
  msg_.v2v_bytes_per_s(static_cast<float>(static_cast<double>(v2v_bytes - v2v_bytes_at_last_) /
                                          std::max(dt_s, 1e-3)));
  v2v_bytes_at_last_ = v2v_bytes;
  msg_.v2v_sample_bytes(static_cast<float>(s.v2v ? s.v2v->last_bytes() : 0));
  msg_.v2v_error_m(static_cast<float>(s.v2v ? s.v2v->last_error_m() : 0.0));
  msg_.v2v_above_target(s.stats.v2v_above_target);
  msg_.control_points(static_cast<std::uint16_t>(s.control_points));
  msg_.maps_skipped_stamp_order(s.stats.maps_skipped_stamp_order);
  msg_.maps_rate_limited(s.stats.maps_rate_limited);
  const std::optional<pfs::GroundPlane> ground =
      s.ground_plane ? s.ground_plane->current() : std::nullopt;
  msg_.ground_plane_valid(ground.has_value());
  msg_.camera_pitch_rad(ground ? static_cast<float>(ground->pitch_rad) : 0.0f);
  msg_.camera_roll_rad(ground ? static_cast<float>(ground->roll_rad) : 0.0f);
  msg_.camera_height_m(ground ? static_cast<float>(ground->height_m) : 0.0f);
  msg_.ground_plane_rejected(s.ground_plane ? s.ground_plane->rejected() : 0);
  const std::string line = summary(now, s);
  assign_bounded(msg_.summary(), line.substr(0, bounds::kSummaryChars));
  return msg_;
}

}  // namespace pfsd
