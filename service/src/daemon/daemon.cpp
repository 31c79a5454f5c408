#include "pfsd/daemon/daemon.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <optional>

#include <pthread.h>
#include <sched.h>

#include "nav_msgs/msg/OccupancyGridPubSubTypes.h"
#include "pfs/cooperative.hpp"
#include "pfs/pipeline/map_pipeline.hpp"
#include "pfs_msgs/msg/DisparityImagePubSubTypes.h"
#include "pfs_msgs/msg/EgoMotionPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapV2VPubSubTypes.h"
#include "pfs_msgs/msg/RadarScanPubSubTypes.h"
#include "pfs_msgs/msg/ReceivedPfsMapPubSubTypes.h"
#include "geometry_msgs/msg/PoseWithCovarianceStampedPubSubTypes.h"
#include "pfs_msgs/msg/StatusPubSubTypes.h"
#include "sensor_msgs/msg/LaserScanPubSubTypes.h"
#include "pfsd/daemon/config_reloader.hpp"
#include "pfsd/daemon/inputs.hpp"
#include "pfsd/daemon/radio_watch.hpp"
#include "pfsd/daemon/status_report.hpp"
#include "pfsd/daemon/tuning.hpp"
#include "pfsd/daemon/v2v_link.hpp"
#include "pfsd/daemon/v2v_placer.hpp"
#include "pfsd/daemon/v2v_receiver.hpp"
#include "pfsd/daemon/v2v_sender.hpp"
#include "pfsd/dds/cdr.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/dds.hpp"
#include "pfsd/dds/msg_bounds.hpp"
#include "pfsd/dds/raw_io.hpp"
#include "pfsd/dds/socket_buffers.hpp"
#include "pfsd/dds/topic_table.hpp"
#include "pfsd/dds/topics.hpp"

namespace pfsd {
namespace {

std::int64_t to_ns(const eprosima::fastrtps::rtps::Time_t& t) {
  return static_cast<std::int64_t>(t.seconds()) * 1'000'000'000 + t.nanosec();
}

WriterId writer_id(const eprosima::fastrtps::rtps::InstanceHandle_t& handle) {
  WriterId id{};
  const eprosima::fastrtps::rtps::octet* bytes = handle.value;
  std::copy_n(bytes, id.size(), id.begin());
  return id;
}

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

/// The driver: the pipeline thread's loop around the MapPipeline. Inputs come from the DDS
/// readers through Inputs; what the pipeline makes goes to the writers here; Status is built by
/// StatusReport. Every piece of state is the pipeline thread's except Inputs and the stats.
struct Daemon::Impl : pfs::PipelineSink {
  using RadarSlot = Input<pfs::RadarScan>::SlotT;
  using DisparitySlot = Input<pfs::DisparityImage>::SlotT;
  using LaserSlot = Input<pfs::LaserScan>::SlotT;

  DaemonConfig config;
  SignalFlags& flags;
  SystemdNotifier notifier;
  DaemonStats stats;
  Inputs inputs;
  std::mutex wake_mutex;
  std::condition_variable wake;
  bool woken = false;
  // Reads and checks the file on SIGHUP on a thread of its own; the pipeline only swaps it in.
  ConfigReloader reloader{config.path};

  // Pipeline thread.
  pfs::MapPipeline pipeline;
  V2vSender v2v;
  StatusReport status;
  RateLimitedLog extraction_log{tuning::kWarningLogPeriodNs};
  pfs_msgs::msg::PfsMap map_msg;
  OccupancyGridData grid_data;
  nav_msgs::msg::OccupancyGrid grid_msg;
  std::int64_t cycle_start_mono = 0;  // of the measurement being processed
  std::int64_t cycle_start_wall = 0;
  std::int64_t last_status_mono_ns = 0;
  std::int64_t last_grid_mono_ns = 0;
  std::int64_t last_watchdog_mono_ns = 0;
  // Other vehicles' samples: read from their bytes, checked and counted (V2V DDS thread), then
  // placed in our frame (pipeline thread).
  V2vPlacer placer;
  std::optional<pfs::geo::EnuFrame> enu;  // shared_frame's plane (none: not configured)
  pfs_msgs::msg::ReceivedPfsMap gone_msg;  // the key of an unregistered vehicle
  V2vReceiver v2v_in;
  // v2v.radio: separate. The radio process' Status (in-vehicle DDS thread).
  RadioWatch radio_watch;
  // Our V2V sample as bytes (pipeline thread), capacity reused.
  dds::RawSample v2v_out;
  // cooperative.enabled: the received maps fused into a copy of the ego grid (pipeline thread).
  std::optional<pfs::CooperativeMapper> cooperative;
  std::vector<pfs::CooperativeInput> cooperative_inputs;
  pfs_msgs::msg::PfsMap cooperative_msg;

  // DDS entities: declared last so they are destroyed first (no callback outlives the state).
  std::unique_ptr<dds::Participant> participant;
  // v2v.radio: in_process. The V2V participant, its writer and reader, by bytes (RawType): one
  // type per participant, and the reader must see the samples that are not a PfsMapV2V.
  V2vLink v2v_link;
  std::unique_ptr<dds::Writer<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType>> map_writer;
  std::unique_ptr<dds::Writer<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType>>
      cooperative_writer;
  // v2v.radio: separate. Our samples go to the radio process on the in-vehicle domain.
  std::unique_ptr<dds::RawWriter> v2v_outbox;
  std::unique_ptr<dds::Reader<pfs_msgs::msg::Status, pfs_msgs::msg::StatusPubSubType>>
      radio_status_reader;
  // v2v.radio: separate. The other vehicles' samples the radio process accepted.
  std::unique_ptr<dds::RawReader> v2v_inbox;
  dds::RawWriter* v2v_writer = nullptr;  // where our V2V samples are written: one of the above
  std::unique_ptr<dds::Writer<pfs_msgs::msg::Status, pfs_msgs::msg::StatusPubSubType>>
      status_writer;
  std::unique_ptr<dds::Writer<nav_msgs::msg::OccupancyGrid, nav_msgs::msg::OccupancyGridPubSubType>>
      grid_writer;
  std::unique_ptr<dds::Reader<pfs_msgs::msg::RadarScan, pfs_msgs::msg::RadarScanPubSubType>>
      radar_reader;
  std::unique_ptr<
      dds::Reader<pfs_msgs::msg::DisparityImage, pfs_msgs::msg::DisparityImagePubSubType>>
      disparity_reader;
  std::unique_ptr<dds::Reader<pfs_msgs::msg::EgoMotion, pfs_msgs::msg::EgoMotionPubSubType>>
      ego_reader;
  std::unique_ptr<dds::Reader<sensor_msgs::msg::LaserScan, sensor_msgs::msg::LaserScanPubSubType>>
      laser_reader;
  std::unique_ptr<dds::Reader<geometry_msgs::msg::PoseWithCovarianceStamped,
                              geometry_msgs::msg::PoseWithCovarianceStampedPubSubType>>
      global_pose_reader;
  std::unique_ptr<
      dds::Writer<pfs_msgs::msg::ReceivedPfsMap, pfs_msgs::msg::ReceivedPfsMapPubSubType>>
      received_writer;

  Impl(DaemonConfig c, SignalFlags& f)
      : config(std::move(c)),
        flags(f),
        inputs(config),
        pipeline(pipeline_options(config)),
        v2v(config),
        status(config),
        placer(config),
        enu(enu_frame(config.shared_frame)),
        v2v_in(static_cast<std::uint32_t>(config.service.vehicle_id), tuning::kV2vTimeoutS),
        radio_watch(static_cast<std::uint32_t>(config.service.vehicle_id),
                    std::max(tuning::kRadioMinTimeoutS,
                             tuning::kRadioTimeoutPeriods * config.service.status_period_s)) {
    v2v_out.bytes.reserve(tuning::kV2vPayloadReserve);
    if (config.v2v.enabled && config.v2v.subscribe) {  // in this process or from pfsd-radio
      v2v_in.enable_handoff(static_cast<std::size_t>(config.v2v.receive.queue_slots),
                            placer.health());
    }
    stats.control_points = v2v.control_points();
    const auto w = static_cast<std::size_t>(config.mapping.grid.width_cells());
    const auto h = static_cast<std::size_t>(config.mapping.grid.height_cells());
    grid_data.data.resize(w * h);
    inputs.set_notify([this] {
      {
        std::lock_guard<std::mutex> lock(wake_mutex);
        woken = true;
      }
      wake.notify_one();
    });
    {
      // DDS threads on SCHED_FIFO too when the pipeline gets it, one below it so the pipeline
      // thread is never preempted by a reception; run() reports whether it was allowed.
      const ScopedFifo fifo(std::max(0, config.realtime.fifo_priority - 1));
      create_entities();
    }
  }

  // --- DDS set-up -----------------------------------------------------------------------------

  void create_entities() {
    dds::load_profiles(config.service.qos_file);
    const dds::Transport transport = dds::transport_from_name(config.service.transport);
    dds::ParticipantOptions po;
    po.domain_id = config.service.domain_id;
    po.name = "pfsd." + std::to_string(config.service.vehicle_id);
    po.profile = profiles::kParticipant;
    po.transport = transport;
    // Sized for the largest image (issue #24): an OS default buffer lost most large images.
    po.socket_buffer_bytes = in_vehicle_socket_buffer_bytes(config);
    for (const auto& w :
         dds::socket_buffer_warnings(po.socket_buffer_bytes, dds::read_socket_buffer_caps()))
      spdlog::warn("{}", w);
    spdlog::info("in-vehicle participant: UDP socket buffers of {} bytes", po.socket_buffer_bytes);
    participant = std::make_unique<dds::Participant>(po);

    map_writer = std::make_unique<std::decay_t<decltype(*map_writer)>>(
        *participant, topics::kPfsMap, profiles::kMapWriter);
    if (config.cooperative.enabled) {
      cooperative.emplace(cooperative_options(config.cooperative),
                          pipeline_options(config).extractor);
      cooperative_writer = std::make_unique<std::decay_t<decltype(*cooperative_writer)>>(
          *participant, topics::kPfsMapCooperative, profiles::kMapWriter);
    }
    status_writer = std::make_unique<std::decay_t<decltype(*status_writer)>>(
        *participant, topics::kStatus, profiles::kStatusWriter);
    if (config.service.debug_grid) {
      grid_writer = std::make_unique<std::decay_t<decltype(*grid_writer)>>(
          *participant, topics::kGrid, profiles::kGridWriter);
    }
    if (config.v2v.enabled && config.v2v.radio == "separate") {
      // The radio process owns the V2V participant (docs/security.md); it reads our samples
      // from the outbox and says on rt/pfs/radio/status what it sent and heard.
      dds::RawOptions oo;
      oo.max_bytes = tuning::kV2vMaxReceivedBytes;
      oo.max_write_bytes = static_cast<std::uint32_t>(bounds::kV2vSampleBytes);
      v2v_outbox =
          std::make_unique<dds::RawWriter>(*participant, *topics::find(topics::kV2vOutbox), oo);
      v2v_writer = v2v_outbox.get();
      radio_status_reader = std::make_unique<std::decay_t<decltype(*radio_status_reader)>>(
          *participant, topics::kRadioStatus, profiles::kStatusReader,
          [this](const pfs_msgs::msg::Status& s, const dds::fdds::SampleInfo&) {
            radio_watch.heard(s, mono_ns());
          });
      if (config.v2v.subscribe) {
        dds::RawOptions io;
        io.max_bytes = tuning::kV2vMaxReceivedBytes;
        v2v_inbox = std::make_unique<dds::RawReader>(
            *participant, *topics::find(topics::kV2vInbox),
            [this](const dds::RawSample& sample, const dds::fdds::SampleInfo&) {
              // Decoded and checked again: pfsd trusts no other process with its state.
              v2v_in.admit(sample.bytes, false, wall_ns());
            },
            io);
      }
    } else if (config.v2v.enabled) {
      v2v_link = make_v2v_link(config, [this](const dds::RawSample& sample, bool own) {
        // Checked and counted (the map fusion of V2V maps is not part of pfsd; consumers
        // subscribe to rt/pfs/v2v themselves).
        const V2vReceiver::Outcome o = v2v_in.admit(sample.bytes, own, wall_ns());
        if (o == V2vReceiver::Outcome::kAccepted) ++stats.v2v_received;
        if (o == V2vReceiver::Outcome::kRejected) ++stats.v2v_rejected;
      });
      v2v_writer = v2v_link.writer.get();
    }

    radar_reader = std::make_unique<std::decay_t<decltype(*radar_reader)>>(
        *participant, topics::kRadarScan, profiles::kSensorRadarReader,
        [this](const pfs_msgs::msg::RadarScan& msg, const dds::fdds::SampleInfo& info) {
          inputs.radar.admit(msg, to_ns(info.source_timestamp));
        });
    disparity_reader = std::make_unique<std::decay_t<decltype(*disparity_reader)>>(
        *participant, topics::kDisparity, profiles::kSensorDisparityReader,
        [this](const pfs_msgs::msg::DisparityImage& msg, const dds::fdds::SampleInfo& info) {
          inputs.stereo.admit(msg, to_ns(info.source_timestamp));
        });
    ego_reader = std::make_unique<std::decay_t<decltype(*ego_reader)>>(
        *participant, topics::kEgoMotion, profiles::kEgoMotionReader,
        [this](const pfs_msgs::msg::EgoMotion& msg, const dds::fdds::SampleInfo& info) {
          inputs.ego.admit(msg, to_ns(info.source_timestamp), writer_id(info.publication_handle));
        });
    if (config.shared_frame.enabled) {
      global_pose_reader = std::make_unique<std::decay_t<decltype(*global_pose_reader)>>(
          *participant, topics::kGlobalPose, profiles::kGlobalPoseReader,
          [this](const geometry_msgs::msg::PoseWithCovarianceStamped& msg,
                 const dds::fdds::SampleInfo& info) {
            inputs.global_pose.admit(msg, to_ns(info.source_timestamp));
          });
    }
    if (v2v_in.handoff() != nullptr && config.v2v.receive.publish) {
      received_writer = std::make_unique<std::decay_t<decltype(*received_writer)>>(
          *participant, topics::kV2vReceived, profiles::kV2vReceivedWriter);
    }
    if (config.laser.enabled) {
      laser_reader = std::make_unique<std::decay_t<decltype(*laser_reader)>>(
          *participant, topics::kLaserScan, profiles::kSensorLaserReader,
          [this](const sensor_msgs::msg::LaserScan& msg, const dds::fdds::SampleInfo& info) {
            inputs.laser.admit(msg, to_ns(info.source_timestamp));
          });
    }
  }

  // --- pipeline -------------------------------------------------------------------------------

  void drain_ego_motion() {
    const bool check_future = config.pipeline.check_future_stamps;
    auto& queue = inputs.ego.queue();
    while (auto* slot = queue.take()) {
      const pfs::SampleError e = pipeline.add_ego_motion(
          slot->sample, check_future ? std::optional<pfs::StampNs>(wall_ns()) : std::nullopt);
      if (e == pfs::SampleError::kNone) {
        inputs.ego.health().accepted(wall_ns());
      } else {
        inputs.ego.rejected(e, "ego-motion sample not integrated");
      }
      queue.release(slot);
    }
  }

  /// Global poses after the ego-motion that places them (the odometry pose at their stamp).
  void drain_global_pose() {
    const bool check_future = config.pipeline.check_future_stamps;
    auto& queue = inputs.global_pose.queue();
    while (auto* slot = queue.take()) {
      const pfs::SampleError e = pipeline.add_global_pose(
          slot->sample, check_future ? std::optional<pfs::StampNs>(wall_ns()) : std::nullopt);
      if (e == pfs::SampleError::kNone) {
        inputs.global_pose.health().accepted(wall_ns());
      } else {
        inputs.global_pose.rejected(e, "global pose not used for the shared frame");
      }
      queue.release(slot);
    }
  }

  /// Other vehicles' decoded samples: placed in our odometry frame, kept, published. The queue
  /// is bounded (v2v.receive.queue_slots), so is the work per cycle.
  void drain_received() {
    SlotQueue<DecodedV2v>* queue = v2v_in.handoff();
    if (queue == nullptr) return;
    // A vehicle not heard from for v2v.receive.max_age_s is forgotten, table and topic.
    placer.maps().expire(wall_ns(), config.v2v.receive.max_age_s, [this](std::uint32_t id) {
      unregister_received(id);
    });
    while (DecodedV2v* slot = queue->take()) {
      const std::int64_t now = wall_ns();
      const pfs::PlacedMap* placed =
          placer.place(slot->map, slot->header.vehicle_id,
                       sender_pose(slot->header, enu ? &*enu : nullptr),
                       pipeline.shared_frame(), pipeline.mapper().ego_motion().latest_pose(),
                       now);
      queue->release(slot);
      if (!received_writer) continue;
      if (const std::optional<std::uint32_t> gone = placer.take_evicted())
        unregister_received(*gone);
      if (placed == nullptr) continue;
      try {
        if (received_writer->write(placer.to_message(*placed))) ++stats.v2v_placed_published;
      } catch (const std::invalid_argument& e) {  // cannot happen: decoded maps are in bounds
        spdlog::error("placed map not published: {}", e.what());
      }
    }
  }

  /// The table forgot that vehicle: so does rt/pfs/v2v/received (its instance would hold a
  /// slot of the writer's bounded history for good, and late joiners would get its old map).
  void unregister_received(std::uint32_t vehicle_id) {
    if (!received_writer) return;
    gone_msg.vehicle_id(vehicle_id);
    received_writer->get()->unregister_instance(&gone_msg, dds::fdds::HANDLE_NIL);
  }

  void run_cycle() {
    drain_ego_motion();
    drain_global_pose();
    take_all(inputs.radar);
    take_all(inputs.stereo);
    take_all(inputs.laser);
    pipeline.process(wall_ns(), *this);
    drain_received();
  }

  /// Hands every queued sample of an input to the pipeline. The pipeline holds at most every
  /// slot of every input (max_pending), so a refusal cannot happen; were it to, the slot goes
  /// back and the sample is counted, never leaked.
  template <class T>
  void take_all(Input<T>& input) {
    while (auto* s = input.queue().take()) {
      if (!pipeline.push(pfs::Measurement::of(s->sample, s->arrival_ns, s))) {
        input.health().rejected(RejectCatalogue::kQueueOverflow);
        input.queue().release(s);
      }
    }
  }

  // PipelineSink: what the pipeline does with each measurement.
  template <class F>
  void per_input(const pfs::Measurement& m, F&& f) {
    switch (m.sensor()) {
      case pfs::Sensor::kRadar: f(inputs.radar, static_cast<RadarSlot*>(m.tag)); break;
      case pfs::Sensor::kStereo: f(inputs.stereo, static_cast<DisparitySlot*>(m.tag)); break;
      case pfs::Sensor::kLaser: f(inputs.laser, static_cast<LaserSlot*>(m.tag)); break;
    }
  }

  void started(const pfs::Measurement&) override {
    cycle_start_mono = mono_ns();
    cycle_start_wall = wall_ns();
  }
  void rejected(const pfs::Measurement& m, pfs::SampleError e) override {
    per_input(m, [&](auto& input, auto*) {
      input.rejected(e, std::string(pfs::to_string(m.sensor())) + " measurement not inserted");
    });
  }
  void inserted(const pfs::Measurement& m, const pfs::MapperUpdate&) override {
    per_input(m, [&](auto& input, auto*) { input.health().accepted(wall_ns()); });
  }
  void extraction_failed(const pfs::Measurement&, const char* what) override {
    extraction_log.warn(std::string("extraction failed: ") + what);
  }
  void map_skipped(const pfs::Measurement&, pfs::MapSkip why) override {
    // Counted (Status summary), not logged: a late scan among several sensors is normal.
    if (why == pfs::MapSkip::kRateLimit) {
      ++stats.maps_rate_limited;
    } else {
      ++stats.maps_skipped_stamp_order;
    }
  }
  void done(const pfs::Measurement& m) override {
    per_input(m, [&](auto& input, auto* slot) { input.queue().release(slot); });
  }
  void map(const pfs::Measurement& m, const pfs::PipelineMap& out) override {
    std::int64_t source_ns = 0, arrival_ns = 0;
    per_input(m, [&](auto&, auto* slot) {
      source_ns = slot->source_ns;
      arrival_ns = slot->arrival_ns;
    });
    publish_map(out.map, out.shared, source_ns, arrival_ns);
    if (cooperative) publish_cooperative(out);
  }

  /// The cooperative map of this ego map: the latest placed map of each vehicle, aged on our
  /// clock, fused into a copy of the grid the ego map came from (docs/v2v.md "Fusion").
  void publish_cooperative(const pfs::PipelineMap& out) {
    const std::int64_t now = wall_ns();
    cooperative_inputs.clear();
    for (const pfs::PlacedMap& p : placer.maps().current()) {
      const double age_s = static_cast<double>(now - p.stamp_ns) * 1e-9;
      cooperative_inputs.push_back(
          {p.vehicle_id, &p.map, age_s, p.sigma_position_m, p.sigma_yaw_rad});
    }
    try {
      pfs::CooperativeReport report;
      const pfs::PfsMap& map = cooperative->update(out.grid, out.map, cooperative_inputs, &report);
      to_msg(map, map_parameters(config), inputs.stale(now), config.service.world_frame_id,
             cooperative_msg);
      if (cooperative_writer->write(cooperative_msg)) ++stats.cooperative_published;
      stats.cooperative_maps_fused = report.maps_used;
    } catch (const std::invalid_argument& e) {  // the extractor refused the fused grid
      extraction_log.warn(std::string("cooperative map not made: ") + e.what());
    }
  }

  void publish_map(const pfs::PfsMap& map, const std::optional<pfs::SharedPlacement>& shared,
                   std::int64_t source_ns, std::int64_t arrival_ns) {
    const bool stale = inputs.stale(wall_ns());
    to_msg(map, map_parameters(config), stale, config.service.world_frame_id, map_msg);
    const std::int64_t write_start = wall_ns();
    const bool written = map_writer->write(map_msg);
    const std::int64_t write_end = wall_ns();
    if (written) {
      ++stats.maps_published;
      status.latency_parts(source_ns, arrival_ns, cycle_start_wall, write_start, write_end, stats);
    }
    if (v2v_writer && v2v.due(map.stamp_ns)) send_v2v(map, shared);
    ++stats.cycles;
    v2v.map_done();
    const double cycle_ms = static_cast<double>(mono_ns() - cycle_start_mono) * 1e-6;
    if (cycle_ms > config.pipeline.cycle_budget_ms) ++stats.overruns;
    status.map_done(cycle_ms, source_ns, wall_ns());
  }

  void send_v2v(const pfs::PfsMap& map, const std::optional<pfs::SharedPlacement>& shared) {
    try {
      dds::serialize_reusing(v2v.encode(map, shared), v2v_out.bytes);
      const bool written = v2v_writer->write(v2v_out);
      if (!written && v2v_out.bytes.size() > bounds::kV2vSampleBytes) {
        spdlog::error("V2V sample of {} bytes not sent: above the {}-byte bound",
                      v2v_out.bytes.size(), bounds::kV2vSampleBytes);
      }
      const std::optional<int> points = v2v.sent(map.stamp_ns, written);
      if (written) {
        stats.v2v_published = v2v.published();
        stats.v2v_above_target = v2v.above_target();
      }
      if (points) {
        pipeline.extractor().set_control_points(*points);  // within range: configure() clamps
        stats.control_points = *points;
        ++stats.control_point_changes;
      }
    } catch (const std::logic_error& e) {  // invalid_argument, or length_error: no fit
      spdlog::error("V2V encoding failed: {}", e.what());
    }
  }

  // --- periodic work --------------------------------------------------------------------------

  /// Bytes that were not a sample of an input's type are counted by its reader's type
  /// (dds::SafeType, on the middleware's thread): their totals go into the inputs' health.
  void sync_undecodable() {
    if (radar_reader) inputs.radar.health().set_undecodable(radar_reader->undecodable());
    if (disparity_reader) inputs.stereo.health().set_undecodable(disparity_reader->undecodable());
    if (ego_reader) inputs.ego.health().set_undecodable(ego_reader->undecodable());
    if (laser_reader) inputs.laser.health().set_undecodable(laser_reader->undecodable());
    if (global_pose_reader)
      inputs.global_pose.health().set_undecodable(global_pose_reader->undecodable());
  }

  StatusReport::Snapshot snapshot() const {
    return {inputs,
            stats,
            v2v_writer ? &v2v : nullptr,
            pipeline.extractor().options().control_points,
            v2v_link.reader ? &v2v_in : nullptr,
            radio_status_reader ? &radio_watch : nullptr,
            &pipeline.mapper().ground_plane(),
            config.shared_frame.enabled ? &pipeline.shared_frame() : nullptr,
            v2v_in.hands_off() ? &placer : nullptr};
  }

  void publish_status(std::int64_t now) {
    sync_undecodable();
    const pfs_msgs::msg::Status& msg = status.build(now, snapshot());
    status_writer->write(msg);
    notifier.status(msg.summary().to_string());
  }

  void publish_grid(std::int64_t now) {
    const pfs::OccupancyGrid& g = pipeline.mapper().grid();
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

  /// Swaps in a configuration the reloader has read and checked (the pipeline thread never
  /// reads or parses a file), or counts and logs why it was rejected; the old options stay.
  void reload(ConfigReloader::Result& result) {
    if (!result.config) {
      ++stats.reloads_rejected;
      ++stats.reloads;  // after reloads_rejected: a reader that sees the reload sees its outcome
      spdlog::error("reload rejected, the old options stay: {}", result.error);
    } else {
      const DaemonConfig& fresh = *result.config;
      pipeline.extractor().set_options(fresh.extractor);
      config.extractor = fresh.extractor;
      config.v2v.fit_to_sample = fresh.v2v.fit_to_sample;  // rate control restarts from the file
      config.v2v.min_control_points = fresh.v2v.min_control_points;
      v2v.configure(config);
      stats.control_points = v2v.control_points();
      config.pipeline.cycle_budget_ms = fresh.pipeline.cycle_budget_ms;
      ++stats.reloads;
      spdlog::info("reloaded the algorithm options from {}", config.path);
    }
    notifier.status(status.summary(wall_ns(), snapshot()));
    notifier.ready(status.summary(wall_ns(), snapshot()));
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
        wake.wait_for(lock, tuning::kLoopPeriod, [this] { return woken; });
        woken = false;
      }
      if (flags.reload.exchange(false)) {
        notifier.reloading();
        reloader.request();
      }
      if (auto done = reloader.take()) reload(*done);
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
      if (watchdog_ns > 0 &&
          mono - last_watchdog_mono_ns >= watchdog_ns / tuning::kWatchdogFeedsPerInterval) {
        notifier.watchdog();
        last_watchdog_mono_ns = mono;
      }
    }
    notifier.stopping();
    status.log_latency_parts();
    spdlog::info("stopping: {} maps, {} V2V samples, {} overruns, maps skipped: {} late stamps, "
                 "{} rate limit",
                 stats.maps_published.load(), stats.v2v_published.load(), stats.overruns.load(),
                 stats.maps_skipped_stamp_order.load(), stats.maps_rate_limited.load());
    if (v2v_link.reader) spdlog::info("V2V heard: {}", v2v_in.describe());
    if (radio_status_reader) {
      spdlog::info("radio process: {}, came back {} times", radio_watch.up(mono_ns()) ? "up" : "down",
                   radio_watch.returns());
    }
    // What reached pfsd at all, per sensor input (arrivals a lossy network let through).
    spdlog::info("inputs received: radar {}, stereo {}, ego-motion {}, laser {}",
                 inputs.radar.health().received_count(), inputs.stereo.health().received_count(),
                 inputs.ego.health().received_count(), inputs.laser.health().received_count());
    return 0;
  }
};

Daemon::Daemon(DaemonConfig config, SignalFlags& flags)
    : impl_(std::make_unique<Impl>(std::move(config), flags)) {}
Daemon::~Daemon() = default;
int Daemon::run() { return impl_->run(); }
const DaemonStats& Daemon::stats() const { return impl_->stats; }

}  // namespace pfsd
