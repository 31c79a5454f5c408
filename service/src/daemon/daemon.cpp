#include "pfsd/daemon/daemon.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <optional>
#include <thread>

#include <pthread.h>
#include <sched.h>

#include "nav_msgs/msg/OccupancyGridPubSubTypes.h"
#include "pfs/extract/extractor.hpp"
#include "pfs/mapping/grid_mapper.hpp"
#include "pfs/v2v_codec.hpp"
#include "pfs_msgs/msg/DisparityImagePubSubTypes.h"
#include "pfs_msgs/msg/EgoMotionPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapV2VPubSubTypes.h"
#include "pfs_msgs/msg/RadarScanPubSubTypes.h"
#include "pfs_msgs/msg/StatusPubSubTypes.h"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/dds.hpp"
#include "pfsd/daemon/health.hpp"
#include "pfsd/dds/msg_bounds.hpp"
#include "pfsd/daemon/v2v_rate_control.hpp"
#include "pfsd/daemon/slot_queue.hpp"
#include "pfsd/dds/topics.hpp"

namespace pfsd {
namespace {

using Clock = std::chrono::system_clock;

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}
std::int64_t mono_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
std::int64_t to_ns(const eprosima::fastrtps::rtps::Time_t& t) {
  return static_cast<std::int64_t>(t.seconds()) * 1'000'000'000 + t.nanosec();
}

template <class T>
struct Slot {
  T sample;
  std::int64_t source_ns = 0;   ///< publication time at the writer (DDS source timestamp)
  std::int64_t arrival_ns = 0;  ///< wall time of arrival
};

/// Rate-limited warning per input: the first rejection, then at most one per period.
class RejectLog {
 public:
  void warn(const std::string& topic, std::string_view reason, const std::string& detail) {
    const std::int64_t now = mono_ns();
    std::lock_guard<std::mutex> lock(mutex_);
    if (now - last_ns_ < 5'000'000'000 && last_ns_ != 0) {
      ++suppressed_;
      return;
    }
    spdlog::warn("{}: rejected a sample ({}): {}{}", topic, reason, detail,
                 suppressed_ > 0 ? fmt::format(" ({} more since the last report)", suppressed_)
                                 : std::string());
    suppressed_ = 0;
    last_ns_ = now;
  }

 private:
  std::mutex mutex_;
  std::int64_t last_ns_ = 0;
  std::uint64_t suppressed_ = 0;
};

/// While alive, the calling thread runs SCHED_FIFO at `priority` (when allowed; else nothing
/// changes): Fast DDS 2.9 has no thread settings, but its threads inherit the scheduling of the
/// thread that creates them, so entities created meanwhile get receive and event threads that a
/// busy machine cannot delay (a DDS-in p99 of 3 ms drops to well under 1 ms under load).
class ScopedFifo {
 public:
  explicit ScopedFifo(int priority) {
    if (priority <= 0 || pthread_getschedparam(pthread_self(), &old_policy_, &old_param_) != 0) {
      return;
    }
    sched_param param{};
    param.sched_priority = priority;
    active_ = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param) == 0;
  }
  ~ScopedFifo() {
    if (active_) pthread_setschedparam(pthread_self(), old_policy_, &old_param_);
  }
  ScopedFifo(const ScopedFifo&) = delete;
  ScopedFifo& operator=(const ScopedFifo&) = delete;

 private:
  bool active_ = false;
  int old_policy_ = SCHED_OTHER;
  sched_param old_param_{};
};

}  // namespace

struct Daemon::Impl {
  using RadarSlot = Slot<pfs::RadarScan>;
  using DisparitySlot = Slot<pfs::DisparityImage>;
  using EgoSlot = Slot<pfs::EgoMotion>;

  DaemonConfig config;
  SignalFlags& flags;
  SystemdNotifier notifier;
  DaemonStats stats;

  // Health, shared with the DDS threads.
  InputHealth radar_health;
  InputHealth stereo_health;
  InputHealth ego_health;
  RejectLog radar_log, stereo_log, ego_log;

  // Input slots.
  SlotQueue<RadarSlot> radar_queue;
  SlotQueue<DisparitySlot> disparity_queue;
  SlotQueue<EgoSlot> ego_queue;
  std::mutex wake_mutex;
  std::condition_variable wake;
  bool woken = false;

  // Pipeline state: owned by the pipeline thread.
  pfs::GridMapper mapper;
  pfs::Extractor extractor;
  cv::Mat free_probability;
  std::vector<RadarSlot*> pending_radar;
  std::vector<DisparitySlot*> pending_disparity;
  pfs::PfsMap map_out;
  pfs_msgs::msg::PfsMap map_msg;
  std::vector<std::uint8_t> v2v_bytes;
  pfs_msgs::msg::PfsMapV2V v2v_msg;
  OccupancyGridData grid_data;
  nav_msgs::msg::OccupancyGrid grid_msg;
  pfs_msgs::msg::Status status_msg;
  PercentileWindow pipeline_ms{512};
  PercentileWindow latency_ms{512};
  // The latency's parts (DaemonStats has their sums): DDS in, queue wait, processing, write.
  PercentileWindow dds_in_ms{512}, queue_wait_ms{512}, processing_ms{512}, write_ms{512};
  RateMeter map_rate, radar_rate, stereo_rate, ego_rate;
  double last_map_rate_hz = 0.0;
  std::size_t last_v2v_bytes = 0;
  double last_v2v_error_m = 0.0;
  pfs::V2vEncodeReport v2v_report;
  V2vRateControl rate_control;
  pfs::StampNs last_v2v_stamp_ns = 0;  // stamp of the last V2V sample sent, 0 = none yet
  std::uint64_t v2v_bytes_total = 0;
  std::uint64_t v2v_bytes_at_last_status = 0;
  std::int64_t last_status_mono_ns = 0;
  std::int64_t last_grid_mono_ns = 0;
  std::int64_t last_watchdog_mono_ns = 0;
  // Decoding target of other vehicles' samples, reused so the DDS thread allocates nothing once
  // warmed up (the reader's listener calls come one at a time, like its own sample buffer).
  pfs::PfsMap v2v_decoded;
  pfs::V2vHeader v2v_header;

  // DDS entities: declared last so they are destroyed first (no callback outlives the state).
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<dds::Participant> v2v_participant;
  std::unique_ptr<dds::Writer<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType>> map_writer;
  std::unique_ptr<dds::Writer<pfs_msgs::msg::PfsMapV2V, pfs_msgs::msg::PfsMapV2VPubSubType>>
      v2v_writer;
  std::unique_ptr<dds::Writer<pfs_msgs::msg::Status, pfs_msgs::msg::StatusPubSubType>>
      status_writer;
  std::unique_ptr<dds::Writer<nav_msgs::msg::OccupancyGrid, nav_msgs::msg::OccupancyGridPubSubType>>
      grid_writer;
  std::unique_ptr<dds::Reader<pfs_msgs::msg::PfsMapV2V, pfs_msgs::msg::PfsMapV2VPubSubType>>
      v2v_reader;
  std::unique_ptr<dds::Reader<pfs_msgs::msg::RadarScan, pfs_msgs::msg::RadarScanPubSubType>>
      radar_reader;
  std::unique_ptr<
      dds::Reader<pfs_msgs::msg::DisparityImage, pfs_msgs::msg::DisparityImagePubSubType>>
      disparity_reader;
  std::unique_ptr<dds::Reader<pfs_msgs::msg::EgoMotion, pfs_msgs::msg::EgoMotionPubSubType>>
      ego_reader;

  Impl(DaemonConfig c, SignalFlags& f)
      : config(std::move(c)),
        flags(f),
        radar_health(topics::kRadarScan, config.pipeline.radar_timeout_s, true),
        stereo_health(topics::kDisparity, config.pipeline.stereo_timeout_s,
                      config.pipeline.stereo_required),
        ego_health(topics::kEgoMotion, config.pipeline.ego_timeout_s, true),
        radar_queue(static_cast<std::size_t>(config.pipeline.input_queue_slots),
                    [](RadarSlot& s) { s.sample.detections.reserve(bounds::kRadarDetections); }),
        disparity_queue(static_cast<std::size_t>(config.pipeline.input_queue_slots),
                        [this](DisparitySlot& s) {
                          s.sample.data.reserve(config.mapping.limits.max_image_pixels);
                        }),
        ego_queue(static_cast<std::size_t>(config.pipeline.input_queue_slots) * 16),
        mapper(config.mapping),
        extractor(config.extractor) {
    pending_radar.reserve(static_cast<std::size_t>(config.pipeline.input_queue_slots));
    configure_rate_control();
    pending_disparity.reserve(static_cast<std::size_t>(config.pipeline.input_queue_slots));
    const auto w = static_cast<std::size_t>(config.mapping.grid.width_cells());
    const auto h = static_cast<std::size_t>(config.mapping.grid.height_cells());
    grid_data.data.resize(w * h);
    v2v_bytes.reserve(256);
    map_out.control_points.reserve(bounds::kControlPoints);
    map_out.attributes.reserve(bounds::kControlPoints);
    map_out.primitives.reserve(bounds::kPrimitives);
    auto notify = [this] {
      {
        std::lock_guard<std::mutex> lock(wake_mutex);
        woken = true;
      }
      wake.notify_one();
    };
    radar_queue.set_notify(notify);
    disparity_queue.set_notify(notify);
    ego_queue.set_notify(notify);
    {
      // DDS threads on SCHED_FIFO too when the pipeline gets it, one below it so the pipeline
      // thread is never preempted by a reception; run() reports whether it was allowed.
      const ScopedFifo fifo(std::max(0, config.realtime.fifo_priority - 1));
      create_entities();
    }
  }

  // --- DDS set-up -----------------------------------------------------------------------------

  dds::Transport transport() const {
    if (config.service.transport == "udp") return dds::Transport::kUdpOnly;
    if (config.service.transport == "loopback") return dds::Transport::kLoopbackOnly;
    return dds::Transport::kProfile;
  }

  void create_entities() {
    dds::load_profiles(config.service.qos_file);
    dds::ParticipantOptions po;
    po.domain_id = config.service.domain_id;
    po.name = "pfsd." + std::to_string(config.service.vehicle_id);
    po.profile = profiles::kParticipant;
    po.transport = transport();
    participant = std::make_unique<dds::Participant>(po);

    map_writer = std::make_unique<std::decay_t<decltype(*map_writer)>>(
        *participant, topics::kPfsMap, profiles::kMapWriter);
    status_writer = std::make_unique<std::decay_t<decltype(*status_writer)>>(
        *participant, topics::kStatus, profiles::kStatusWriter);
    if (config.service.debug_grid) {
      grid_writer = std::make_unique<std::decay_t<decltype(*grid_writer)>>(
          *participant, topics::kGrid, profiles::kGridWriter);
    }
    if (config.v2v.enabled) {
      dds::ParticipantOptions vo;
      vo.domain_id = config.v2v.domain_id;
      vo.name = "pfsd.v2v." + std::to_string(config.service.vehicle_id);
      vo.profile = config.v2v.participant_profile;
      // The V2V participant is UDP only whatever the in-vehicle transport is; "loopback" (tests)
      // keeps it on 127.0.0.1.
      vo.transport = transport() == dds::Transport::kLoopbackOnly ? dds::Transport::kLoopbackOnly
                                                                  : dds::Transport::kUdpOnly;
      vo.max_message_size = static_cast<std::uint32_t>(config.v2v.max_message_size);
      // The flow controller's period is 100 ms: bytes per period = bytes per second / 10.
      vo.flow_max_bytes_per_period = std::max(1, config.v2v.bandwidth_bytes_per_s / 10);
      vo.flow_period_ms = 100;
      v2v_participant = std::make_unique<dds::Participant>(vo);
      v2v_writer = std::make_unique<std::decay_t<decltype(*v2v_writer)>>(
          *v2v_participant, topics::kPfsV2v, profiles::kV2vWriter, dds::WriterTweaks{true, true});
      if (config.v2v.subscribe) {
        v2v_reader = std::make_unique<std::decay_t<decltype(*v2v_reader)>>(
            *v2v_participant, topics::kPfsV2v, profiles::kV2vReader,
            [this](const pfs_msgs::msg::PfsMapV2V& msg, const dds::fdds::SampleInfo&) {
              // Other vehicles' samples: checked and counted (the map fusion of V2V maps is not
              // part of pfsd; consumers subscribe to rt/pfs/v2v themselves).
              if (decode_msg(msg, v2v_decoded, v2v_header).has_value()) {
                ++stats.v2v_rejected;
              } else if (v2v_header.vehicle_id !=
                         static_cast<std::uint32_t>(config.service.vehicle_id)) {
                ++stats.v2v_received;
              }
            },
            dds::ReaderTweaks{config.v2v.max_vehicles});
      }
    }

    radar_reader = std::make_unique<std::decay_t<decltype(*radar_reader)>>(
        *participant, topics::kRadarScan, profiles::kSensorRadarReader,
        [this](const pfs_msgs::msg::RadarScan& msg, const dds::fdds::SampleInfo& info) {
          on_input(radar_health, radar_log, radar_queue, msg, info);
        });
    disparity_reader = std::make_unique<std::decay_t<decltype(*disparity_reader)>>(
        *participant, topics::kDisparity, profiles::kSensorDisparityReader,
        [this](const pfs_msgs::msg::DisparityImage& msg, const dds::fdds::SampleInfo& info) {
          on_input(stereo_health, stereo_log, disparity_queue, msg, info);
        });
    ego_reader = std::make_unique<std::decay_t<decltype(*ego_reader)>>(
        *participant, topics::kEgoMotion, profiles::kEgoMotionReader,
        [this](const pfs_msgs::msg::EgoMotion& msg, const dds::fdds::SampleInfo& info) {
          on_input(ego_health, ego_log, ego_queue, msg, info);
        });
  }

  /// DDS thread: check, copy into a slot, return.
  template <class Msg, class SlotT>
  void on_input(InputHealth& health, RejectLog& log, SlotQueue<SlotT>& queue, const Msg& msg,
                const dds::fdds::SampleInfo& info) {
    health.received();
    std::optional<Rejection> rejection;
    const bool queued = queue.produce([&](SlotT& slot) {
      rejection = from_msg(msg, slot.sample);
      if (rejection) return false;
      slot.source_ns = to_ns(info.source_timestamp);
      slot.arrival_ns = wall_ns();
      return true;
    });
    if (rejection) {
      health.rejected(RejectCatalogue::index(rejection->reason));
      log.warn(health.topic(), reason_name(rejection->reason), rejection->detail);
    } else if (!queued) {
      health.rejected(RejectCatalogue::kQueueOverflow);
    }
  }

  // --- pipeline -------------------------------------------------------------------------------

  void drain_ego_motion() {
    const bool check_future = config.pipeline.check_future_stamps;
    while (EgoSlot* slot = ego_queue.take()) {
      const pfs::SampleError e = mapper.add_ego_motion(
          slot->sample, check_future ? std::optional<pfs::StampNs>(wall_ns()) : std::nullopt);
      if (e == pfs::SampleError::kNone) {
        ego_health.accepted(wall_ns());
      } else {
        ego_health.rejected(RejectCatalogue::index(e));
        ego_log.warn(ego_health.topic(), pfs::to_string(e), "ego-motion sample not integrated");
      }
      ego_queue.release(slot);
    }
  }

  /// A measurement may be processed when ego-motion covers its stamp (inside the history or
  /// the extrapolation horizon: no waiting for the next 100 Hz sample), when it is older than
  /// the history (waiting cannot help), or when it has waited long enough (then the mapper
  /// rejects it if the pose is still missing, and that is counted).
  bool ready(pfs::StampNs stamp_ns, std::int64_t arrival_ns) const {
    const pfs::EgoMotionBuffer& ego = mapper.ego_motion();
    if (ego.covers(stamp_ns) || (!ego.empty() && stamp_ns < ego.oldest_stamp_ns())) return true;
    return wall_ns() - arrival_ns > static_cast<std::int64_t>(config.pipeline.max_ego_wait_s * 1e9);
  }

  void run_cycle() {
    drain_ego_motion();
    while (RadarSlot* s = radar_queue.take()) pending_radar.push_back(s);
    while (DisparitySlot* s = disparity_queue.take()) pending_disparity.push_back(s);

    // Stamp order across both sensors: repeatedly take the oldest ready measurement.
    for (;;) {
      auto oldest = [](auto& v) {
        return std::min_element(v.begin(), v.end(), [](auto* a, auto* b) {
          return a->sample.stamp_ns < b->sample.stamp_ns;
        });
      };
      auto r = oldest(pending_radar);
      auto d = oldest(pending_disparity);
      const bool have_r = r != pending_radar.end();
      const bool have_d = d != pending_disparity.end();
      if (!have_r && !have_d) break;
      const bool take_radar =
          have_r && (!have_d || (*r)->sample.stamp_ns <= (*d)->sample.stamp_ns);
      if (take_radar) {
        RadarSlot* slot = *r;
        if (!ready(slot->sample.stamp_ns, slot->arrival_ns)) break;
        pending_radar.erase(r);
        process_radar(*slot);
        radar_queue.release(slot);
      } else {
        DisparitySlot* slot = *d;
        if (!ready(slot->sample.stamp_ns, slot->arrival_ns)) break;
        pending_disparity.erase(d);
        process_disparity(*slot);
        disparity_queue.release(slot);
      }
    }
  }

  void process_radar(const RadarSlot& slot) {
    const std::int64_t t0 = mono_ns();
    const std::int64_t start_wall = wall_ns();
    const pfs::MapperUpdate u = mapper.insert_radar(slot.sample);
    if (!u.ok()) {
      radar_health.rejected(RejectCatalogue::index(u.error));
      radar_log.warn(radar_health.topic(), pfs::to_string(u.error), "radar scan not inserted");
      return;
    }
    radar_health.accepted(wall_ns());
    publish_map(slot.sample.stamp_ns, slot, start_wall, t0);
  }

  void process_disparity(const DisparitySlot& slot) {
    const std::int64_t t0 = mono_ns();
    const std::int64_t start_wall = wall_ns();
    const pfs::MapperUpdate u = mapper.insert_disparity(slot.sample);
    if (!u.ok()) {
      stereo_health.rejected(RejectCatalogue::index(u.error));
      stereo_log.warn(stereo_health.topic(), pfs::to_string(u.error), "disparity not inserted");
      return;
    }
    stereo_health.accepted(wall_ns());
    // Maps follow the radar cycle; without a live radar, the camera drives them.
    if (radar_health.stale(wall_ns())) publish_map(slot.sample.stamp_ns, slot, start_wall, t0);
  }

  /// A V2V link is thinner than the vehicle's network: maps come at the radar rate (30 Hz with
  /// two radars), V2V samples at most at v2v.max_rate_hz, judged by map stamp so the choice does
  /// not depend on processing time. A stamp before the last one (a restarted source) sends at once.
  bool v2v_due(pfs::StampNs stamp_ns) const {
    if (config.v2v.max_rate_hz <= 0.0 || last_v2v_stamp_ns == 0) return true;
    const auto min_interval_ns = static_cast<pfs::StampNs>(1e9 / config.v2v.max_rate_hz);
    // 1 ms slack: a 10 Hz limit must not skip a map stamped 99.99 ms after the last sample.
    return stamp_ns < last_v2v_stamp_ns ||
           stamp_ns - last_v2v_stamp_ns >= min_interval_ns - 1'000'000;
  }

  bool inputs_stale(std::int64_t now) const {
    return radar_health.stale(now) || stereo_health.stale(now) || ego_health.stale(now);
  }

  /// `trigger` is the slot of the measurement the map follows (its publication and arrival
  /// times), `start_wall` when its processing began.
  template <class SlotT>
  void publish_map(pfs::StampNs stamp_ns, const SlotT& trigger, std::int64_t start_wall,
                   std::int64_t t0_mono) {
    const std::int64_t source_ns = trigger.source_ns;
    const pfs::EgoPoseResult pose = mapper.ego_motion().pose_at(stamp_ns);
    if (!pose.ok()) return;  // cannot happen after a successful insert; stay safe
    const pfs::GridView view = mapper.grid().to_free_probability(free_probability);
    const pfs::ExtractionResult* result = nullptr;
    try {
      result = &extractor.extract(view, pose.pose_in_world);
    } catch (const std::invalid_argument& e) {
      spdlog::error("extraction failed: {}", e.what());
      return;
    }
    // Into the map frame: the ego pose at the measurement's stamp.
    const pfs::Pose2& frame = pose.pose_in_world;
    pfs::transform_map(result->map, frame.inverse(), map_out);  // keeps map_out's capacity
    map_out.stamp_ns = stamp_ns;
    map_out.map_pose_in_world = frame;

    const std::int64_t now = wall_ns();
    const bool stale = inputs_stale(now);
    const pfs::PfsMapParameters params{config.extractor.attribution_ray_length_m,
                                       config.mapping.grid.resolution_m,
                                       config.extractor.vehicle_radius_m,
                                       config.extractor.free_threshold};
    to_msg(map_out, params, stale, config.service.world_frame_id, map_msg);
    const std::int64_t write_start = wall_ns();
    const bool written = map_writer->write(map_msg);
    const std::int64_t write_end = wall_ns();
    if (written) {
      ++stats.maps_published;
      record_latency_parts(trigger.source_ns, trigger.arrival_ns, start_wall, write_start,
                           write_end);
    }

    if (v2v_writer && v2v_due(stamp_ns)) {
      pfs::V2vEncodeOptions eo;
      eo.position_step_m = config.v2v.position_step_m;
      eo.max_bytes = bounds::kV2vPayloadBytes;  // the whole CDR sample within 200 bytes
      try {
        pfs::encode_v2v(map_out, static_cast<std::uint32_t>(config.service.vehicle_id), eo,
                        v2v_bytes, &v2v_report);
        to_msg(static_cast<std::uint32_t>(config.service.vehicle_id), v2v_bytes, v2v_msg);
        if (v2v_writer->write(v2v_msg)) {
          last_v2v_stamp_ns = stamp_ns;
          ++stats.v2v_published;
          last_v2v_bytes = v2v_bytes.size();
          last_v2v_error_m =
              std::max(v2v_report.max_curve_error_m, v2v_report.max_primitive_error_m);
          if (!v2v_report.error_within_target) ++stats.v2v_above_target;
          v2v_bytes_total += v2v_bytes.size();
        }
        control_points_for_v2v(v2v_report);
      } catch (const std::logic_error& e) {  // invalid_argument, or length_error: no fit
        spdlog::error("V2V encoding failed: {}", e.what());
      }
    }
    ++stats.cycles;
    rate_control.map_done();
    const double cycle_ms = static_cast<double>(mono_ns() - t0_mono) * 1e-6;
    pipeline_ms.add(cycle_ms);
    if (cycle_ms > config.pipeline.cycle_budget_ms) ++stats.overruns;
    if (source_ns > 0) latency_ms.add(static_cast<double>(wall_ns() - source_ns) * 1e-6);
  }

  // V2V rate control (v2v.fit_to_sample): pfsd/v2v_rate_control.hpp.
  void control_points_for_v2v(const pfs::V2vEncodeReport& r) {
    const int now = rate_control.points();
    if (!rate_control.sample(r.error_within_target, r.coarsened, r.bytes)) return;
    const int next = rate_control.points();
    extractor.set_control_points(next);  // within the extractor's range: configure() clamps
    stats.control_points = next;
    ++stats.control_point_changes;
    const double error_mm = 1e3 * std::max(r.max_curve_error_m, r.max_primitive_error_m);
    if (rate_control.backoff() > 0) {
      spdlog::info("V2V sample {} B, error {:.1f} mm above the target even with {} control points: "
                   "back to {}, no change for the next {} samples",
                   r.bytes, error_mm, now, next, rate_control.backoff());
      return;
    }
    spdlog::info("V2V sample {} B, error {:.1f} mm{}: {} -> {} control points", r.bytes, error_mm,
                 r.error_within_target ? " with room to spare" : " above the target", now, next);
  }

  void configure_rate_control() {
    rate_control.configure(config.v2v.fit_to_sample, config.extractor.control_points,
                           config.v2v.min_control_points,
                           std::max(4, config.extractor.degree + 1));
    stats.control_points = rate_control.points();
  }

  void record_latency_parts(std::int64_t source_ns, std::int64_t arrival_ns,
                            std::int64_t start_ns, std::int64_t write_start_ns,
                            std::int64_t write_end_ns) {
    // A writer without a source timestamp (0) has no DDS-in part; the others are on pfsd's
    // clock alone.
    const std::int64_t in_ns = source_ns > 0 ? arrival_ns - source_ns : 0;
    dds_in_ms.add(static_cast<double>(in_ns) * 1e-6);
    queue_wait_ms.add(static_cast<double>(start_ns - arrival_ns) * 1e-6);
    processing_ms.add(static_cast<double>(write_start_ns - start_ns) * 1e-6);
    write_ms.add(static_cast<double>(write_end_ns - write_start_ns) * 1e-6);
    stats.dds_in_ns_sum += in_ns;
    stats.queue_wait_ns_sum += start_ns - arrival_ns;
    stats.processing_ns_sum += write_start_ns - start_ns;
    stats.map_write_ns_sum += write_end_ns - write_start_ns;
    ++stats.latency_samples;
  }

  void log_latency_parts() {
    if (dds_in_ms.count() == 0) return;
    spdlog::info(
        "latency parts over the last {} maps, p50/p99 ms: DDS in {:.3f}/{:.3f}, queue wait "
        "{:.3f}/{:.3f}, processing {:.3f}/{:.3f}, map write {:.3f}/{:.3f}",
        dds_in_ms.count(), dds_in_ms.percentile(0.5), dds_in_ms.percentile(0.99),
        queue_wait_ms.percentile(0.5), queue_wait_ms.percentile(0.99),
        processing_ms.percentile(0.5), processing_ms.percentile(0.99), write_ms.percentile(0.5),
        write_ms.percentile(0.99));
  }

  // --- periodic work --------------------------------------------------------------------------

  void fill_input(pfs_msgs::msg::InputStatus& in, const InputHealth& h, double rate_hz,
                  std::int64_t now) {
    assign_bounded(in.topic(), h.topic());
    in.rate_hz(static_cast<float>(rate_hz));
    in.received(h.received_count());
    in.accepted(h.accepted_count());
    in.stale(h.stale(now));
    const double age = h.age_s(now);
    in.age_s(std::isfinite(age) ? static_cast<float>(age) : -1.0f);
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

  std::string summary(std::int64_t now) {
    char points_note[48] = "";
    const int points = extractor.options().control_points;
    if (points != config.extractor.control_points)
      std::snprintf(points_note, sizeof points_note, " (%d control points)", points);
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "%s: map %.1f Hz, pipeline p50 %.2f ms p99 %.2f ms, latency p50 %.2f ms, "
                  "V2V %zu B%s, rejected %llu, overruns %llu%s",
                  inputs_stale(now) ? "degraded" : "ok", last_map_rate_hz,
                  pipeline_ms.percentile(0.5), pipeline_ms.percentile(0.99),
                  latency_ms.percentile(0.5), last_v2v_bytes, points_note,
                  static_cast<unsigned long long>(radar_health.rejected_total() +
                                                  stereo_health.rejected_total() +
                                                  ego_health.rejected_total()),
                  static_cast<unsigned long long>(stats.overruns.load()),
                  radar_health.stale(now) ? " [radar stale]" : "");
    return buf;
  }

  void publish_status(std::int64_t now) {
    const double dt_s = last_status_mono_ns == 0
                            ? config.service.status_period_s
                            : static_cast<double>(mono_ns() - last_status_mono_ns) * 1e-9;
    last_map_rate_hz = map_rate.update(stats.maps_published.load(), now);
    status_msg.header().stamp(to_msg_time(now));
    status_msg.header().frame_id(config.service.world_frame_id);
    status_msg.vehicle_id(static_cast<std::uint32_t>(config.service.vehicle_id));
    status_msg.state(stats.cycles == 0 ? 0 : (inputs_stale(now) ? 2 : 1));
    status_msg.inputs().resize(3);
    fill_input(status_msg.inputs()[0], radar_health, radar_rate.update(radar_health.accepted_count(), now), now);
    fill_input(status_msg.inputs()[1], stereo_health, stereo_rate.update(stereo_health.accepted_count(), now), now);
    fill_input(status_msg.inputs()[2], ego_health, ego_rate.update(ego_health.accepted_count(), now), now);
    status_msg.cycles(stats.cycles);
    status_msg.overruns(stats.overruns);
    status_msg.pipeline_ms_p50(static_cast<float>(pipeline_ms.percentile(0.5)));
    status_msg.pipeline_ms_p99(static_cast<float>(pipeline_ms.percentile(0.99)));
    status_msg.latency_ms_p50(static_cast<float>(latency_ms.percentile(0.5)));
    status_msg.latency_ms_p99(static_cast<float>(latency_ms.percentile(0.99)));
    status_msg.map_rate_hz(static_cast<float>(last_map_rate_hz));
    status_msg.maps_published(stats.maps_published);
    status_msg.v2v_published(stats.v2v_published);
    status_msg.v2v_bytes_per_s(
        static_cast<float>(static_cast<double>(v2v_bytes_total - v2v_bytes_at_last_status) /
                           std::max(dt_s, 1e-3)));
    v2v_bytes_at_last_status = v2v_bytes_total;
    status_msg.v2v_sample_bytes(static_cast<float>(last_v2v_bytes));
    status_msg.v2v_error_m(static_cast<float>(last_v2v_error_m));
    status_msg.v2v_above_target(stats.v2v_above_target);
    status_msg.control_points(static_cast<std::uint16_t>(extractor.options().control_points));
    const std::string line = summary(now);
    assign_bounded(status_msg.summary(), line.substr(0, bounds::kSummaryChars));
    status_writer->write(status_msg);
    notifier.status(line);
  }

  void publish_grid(std::int64_t now) {
    const pfs::OccupancyGrid& g = mapper.grid();
    grid_data.stamp_ns = now;
    grid_data.width = static_cast<std::uint32_t>(g.width());
    grid_data.height = static_cast<std::uint32_t>(g.height());
    grid_data.resolution_m = g.resolution_m();
    const pfs::Vec2 origin = g.origin_in_world_m();
    grid_data.origin = {origin.x(), origin.y(), 0.0};
    g.to_occupancy_int8(grid_data.data);
    to_msg(grid_data, config.service.world_frame_id, grid_msg);
    grid_writer->write(grid_msg);
  }

  void reload() {
    ++stats.reloads;
    notifier.reloading();
    try {
      DaemonConfig fresh = load_daemon_config(config.path);
      extractor.set_options(fresh.extractor);
      config.extractor = fresh.extractor;
      config.v2v.fit_to_sample = fresh.v2v.fit_to_sample;  // rate control restarts from the file
      config.v2v.min_control_points = fresh.v2v.min_control_points;
      configure_rate_control();
      config.pipeline.cycle_budget_ms = fresh.pipeline.cycle_budget_ms;
      spdlog::info("reloaded the algorithm options from {}", config.path);
    } catch (const std::exception& e) {
      ++stats.reloads_rejected;
      spdlog::error("reload rejected, the old options stay: {}", e.what());
    }
    notifier.status(summary(wall_ns()));
    notifier.ready(summary(wall_ns()));
  }

  int run() {
    const RealtimeReport rt = apply_realtime(config.realtime);
    for (const auto& w : rt.warnings) spdlog::warn("{}", w);
    if (rt.fifo) spdlog::info("pipeline thread runs SCHED_FIFO at priority {}", config.realtime.fifo_priority);
    const auto watchdog_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                 notifier.watchdog_interval())
                                 .count();
    notifier.ready("running, waiting for sensor data");
    spdlog::info("pfsd {} running: vehicle {}, domain {}, V2V {}", PFS_VERSION,
                 config.service.vehicle_id, config.service.domain_id,
                 config.v2v.enabled ? "on" : "off");
    const auto status_ns = static_cast<std::int64_t>(config.service.status_period_s * 1e9);
    const auto grid_ns = static_cast<std::int64_t>(config.service.debug_grid_period_s * 1e9);
    while (!flags.stop.load()) {
      {
        std::unique_lock<std::mutex> lock(wake_mutex);
        wake.wait_for(lock, std::chrono::milliseconds(5), [this] { return woken; });
        woken = false;
      }
      if (flags.reload.exchange(false)) reload();
      run_cycle();
      const std::int64_t mono = mono_ns();
      const std::int64_t now = wall_ns();
      if (mono - last_status_mono_ns >= status_ns) {
        publish_status(now);
        last_status_mono_ns = mono;
      }
      if (grid_writer && mono - last_grid_mono_ns >= grid_ns) {
        publish_grid(now);
        last_grid_mono_ns = mono;
      }
      // The watchdog is fed from this loop, so a stuck pipeline stops feeding it.
      if (watchdog_ns > 0 && mono - last_watchdog_mono_ns >= watchdog_ns / 4) {
        notifier.watchdog();
        last_watchdog_mono_ns = mono;
      }
    }
    notifier.stopping();
    log_latency_parts();
    spdlog::info("stopping: {} maps, {} V2V samples, {} overruns", stats.maps_published.load(),
                 stats.v2v_published.load(), stats.overruns.load());
    return 0;
  }
};

Daemon::Daemon(DaemonConfig config, SignalFlags& flags)
    : impl_(std::make_unique<Impl>(std::move(config), flags)) {}
Daemon::~Daemon() = default;
int Daemon::run() { return impl_->run(); }
const DaemonStats& Daemon::stats() const { return impl_->stats; }

}  // namespace pfsd
