// pfs replay --offline: a recording's inputs through pfsd's MapPipeline in this process, as fast
// as it goes, with the recording's log time as the clock (what the daemon's wall clock is live),
// and the maps and V2V samples it makes written to an MCAP file. The same file and
// configuration give the same maps, bit for bit.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>

#include "pfsd/config/daemon_config.hpp"

namespace pfsd {

struct OfflineReplayStats {
  std::uint64_t messages = 0;          ///< read from the recording
  std::uint64_t inputs = 0;            ///< input samples handed to the pipeline
  std::uint64_t maps = 0;              ///< maps written
  std::uint64_t v2v = 0;               ///< V2V samples written
  std::uint64_t maps_with_shared_frame = 0;  ///< of those, with a shared-frame pose
  std::uint64_t skipped = 0;           ///< messages of channels replay does not take (outputs,
                                       ///< unknown topics, other encodings)
  std::map<std::string, std::uint64_t> rejected;  ///< by reason (structural or core)
  std::uint64_t rejected_total() const;
  double recording_s = 0.0;            ///< log time from the first to the last message
  double extraction_ms_sum = 0.0;      ///< extraction time over all maps
  double extraction_ms_max = 0.0;
  bool truncated = false;              ///< the recording ended inside a record (read up to it)
};

/// Runs `in` (MCAP) through the pipeline of `config`, writing rt/pfs/map and rt/pfs/v2v to
/// `out` (no file when empty). Throws mcap::McapError for a malformed file (naming the offset),
/// std::invalid_argument for an invalid configuration. `progress`, when set, is called now and
/// then with the fraction of the recording's time done.
OfflineReplayStats replay_offline(const std::string& in, const std::string& out,
                                  const DaemonConfig& config,
                                  const std::function<void(double)>& progress = {});

}  // namespace pfsd
