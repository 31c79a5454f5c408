#include "pfsd/dds/interfaces.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>

#include <algorithm>
#include <stdexcept>

namespace pfsd::dds {

std::vector<HostInterface> host_interfaces() {
  std::vector<HostInterface> out;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return out;
  for (const ifaddrs* a = list; a != nullptr; a = a->ifa_next) {
    if (a->ifa_addr == nullptr || a->ifa_addr->sa_family != AF_INET) continue;
    char text[INET_ADDRSTRLEN] = {};
    const auto* in = reinterpret_cast<const sockaddr_in*>(a->ifa_addr);
    if (inet_ntop(AF_INET, &in->sin_addr, text, sizeof text) == nullptr) continue;
    out.push_back({a->ifa_name, text});
  }
  freeifaddrs(list);
  return out;
}

std::vector<std::string> resolve_interfaces(const std::vector<std::string>& names_or_addresses,
                                            const std::vector<HostInterface>& host) {
  std::vector<std::string> out;
  const auto add = [&](const std::string& address) {
    if (std::find(out.begin(), out.end(), address) == out.end()) out.push_back(address);
  };
  for (const std::string& entry : names_or_addresses) {
    bool found = false;
    for (const HostInterface& h : host) {
      if (h.name == entry || h.address == entry) {
        add(h.address);
        found = true;
      }
    }
    if (!found) {
      std::string there;
      for (const HostInterface& h : host)
        there += (there.empty() ? "" : ", ") + h.name + " (" + h.address + ")";
      throw std::invalid_argument("no network interface or IPv4 address '" + entry +
                                  "' on this host; there are: " +
                                  (there.empty() ? std::string("none") : there));
    }
  }
  return out;
}

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::string item;
  for (const char ch : text + ",") {
    if (ch == ',' || ch == ' ' || ch == '\t') {
      if (!item.empty()) out.push_back(item);
      item.clear();
    } else {
      item += ch;
    }
  }
  return out;
}

}  // namespace pfsd::dds
