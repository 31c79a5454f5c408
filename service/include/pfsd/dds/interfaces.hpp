// The network interfaces of this host, for binding a participant's UDP transport to some of them
// (Fast DDS 2.9's interface allow-list takes IPv4 addresses).
#pragma once

#include <string>
#include <vector>

namespace pfsd::dds {

struct HostInterface {
  std::string name;     ///< e.g. "eth0"
  std::string address;  ///< its IPv4 address, dotted ("10.0.0.2")
};

/// Every interface of this host that has an IPv4 address (one entry per address).
std::vector<HostInterface> host_interfaces();

/// The IPv4 addresses of `names_or_addresses` (interface names or IPv4 addresses of this host),
/// in order, without repeats. Throws std::invalid_argument naming the entry that is neither,
/// with the list of interfaces there are.
std::vector<std::string> resolve_interfaces(const std::vector<std::string>& names_or_addresses,
                                            const std::vector<HostInterface>& host);

/// "a, b, c" -> {"a", "b", "c"} (commas or spaces; empty entries dropped).
std::vector<std::string> split_list(const std::string& text);

}  // namespace pfsd::dds
