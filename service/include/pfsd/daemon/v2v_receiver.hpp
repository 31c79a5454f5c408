// What pfsd does with a sample heard on rt/pfs/v2v: the radio side is untrusted, so every sample
// is read from its bytes (a sample that is not a PfsMapV2V at all is counted too: Fast DDS would
// drop it unseen), decoded and checked, and counted by reason in rt/pfs/v2v's InputStatus.
// Reasons: malformed (not a PfsMapV2V: truncated CDR, bad encapsulation), bound_exceeded (payload
// over 188 bytes), decode_failed (not the V2V format), out_of_range (key differs from the
// payload's vehicle id), own_vehicle_id (our vehicle id from a writer that is not ours: a forgery
// or a second vehicle configured with our id). Our own writer's samples, which Fast DDS delivers
// to our reader as to any other, are told apart by writer GUID and only counted as echoes.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <span>

#include "pfs/pfs_map.hpp"
#include "pfs/v2v_codec.hpp"
#include "pfs_msgs/msg/PfsMapV2V.h"
#include "pfsd/daemon/health.hpp"
#include "pfsd/daemon/inputs.hpp"
#include "pfsd/daemon/slot_queue.hpp"

namespace pfsd {

/// Reads a serialized PfsMapV2V (encapsulation + CDR) into `msg` without allocating beyond
/// msg's payload capacity. False when the bytes are not one (never throws).
bool read_v2v_sample(std::span<const std::uint8_t> serialized, pfs_msgs::msg::PfsMapV2V& msg);

/// A decoded sample from another vehicle, handed from the V2V DDS thread to the pipeline thread
/// (which places it: V2vPlacer).
struct DecodedV2v {
  pfs::PfsMap map;
  pfs::V2vHeader header;
  std::int64_t arrival_ns = 0;  ///< wall clock
};

/// Thread-compatible: admit() runs on one DDS thread at a time (a reader's callbacks are
/// serialised); the counters are atomics another thread may read.
class V2vReceiver {
 public:
  enum class Outcome { kAccepted, kRejected, kOwnEcho };

  V2vReceiver(std::uint32_t own_vehicle_id, double timeout_s);

  /// Accepted samples are also queued for the pipeline thread in `slots` preallocated slots;
  /// each is counted as received in `placement` (the placement's health, whose outcomes the
  /// pipeline thread counts), and one that a full queue drops as queue_evicted there (newest
  /// data wins). Call before the reader exists; `placement` must outlive this.
  void enable_handoff(std::size_t slots, InputHealth& placement);
  /// The queue of decoded samples (null without enable_handoff).
  SlotQueue<DecodedV2v>* handoff() { return handoff_.get(); }
  bool hands_off() const { return handoff_ != nullptr; }

  /// One sample as it travelled; `from_own_writer` when our V2V writer wrote it.
  Outcome admit(std::span<const std::uint8_t> serialized, bool from_own_writer,
                std::int64_t now_ns);

  /// received = every sample from another writer; accepted = decoded, from another vehicle.
  const InputHealth& health() const { return health_; }
  std::uint64_t own_echoes() const { return own_echoes_.load(std::memory_order_relaxed); }
  /// The last accepted sample's header (the admitting thread only).
  const pfs::V2vHeader& last_header() const { return header_; }
  /// "received 12, accepted 10, rejected 2 (malformed 1, own_vehicle_id 1)".
  std::string describe() const;

 private:
  Outcome reject(RejectReason reason, const std::string& detail);

  std::uint32_t own_vehicle_id_;
  InputHealth health_;
  RateLimitedLog log_;
  std::atomic<std::uint64_t> own_echoes_{0};
  // Scratch, reused so that the DDS thread allocates nothing once warmed up.
  pfs_msgs::msg::PfsMapV2V msg_;
  pfs::PfsMap map_;
  pfs::V2vHeader header_;
  std::unique_ptr<SlotQueue<DecodedV2v>> handoff_;
  InputHealth* placement_ = nullptr;
};

}  // namespace pfsd
