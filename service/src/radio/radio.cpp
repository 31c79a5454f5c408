#include "pfsd/radio/radio.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include "pfs_msgs/msg/StatusPubSubTypes.h"
#include "pfsd/daemon/health.hpp"
#include "pfsd/daemon/inputs.hpp"
#include "pfsd/daemon/status_report.hpp"
#include "pfsd/daemon/tuning.hpp"
#include "pfsd/daemon/v2v_link.hpp"
#include "pfsd/daemon/v2v_receiver.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/msg_bounds.hpp"
#include "pfsd/dds/topic_table.hpp"
#include "pfsd/dds/topics.hpp"

namespace pfsd {

struct Radio::Impl {
  DaemonConfig config;
  SignalFlags& flags;
  SystemdNotifier notifier;
  RadioStats stats;
  std::uint32_t own_id;
  // Our samples from pfsd (in-vehicle: trusted, but checked before they go out).
  InputHealth outbox_health;
  RateLimitedLog outbox_log{tuning::kRejectLogPeriodNs};
  pfs_msgs::msg::PfsMapV2V outbox_msg;  // scratch of the outbox reader's thread
  // Other vehicles' samples (V2V DDS thread).
  V2vReceiver heard;
  RateMeter outbox_rate, heard_rate;
  std::atomic<std::uint64_t> forwarded_bytes{0};
  std::uint64_t bytes_at_last_status = 0;
  pfs_msgs::msg::Status status_msg;

  // DDS entities last: destroyed first, so no callback outlives the state above.
  std::unique_ptr<dds::Participant> vehicle;
  V2vLink link;
  std::unique_ptr<dds::RawReader> outbox;
  // Other vehicles' accepted samples, to pfsd (which places them in its frame).
  std::unique_ptr<dds::RawWriter> inbox;
  std::unique_ptr<dds::Writer<pfs_msgs::msg::Status, pfs_msgs::msg::StatusPubSubType>> status;

  Impl(DaemonConfig c, SignalFlags& f)
      : config(std::move(c)),
        flags(f),
        own_id(static_cast<std::uint32_t>(config.service.vehicle_id)),
        outbox_health(topics::kV2vOutbox, tuning::kV2vTimeoutS, false),
        heard(own_id, tuning::kV2vTimeoutS) {
    if (!config.v2v.enabled || config.v2v.radio != "separate") {
      throw std::invalid_argument(
          "pfsd-radio runs the V2V side for pfsd when v2v.enabled is true and v2v.radio is "
          "\"separate\" in " + config.path);
    }
    outbox_msg.payload().reserve(bounds::kV2vPayloadBytes);
    dds::load_profiles(config.service.qos_file);
    dds::ParticipantOptions po;
    po.domain_id = config.service.domain_id;
    po.name = "pfsd.radio." + std::to_string(own_id);
    po.profile = profiles::kParticipant;
    po.transport = dds::transport_from_name(config.service.transport);
    vehicle = std::make_unique<dds::Participant>(po);
    {
      dds::RawOptions io;
      io.max_bytes = tuning::kV2vMaxReceivedBytes;
      io.max_write_bytes = static_cast<std::uint32_t>(bounds::kV2vSampleBytes);
      inbox = std::make_unique<dds::RawWriter>(*vehicle, *topics::find(topics::kV2vInbox), io);
    }
    link = make_v2v_link(config, [this](const dds::RawSample& sample, bool own) {
      if (heard.admit(sample.bytes, own, wall_ns()) == V2vReceiver::Outcome::kAccepted) {
        ++stats.heard_accepted;
        // Checked here (decoded, within its bound, not our id): pfsd decodes it again and
        // places it; the radio side never touches pfsd's state.
        inbox->write(sample);
      }
    });
    status = std::make_unique<std::decay_t<decltype(*status)>>(*vehicle, topics::kRadioStatus,
                                                              profiles::kStatusWriter);
    dds::RawOptions oo;
    oo.max_bytes = tuning::kV2vMaxReceivedBytes;
    outbox = std::make_unique<dds::RawReader>(
        *vehicle, *topics::find(topics::kV2vOutbox),
        [this](const dds::RawSample& sample, const dds::fdds::SampleInfo&) { forward(sample); },
        oo);
  }

  void refuse(RejectReason reason, const std::string& detail) {
    outbox_health.rejected(RejectCatalogue::index(reason));
    outbox_log.warn(std::string("rt/pfs/v2v/outbox: not sent (") +
                    std::string(reason_name(reason)) + "): " + detail);
  }

  /// Outbox DDS thread: our sample, checked (a PfsMapV2V of our vehicle id within its bound),
  /// goes out on the V2V link.
  void forward(const dds::RawSample& sample) {
    outbox_health.received();
    if (!read_v2v_sample(sample.bytes, outbox_msg)) {
      refuse(RejectReason::kMalformed, "not a PfsMapV2V sample");
      return;
    }
    if (outbox_msg.vehicle_id() != own_id) {
      refuse(RejectReason::kOutOfRange, "vehicle id " + std::to_string(outbox_msg.vehicle_id()) +
                                            " is not ours (" + std::to_string(own_id) + ")");
      return;
    }
    if (outbox_msg.payload().size() > bounds::kV2vPayloadBytes) {
      refuse(RejectReason::kBoundExceeded, "payload over its bound");
      return;
    }
    outbox_health.accepted(wall_ns());
    if (link.writer->write(sample)) {
      ++stats.forwarded;
      forwarded_bytes += sample.bytes.size();
    } else {
      ++stats.write_failed;
    }
  }

  void publish_status(double dt_s) {
    const std::int64_t now = wall_ns();
    status_msg.header().stamp(to_msg_time(now));
    status_msg.header().frame_id(config.service.world_frame_id);
    status_msg.vehicle_id(own_id);
    status_msg.state(1);
    status_msg.inputs().resize(2);
    fill_input_status(status_msg.inputs()[0], outbox_health,
                      outbox_rate.update(outbox_health.accepted_count(), now), now);
    fill_input_status(status_msg.inputs()[1], heard.health(),
                      heard_rate.update(heard.health().accepted_count(), now), now);
    status_msg.v2v_published(stats.forwarded.load());
    const std::uint64_t bytes = forwarded_bytes.load();
    status_msg.v2v_bytes_per_s(
        static_cast<float>(static_cast<double>(bytes - bytes_at_last_status) / std::max(dt_s, 1e-3)));
    bytes_at_last_status = bytes;
    const std::string line = summary();
    assign_bounded(status_msg.summary(), line.substr(0, bounds::kSummaryChars));
    status->write(status_msg);
    notifier.status(line);
  }

  std::string summary() const {
    return "radio: sent " + std::to_string(stats.forwarded.load()) + " (refused " +
           std::to_string(outbox_health.rejected_total()) + ", write failed " +
           std::to_string(stats.write_failed.load()) + "), heard " + heard.describe();
  }

  int run() {
    notifier.ready("radio running");
    spdlog::info("pfsd-radio {} running: vehicle {}, in-vehicle domain {}, V2V domain {}",
                 PFS_VERSION, own_id, config.service.domain_id, config.v2v.domain_id);
    const auto period = std::chrono::duration<double>(config.service.status_period_s);
    const auto watchdog = notifier.watchdog_interval() / tuning::kWatchdogFeedsPerInterval;
    auto next_status = std::chrono::steady_clock::now();
    auto next_watchdog = next_status;
    auto last_status = next_status;
    while (!flags.stop.load()) {
      const auto now = std::chrono::steady_clock::now();
      if (now >= next_status) {
        publish_status(std::chrono::duration<double>(now - last_status).count());
        last_status = now;
        next_status = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      }
      if (watchdog.count() > 0 && now >= next_watchdog) {
        notifier.watchdog();
        next_watchdog = now + watchdog;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));  // status and watchdog only
    }
    notifier.stopping();
    spdlog::info("pfsd-radio stopping: {}", summary());
    return 0;
  }
};

Radio::Radio(DaemonConfig config, SignalFlags& flags)
    : impl_(std::make_unique<Impl>(std::move(config), flags)) {}
Radio::~Radio() = default;
int Radio::run() { return impl_->run(); }
const RadioStats& Radio::stats() const { return impl_->stats; }

}  // namespace pfsd
