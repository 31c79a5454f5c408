// Options and helpers shared by the DDS sub-commands of `pfs` (echo, view, sim).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "pfsd/dds/dds.hpp"

namespace pfsd::cli {

/// --domain, --transport, --qos: how a `pfs` sub-command joins pfsd's DDS network.
struct DdsCliOptions {
  int domain_id = 0;
  std::string transport = "default";  ///< default | udp | loopback
  std::string qos_file;               ///< "" = the shipped profiles

  void add_to(CLI::App& sub);
  /// Loads the QoS profiles (throws dds::DdsError / ConfigError with a clear message).
  void load() const;
  dds::ParticipantOptions participant(const std::string& name) const;
};

/// Ctrl-C / SIGTERM set a flag that long-running sub-commands poll.
void install_stop_handler();
bool stop_requested();

}  // namespace pfsd::cli
