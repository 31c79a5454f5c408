// SIGHUP's work off the pipeline thread: reading, parsing and checking the configuration file
// (and its QoS file) happens on a thread of its own, and the pipeline thread only takes the
// finished result. A 50 MB file once held the pipeline 8 s, stopping maps and the watchdog and
// overflowing the ego-motion queue until its history restarted.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "pfsd/config/daemon_config.hpp"

namespace pfsd {

/// Reloads a configuration file on request, on its own thread. request() and take() are
/// thread-safe and never wait for a read or a parse.
class ConfigReloader {
 public:
  /// A finished reload: the checked configuration, or why the file was rejected.
  struct Result {
    std::optional<DaemonConfig> config;
    std::string error;
  };

  /// `path`: the file each request reads (the one the daemon started with).
  explicit ConfigReloader(std::string path);
  /// Cancels a read in progress (a FIFO whose writer never finishes) and joins the thread.
  ~ConfigReloader();
  ConfigReloader(const ConfigReloader&) = delete;
  ConfigReloader& operator=(const ConfigReloader&) = delete;

  /// Asks for a reload. Requests made while a read is under way are merged into one more read
  /// after it (the file may have changed again).
  void request();
  /// The oldest finished reload not taken yet, or nothing.
  std::optional<Result> take();
  /// True from a request until its result is ready (for tests and status).
  bool busy() const;

 private:
  void loop();

  const std::string path_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool requested_ = false;
  bool reading_ = false;
  std::deque<Result> done_;
  std::thread thread_;  // last: starts once everything above exists
};

/// What one reload does on the reloader's thread: read, parse and check `path` and its QoS file
/// (load_daemon_config + resolve_and_check_qos). `cancel` stops a read that does not end.
ConfigReloader::Result reload_config(const std::string& path, const std::atomic<bool>* cancel);

}  // namespace pfsd
