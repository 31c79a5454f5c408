// pfsd-radio: the radio side of a vehicle in a process of its own (v2v.radio: separate). It owns
// the V2V participant (the untrusted side: other vehicles, and anyone on their link), sends our
// samples, which pfsd hands it on rt/pfs/v2v/outbox, and receives, checks and counts the others'
// (V2vReceiver, v2v.max_vehicles). It reports on rt/pfs/radio/status, which pfsd reads to say
// whether the radio side is up. A crash, hang or memory cap of this process leaves pfsd's maps
// flowing: everything that parses radio bytes runs here (docs/security.md).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

#include "pfsd/config/daemon_config.hpp"
#include "pfsd/daemon/lifecycle.hpp"

namespace pfsd {

struct RadioStats {
  std::atomic<std::uint64_t> forwarded{0};      ///< our samples written to the V2V link
  std::atomic<std::uint64_t> write_failed{0};   ///< refused by the V2V writer
  std::atomic<std::uint64_t> heard_accepted{0}; ///< other vehicles' samples accepted
};

class Radio {
 public:
  /// Creates every DDS entity (throws DdsError when one cannot be made). `config` must have
  /// v2v.enabled and v2v.radio "separate".
  Radio(DaemonConfig config, SignalFlags& flags);
  ~Radio();
  Radio(const Radio&) = delete;
  Radio& operator=(const Radio&) = delete;

  /// Publishes its Status every service.status_period_s (and READY, WATCHDOG, STATUS to
  /// systemd) until flags.stop. Returns the exit status.
  int run();
  const RadioStats& stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pfsd
