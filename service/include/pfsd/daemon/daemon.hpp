// pfsd's core loop: DDS inputs -> preallocated slots -> one pipeline thread (grid mapping, PFS
// extraction, encoding) -> DDS outputs, with Status, the debug grid and systemd notification.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

#include "pfsd/config/daemon_config.hpp"
#include "pfsd/daemon/lifecycle.hpp"

namespace pfsd {

/// Counters of the pipeline thread; atomics, so another thread (a test, a monitor) may read
/// them while run() is going.
struct DaemonStats {
  std::atomic<std::uint64_t> cycles{0};
  std::atomic<std::uint64_t> maps_published{0};
  std::atomic<std::uint64_t> v2v_published{0};
  std::atomic<std::uint64_t> overruns{0};
  /// SIGHUP reloads finished (applied or rejected), and those rejected. The file is read and
  /// checked off the pipeline thread, so a reload finishes some cycles after its signal.
  std::atomic<std::uint64_t> reloads{0};
  std::atomic<std::uint64_t> reloads_rejected{0};
  /// Maps due but not made (pfs::MapSkip): a scan stamped at or before the last map (late: it is
  /// in the grid, the next map has it), or within 1 / pipeline.max_map_rate_hz of it.
  std::atomic<std::uint64_t> maps_skipped_stamp_order{0};
  std::atomic<std::uint64_t> maps_rate_limited{0};
  /// Other vehicles' V2V samples received and decoded (v2v.subscribe), and those that did not
  /// decode. Updated on a DDS thread.
  std::atomic<std::uint64_t> v2v_received{0};
  std::atomic<std::uint64_t> v2v_rejected{0};
  /// Other vehicles' maps placed in our frame and written on rt/pfs/v2v/received.
  std::atomic<std::uint64_t> v2v_placed_published{0};
  std::atomic<std::uint64_t> cooperative_published{0};  ///< rt/pfs/map/cooperative
  std::atomic<std::uint64_t> cooperative_maps_fused{0};  ///< received maps in the last one
  /// V2V samples sent above the codec's error target (V2vEncodeReport::error_within_target),
  /// and how often v2v.fit_to_sample changed the number of control points.
  std::atomic<std::uint64_t> v2v_above_target{0};
  std::atomic<std::uint64_t> control_point_changes{0};
  /// The maps' control points now (fewer than extractor.control_points while v2v.fit_to_sample
  /// needs them fewer).
  std::atomic<int> control_points{0};
  /// Where the latency of the maps goes, summed in ns over `latency_samples` maps (mean =
  /// sum / samples): the triggering sample's DDS publication to its arrival in pfsd (DDS in,
  /// wall clocks of writer and pfsd), arrival to the start of its processing (queue wait),
  /// processing (insert, extract, encode), and the PfsMap write call.
  std::atomic<std::uint64_t> latency_samples{0};
  std::atomic<std::int64_t> dds_in_ns_sum{0};
  std::atomic<std::int64_t> queue_wait_ns_sum{0};
  std::atomic<std::int64_t> processing_ns_sum{0};
  std::atomic<std::int64_t> map_write_ns_sum{0};
};

class Daemon {
 public:
  /// Creates every DDS entity (throws dds::DdsError, std::invalid_argument on failure).
  Daemon(DaemonConfig config, SignalFlags& flags);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  /// Runs the pipeline on the calling thread until a stop signal; notifies systemd READY=1 at
  /// the start, WATCHDOG=1 from the loop, STOPPING=1 at the end. Returns the exit status.
  int run();

  const DaemonStats& stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pfsd
