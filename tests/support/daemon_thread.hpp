// pfsd (a Daemon on the configuration file it is given) on a thread of its own, for the tests
// that talk to it over DDS. Stopping it (stop() or the destructor) sets the stop flag, as
// SIGTERM does, and joins the thread.
#pragma once

#include <string>
#include <thread>

#include "pfsd/config/daemon_config.hpp"
#include "pfsd/daemon/daemon.hpp"

namespace pfs_test {

class DaemonThread {
 public:
  explicit DaemonThread(const std::string& config_path)
      : daemon_(pfsd::load_daemon_config(config_path), flags_),
        thread_([this] { daemon_.run(); }) {}
  ~DaemonThread() { stop(); }
  DaemonThread(const DaemonThread&) = delete;
  DaemonThread& operator=(const DaemonThread&) = delete;

  void stop() {
    flags_.stop.store(true);
    if (thread_.joinable()) thread_.join();
  }
  /// What SIGHUP does: the daemon reloads its configuration file.
  void reload() { flags_.reload.store(true); }
  const pfsd::DaemonStats& stats() const { return daemon_.stats(); }

 private:
  pfsd::SignalFlags flags_;
  pfsd::Daemon daemon_;
  std::thread thread_;
};

}  // namespace pfs_test
