#include "pfsd/daemon/lifecycle.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <systemd/sd-daemon.h>

#include <csignal>
#include <cstdlib>
#include <cstring>

namespace pfsd {

SystemdNotifier::SystemdNotifier() {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  enabled_ = socket != nullptr && *socket != '\0';
  std::uint64_t usec = 0;
  if (enabled_ && sd_watchdog_enabled(0, &usec) > 0) {
    watchdog_ = std::chrono::microseconds(usec);
  }
}

void SystemdNotifier::ready(const std::string& status) const {
  if (enabled_) sd_notifyf(0, "READY=1\nSTATUS=%s", status.c_str());
}
void SystemdNotifier::watchdog() const {
  if (enabled_) sd_notify(0, "WATCHDOG=1");
}
void SystemdNotifier::status(const std::string& status) const {
  if (enabled_) sd_notifyf(0, "STATUS=%s", status.c_str());
}
void SystemdNotifier::stopping() const {
  if (enabled_) sd_notify(0, "STOPPING=1");
}
void SystemdNotifier::reloading() const {
  if (enabled_) sd_notify(0, "RELOADING=1");
}

namespace {
SignalFlags* g_flags = nullptr;
extern "C" void on_signal(int sig) {
  if (g_flags == nullptr) return;
  if (sig == SIGHUP) {
    g_flags->reload.store(true);
  } else {
    g_flags->stop.store(true);
  }
}
}  // namespace

void install_signal_handlers(SignalFlags& flags) {
  g_flags = &flags;
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGHUP, &sa, nullptr);
}

RealtimeReport apply_realtime(const RealtimeOptions& options) {
  RealtimeReport report;
  if (options.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      report.memory_locked = true;
    } else {
      report.warnings.push_back(std::string("cannot lock memory (mlockall: ") +
                                std::strerror(errno) +
                                "); raise LimitMEMLOCK or grant CAP_IPC_LOCK");
    }
  }
  if (options.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(options.cpu, &set);
    const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
    if (rc == 0) {
      report.affinity = true;
    } else {
      report.warnings.push_back("cannot pin the pipeline thread to CPU " +
                                std::to_string(options.cpu) + " (" + std::strerror(rc) + ")");
    }
  }
  if (options.fifo_priority > 0) {
    sched_param param{};
    param.sched_priority = options.fifo_priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    if (rc == 0) {
      report.fifo = true;
    } else {
      report.warnings.push_back("cannot use SCHED_FIFO priority " +
                                std::to_string(options.fifo_priority) + " (" +
                                std::strerror(rc) +
                                "); running with normal scheduling. Raise LimitRTPRIO or grant "
                                "CAP_SYS_NICE");
    }
  }
  return report;
}

}  // namespace pfsd
