// Input admission: what the DDS threads do with a sample before the pipeline sees it. Each input
// checks a sample completely (structure and values the service can check) in a scratch sample of
// its own, and only then takes a slot, so a flood of samples that will be rejected cannot evict
// valid queued ones. Every sample that does not reach the pipeline is counted by reason: rejected
// by a check, no slot at all (queue_overflow), or a queued one dropped for a newer one
// (queue_evicted).
#pragma once

#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>

#include "pfs/mapping/sample_validation.hpp"
#include "pfs/sensor_data.hpp"
#include "pfsd/config/daemon_config.hpp"
#include "pfsd/daemon/health.hpp"
#include "pfsd/daemon/slot_queue.hpp"
#include "pfsd/daemon/writer_ownership.hpp"
#include "pfsd/dds/conversions.hpp"

namespace pfsd {

std::int64_t wall_ns();
std::int64_t mono_ns();

/// Whether a DDS source timestamp may be used for latency: neither ahead of the sample's
/// arrival (tuning::kSourceClockMaxAheadNs of clock offset allowed) nor older than
/// tuning::kSourceClockMaxAgeNs. A forged or wrong clock must not set the latency percentiles.
bool source_clock_plausible(std::int64_t source_ns, std::int64_t arrival_ns);

/// One input sample in its slot.
template <class T>
struct Slot {
  T sample;
  std::int64_t source_ns = 0;   ///< publication time at the writer (DDS source timestamp)
  std::int64_t arrival_ns = 0;  ///< wall time of arrival
};

/// Rate-limited warnings: the first one, then at most one per period with the count of those
/// suppressed meanwhile. Thread-safe.
class RateLimitedLog {
 public:
  explicit RateLimitedLog(std::int64_t period_ns);
  void warn(const std::string& what);
  std::uint64_t suppressed_total() const;

 private:
  mutable std::mutex mutex_;
  std::int64_t period_ns_;
  std::int64_t last_ns_ = 0;
  std::uint64_t suppressed_ = 0;
  std::uint64_t suppressed_total_ = 0;
};

/// One input topic: its health counters, its log, its slots, and the scratch sample a DDS
/// sample is checked in. A topic's reader calls admit() from one listener thread at a time
/// (Fast DDS serialises a reader's callbacks), which is what the single scratch sample needs.
template <class T>
class Input {
 public:
  using SlotT = Slot<T>;

  Input(std::string topic, double timeout_s, bool required, std::size_t slots,
        const std::function<void(T&)>& prepare = {})
      : health_(std::move(topic), timeout_s, required),
        log_(tuning_reject_period()),
        queue_(slots, [&prepare](SlotT& s) {
          if (prepare) prepare(s.sample);
        }) {
    if (prepare) prepare(scratch_);
  }

  /// What the configuration adds to every sample after its checks (a laser's mounting).
  void set_complete(std::function<void(T&)> complete) { complete_ = std::move(complete); }
  /// What the configuration requires of every sample after its checks, by the header's
  /// frame_id (a radar's geometry): anything but kNone rejects it.
  using Check = std::function<pfs::SampleError(std::string_view frame_id, const T&)>;
  void set_check(Check check) { check_ = std::move(check); }
  /// The limits a sample's size is checked against before it is copied (an image's width,
  /// height and pixels, a laser scan's beams): the slots are prepared for them, so an admitted
  /// sample never grows a slot's buffer on the DDS thread.
  void set_limits(const pfs::SampleLimits& limits) { limits_ = limits; }

  /// Samples of one writer at a time (WriterOwnership): another writer's are refused as
  /// other_writer until the owner has been silent for `silence_s`.
  void set_single_writer(double silence_s) {
    ownership_.emplace(static_cast<std::int64_t>(silence_s * 1e9));
  }

  /// DDS thread: check, then copy into a slot (by swapping buffers: no allocation), return.
  /// `source_ns` is the writer's DDS source timestamp (0: none), `writer` its publication
  /// handle (used by a single-writer input only).
  template <class Msg>
  void admit(const Msg& msg, std::int64_t source_ns, const WriterId& writer = {}) {
    health_.received();
    if (!admit_size(msg)) return;
    if (const CheckResult rejection = convert(msg)) {
      reject(RejectCatalogue::index(rejection->reason), reason_name(rejection->reason),
             rejection->detail);
      return;
    }
    if (check_) {
      const pfs::SampleError e = check_(msg.header().frame_id(), scratch_);
      if (e != pfs::SampleError::kNone) {
        reject(RejectCatalogue::index(e), pfs::to_string(e),
               "frame_id \"" + msg.header().frame_id() + "\" disagrees with the configuration");
        return;
      }
    }
    if (ownership_ && !admit_writer(writer)) return;
    if (complete_) complete_(scratch_);
    const std::int64_t arrival_ns = wall_ns();
    if (source_ns != 0 && !source_clock_plausible(source_ns, arrival_ns)) {
      health_.source_clock_off();
      source_ns = 0;  // as a writer without a source timestamp: no latency from this sample
    }
    const Admission a = queue_.admit([&](SlotT& slot) {
      std::swap(slot.sample, scratch_);
      slot.source_ns = source_ns;
      slot.arrival_ns = arrival_ns;
      return true;
    });
    if (a == Admission::kNoSlot) {
      reject(RejectCatalogue::kQueueOverflow, "queue_overflow", "no free input slot");
    } else if (a == Admission::kQueuedOldestDropped) {
      reject(RejectCatalogue::kQueueEvicted, "queue_evicted",
             "the oldest queued sample was dropped: the pipeline falls behind");
    }
  }

  /// Pipeline thread: a sample core refused.
  void rejected(pfs::SampleError e, std::string_view what) {
    reject(RejectCatalogue::index(e), pfs::to_string(e), std::string(what));
  }

  InputHealth& health() { return health_; }
  const InputHealth& health() const { return health_; }
  SlotQueue<SlotT>& queue() { return queue_; }

 private:
  static std::int64_t tuning_reject_period();
  bool admit_writer(const WriterId& writer) {
    switch (ownership_->admit(writer, mono_ns())) {
      case WriterOwnership::Verdict::kOwner:
      case WriterOwnership::Verdict::kFirst: return true;
      case WriterOwnership::Verdict::kTakeover:
        health_.writer_changed();
        log_.warn(health_.topic() + ": another writer took over (the owner was silent)");
        return true;
      case WriterOwnership::Verdict::kOther: break;
    }
    reject(RejectCatalogue::kOtherWriter, "other_writer",
           "a second writer while the owner is alive");
    return false;
  }
  /// An image whose size core would refuse is refused before it is copied (same reason name:
  /// image_too_large, empty_image).
  template <class Msg>
  bool admit_size(const Msg& msg) {
    if constexpr (std::is_same_v<T, pfs::DisparityImage>) {
      const pfs::SampleError e = pfs::validate_image_size(msg.width(), msg.height(), limits_);
      if (e != pfs::SampleError::kNone) {
        reject(RejectCatalogue::index(e), pfs::to_string(e),
               std::to_string(msg.width()) + " x " + std::to_string(msg.height()) +
                   " pixels exceed the limits");
        return false;
      }
    }
    return true;
  }
  template <class Msg>
  CheckResult convert(const Msg& msg) {
    if constexpr (std::is_same_v<T, pfs::LaserScan>) {
      return from_msg(msg, scratch_, limits_.max_laser_beams);
    } else {
      return from_msg(msg, scratch_);
    }
  }
  void reject(std::size_t index, std::string_view reason, const std::string& detail) {
    health_.rejected(index);
    log_.warn(health_.topic() + ": rejected a sample (" + std::string(reason) + "): " + detail);
  }

  InputHealth health_;
  RateLimitedLog log_;
  SlotQueue<SlotT> queue_;
  T scratch_;
  std::function<void(T&)> complete_;
  Check check_;
  pfs::SampleLimits limits_;
  std::optional<WriterOwnership> ownership_;
};

/// A global pose's checks against the configuration (admission): kFrameMismatch (header frame_id
/// is not shared_frame.frame_id), kUncertain (position sigma, larger axis, above max_sigma_m).
pfs::SampleError check_global_pose(const SharedFrameConfig& config, std::string_view frame_id,
                                   const pfs::GlobalPose& g);

/// The daemon's inputs. Construction prepares every slot (capacities from the configuration);
/// readers are created by the daemon and call admit().
struct Inputs {
  explicit Inputs(const DaemonConfig& config);

  Input<pfs::RadarScan> radar;
  Input<pfs::DisparityImage> stereo;
  Input<pfs::EgoMotion> ego;
  Input<pfs::LaserScan> laser;  ///< read only when laser.enabled
  /// rt/vehicle/global_pose, read only when shared_frame.enabled; never required (a vehicle
  /// without GNSS maps as before, its V2V samples say they have no shared frame).
  Input<pfs::GlobalPose> global_pose;
  bool laser_enabled;
  bool shared_frame_enabled;

  /// Wakes the pipeline thread after a sample was queued.
  void set_notify(const std::function<void()>& notify);
  /// Some input the vehicle needs is silent.
  bool stale(std::int64_t now_ns) const;
  std::uint64_t rejected_total() const;
};

}  // namespace pfsd
