// The QoS profiles file a configuration names, checked the way pfsd will use it but without
// creating any DDS entity: at start before the first participant, by --check-config, and on
// SIGHUP before a new configuration is accepted.
#pragma once

#include <atomic>

#include "pfsd/config/daemon_config.hpp"

namespace pfsd {

/// How the profiles file is looked at.
enum class QosCheck {
  /// Load it into Fast DDS's participant factory (dds::load_profiles), as the daemon will, and
  /// look the profiles up there: start and --check-config, before any participant exists.
  kLoad,
  /// Never change what a running process has loaded: a file loaded with the same bytes is looked
  /// up, any other is parsed on its own (SIGHUP; a changed QoS file applies at restart).
  kWithoutLoading,
};

/// Resolves config.service.qos_file ("" = the shipped qos/pfsd_qos.xml; a relative path is
/// relative to the configuration file) and checks that the file exists, is no larger than
/// kMaxConfigFileBytes, is Fast DDS XML profiles and defines every profile pfsd's entities will
/// ask for under this configuration (pfsd.participant, v2v.participant_profile when V2V is on,
/// the writer and reader profiles of the topics in use). Creates no participant. Leaves the
/// resolved path in config.service.qos_file. Throws ConfigError naming the configuration file
/// and the key (service.qos_file or v2v.participant_profile). `cancel` as in read_config_text.
void resolve_and_check_qos(DaemonConfig& config, QosCheck how,
                           const std::atomic<bool>* cancel = nullptr);

}  // namespace pfsd
