// Process lifecycle: systemd notification, signals, real-time scheduling.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

namespace pfsd {

/// sd_notify(3) messages. Each call is a no-op when NOTIFY_SOCKET is unset (not under systemd),
/// so pfsd runs the same way by hand. Thread-safe.
class SystemdNotifier {
 public:
  SystemdNotifier();
  bool enabled() const { return enabled_; }
  /// The watchdog interval systemd asked for (WATCHDOG_USEC), or zero when none.
  std::chrono::microseconds watchdog_interval() const { return watchdog_; }
  void ready(const std::string& status) const;
  void watchdog() const;
  void status(const std::string& status) const;
  void stopping() const;
  void reloading() const;

 private:
  bool enabled_ = false;
  std::chrono::microseconds watchdog_{0};
};

/// Signals as flags. SIGTERM and SIGINT set stop, SIGHUP sets reload. Install once, early.
struct SignalFlags {
  std::atomic<bool> stop{false};
  std::atomic<bool> reload{false};
};
/// Installs handlers that set the flags of `flags` (which must outlive the process' handlers).
void install_signal_handlers(SignalFlags& flags);

/// What the real-time set-up achieved; each failure is a warning, not an error.
struct RealtimeReport {
  bool fifo = false;
  bool affinity = false;
  bool memory_locked = false;
  std::vector<std::string> warnings;
};

struct RealtimeOptions {
  int fifo_priority = 0;    ///< 0: normal scheduling; 1..99: SCHED_FIFO at this priority
  int cpu = -1;             ///< -1: any CPU; else pin the calling thread to this CPU
  bool lock_memory = false; ///< mlockall(MCL_CURRENT | MCL_FUTURE)
};

/// Applies the options to the calling thread (and, for memory, the process). Never throws:
/// what the process may not do is reported in warnings and the thread runs normally.
RealtimeReport apply_realtime(const RealtimeOptions& options);

}  // namespace pfsd
