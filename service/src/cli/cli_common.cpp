#include "pfsd/cli/cli_common.hpp"

#include <atomic>
#include <iterator>
#include <vector>

#include "pfsd/daemon/lifecycle.hpp"
#include "pfsd/formats/data_files.hpp"
#include "pfsd/dds/topics.hpp"

namespace pfsd::cli {
namespace {
SignalFlags g_flags;  // the one signal helper (lifecycle.hpp), as pfsd uses it
}  // namespace

void DdsCliOptions::add_to(CLI::App& sub) {
  sub.add_option("--domain", domain_id, "DDS domain id")->capture_default_str()->check(CLI::Range(0, 232));
  sub.add_option("--transport", transport, dds::kTransportHelp)
      ->capture_default_str()
      ->check(CLI::IsMember(std::vector<std::string>(std::begin(dds::kTransportNames),
                                                     std::end(dds::kTransportNames))));
  sub.add_option("--qos", qos_file, "Fast DDS XML profiles (default: the shipped pfsd_qos.xml)");
}

void DdsCliOptions::load() const {
  std::string path = qos_file;
  if (path.empty()) {
    const auto shipped = find_data_file("qos/pfsd_qos.xml");
    if (!shipped) throw dds::DdsError("the shipped QoS profiles (qos/pfsd_qos.xml) are not found");
    path = *shipped;
  }
  dds::load_profiles(path);
}

dds::ParticipantOptions DdsCliOptions::participant(const std::string& name) const {
  dds::ParticipantOptions o;
  o.domain_id = domain_id;
  o.name = name;
  o.profile = profiles::kParticipant;
  o.transport = dds::transport_from_name(transport);
  return o;
}

void install_stop_handler() {
  g_flags.stop.store(false);
  install_signal_handlers(g_flags);
}

bool stop_requested() { return g_flags.stop.load(); }

}  // namespace pfsd::cli
