// pfsd's core loop: DDS inputs -> preallocated slots -> one pipeline thread (grid mapping, PFS
// extraction, encoding) -> DDS outputs, with Status, the debug grid and systemd notification.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

#include "pfsd/daemon_config.hpp"
#include "pfsd/lifecycle.hpp"

namespace pfsd {

/// Counters of the pipeline thread; atomics, so another thread (a test, a monitor) may read
/// them while run() is going.
struct DaemonStats {
  std::atomic<std::uint64_t> cycles{0};
  std::atomic<std::uint64_t> maps_published{0};
  std::atomic<std::uint64_t> v2v_published{0};
  std::atomic<std::uint64_t> overruns{0};
  std::atomic<std::uint64_t> reloads{0};
  std::atomic<std::uint64_t> reloads_rejected{0};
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
