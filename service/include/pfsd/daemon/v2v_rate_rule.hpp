// Which maps become V2V samples: at most v2v.max_rate_hz on average, and that rate met when maps
// come faster, judged by map stamp so the choice never depends on processing time.
//
// The rule keeps a schedule, not a minimum interval: sample k is due at the first map stamped at
// or after t0 + k / rate. A minimum interval from the last sample takes the first map at least
// 1/rate later, so with maps every 32 ms and 10 Hz asked for, every fourth map (128 ms) went out:
// 7.7 samples a second. On the schedule the same maps give 10.0 a second, with intervals of one
// or two map periods around 1/rate, and never more than floor(rate T) + 1 samples in any window
// of T seconds (the rate is never exceeded). A map stamped a whole interval or more after its
// slot (a gap in the maps) starts the schedule again at that map, so a gap is not made up by a
// burst; a stamp before the last sample's (a restarted source) is due at once and starts again.
#pragma once

#include <cstdint>

#include "pfs/types.hpp"

namespace pfsd {

class V2vRateRule {
 public:
  /// `max_rate_hz` <= 0: every map is due. `slack_ns`: a map this much early for its slot is
  /// taken (stamp rounding: a 10 Hz rule must not skip a map stamped 99.99 ms after the slot
  /// before).
  explicit V2vRateRule(double max_rate_hz, std::int64_t slack_ns = 1'000'000)
      : interval_ns_(max_rate_hz > 0.0 ? static_cast<std::int64_t>(1e9 / max_rate_hz) : 0),
        slack_ns_(slack_ns) {}

  bool due(pfs::StampNs stamp_ns) const {
    if (interval_ns_ == 0 || !started_) return true;
    return stamp_ns < last_ns_ || stamp_ns >= next_ns_ - slack_ns_;
  }

  /// A sample of the map stamped `stamp_ns` went out: the next slot.
  void sent(pfs::StampNs stamp_ns) {
    if (interval_ns_ == 0) return;
    const bool restart = !started_ || stamp_ns < last_ns_ || stamp_ns - next_ns_ >= interval_ns_;
    next_ns_ = (restart ? stamp_ns : next_ns_) + interval_ns_;
    last_ns_ = stamp_ns;
    started_ = true;
  }

 private:
  std::int64_t interval_ns_;
  std::int64_t slack_ns_;
  bool started_ = false;
  pfs::StampNs last_ns_ = 0;  // stamp of the last sample
  pfs::StampNs next_ns_ = 0;  // the next slot
};

}  // namespace pfsd
