// pfsd's view of its radio process (v2v.radio: separate): the radio's last Status on
// rt/pfs/radio/status and when it came. The radio is up while its Status keeps coming; a radio
// that crashed, hangs or was stopped is down once tuning::kRadioTimeoutPeriods status periods
// pass without one, and up again with the next. Thread-safe: heard() runs on a Fast DDS thread,
// the rest on the pipeline thread.
#pragma once

#include <cstdint>
#include <mutex>
#include <optional>

#include "pfs_msgs/msg/Status.h"

namespace pfsd {

class RadioWatch {
 public:
  /// `own_vehicle_id`: a radio Status of another vehicle id is not ours and ignored.
  RadioWatch(std::uint32_t own_vehicle_id, double timeout_s);

  void heard(const pfs_msgs::msg::Status& radio_status, std::int64_t mono_ns);
  bool up(std::int64_t mono_ns) const;
  /// The radio's inputs[] entry of `topic` while it is up (what it heard on rt/pfs/v2v).
  std::optional<pfs_msgs::msg::InputStatus> input(std::int64_t mono_ns, const char* topic) const;
  /// How often the radio came back after being down (a restart, or a hang that ended).
  std::uint64_t returns() const;
  /// Radio Status samples of another vehicle id, ignored.
  std::uint64_t foreign() const;

 private:
  bool up_locked(std::int64_t mono_ns) const;

  std::uint32_t own_vehicle_id_;
  std::int64_t timeout_ns_;
  mutable std::mutex mutex_;
  pfs_msgs::msg::Status last_;
  std::int64_t last_mono_ns_ = 0;  // 0: never heard
  std::uint64_t returns_ = 0;
  std::uint64_t foreign_ = 0;
};

}  // namespace pfsd
