#include "pfsd/cli/cli_common.hpp"

#include <atomic>
#include <csignal>

#include "pfsd/formats/data_files.hpp"
#include "pfsd/dds/topics.hpp"

namespace pfsd::cli {
namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop.store(true); }
}  // namespace

void DdsCliOptions::add_to(CLI::App& sub) {
  sub.add_option("--domain", domain_id, "DDS domain id")->capture_default_str()->check(CLI::Range(0, 232));
  sub.add_option("--transport", transport,
                 "default (UDP + shared memory), udp (UDP only) or loopback (127.0.0.1 only)")
      ->capture_default_str()
      ->check(CLI::IsMember({"default", "udp", "loopback"}));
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
  o.transport = transport == "udp"        ? dds::Transport::kUdpOnly
                : transport == "loopback" ? dds::Transport::kLoopbackOnly
                                          : dds::Transport::kProfile;
  return o;
}

void install_stop_handler() {
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
}

bool stop_requested() { return g_stop.load(); }

}  // namespace pfsd::cli
