// The V2V side's DDS entities, made one way wherever they live: in pfsd's process
// (v2v.radio: in_process) or in the radio process pfsd-radio (v2v.radio: separate). The V2V
// participant is UDP only and bound to the radio (v2v.interfaces); our writer goes by bytes
// behind the flow controller (v2v.bandwidth_bytes_per_s); the reader takes every sample as bytes
// so that what is not a PfsMapV2V can be counted, and keeps v2v.max_vehicles vehicles apart.
#pragma once

#include <functional>
#include <memory>

#include "pfsd/config/daemon_config.hpp"
#include "pfsd/dds/dds.hpp"
#include "pfsd/dds/raw_io.hpp"

namespace pfsd {

struct V2vLink {
  // Declared in creation order: destroyed reader first, participant last.
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<dds::RawWriter> writer;
  std::unique_ptr<dds::RawReader> reader;  ///< null without v2v.subscribe
};

/// Runs on a Fast DDS thread for every sample heard; `from_own_writer` when our writer wrote it
/// (Fast DDS hands a participant's own samples to its reader too).
using V2vHeard = std::function<void(const dds::RawSample& sample, bool from_own_writer)>;

/// The link of `config` (v2v.enabled must be set). Throws DdsError when an entity cannot be made.
V2vLink make_v2v_link(const DaemonConfig& config, V2vHeard heard);

}  // namespace pfsd
