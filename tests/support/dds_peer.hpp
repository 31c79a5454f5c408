// What the tests that talk to pfsd over DDS repeat: loading the shipped QoS profiles once, a
// loopback participant, and looking up one input's entry and one reject reason's count in a
// Status sample.
#pragma once

#include <string>
#include <string_view>

#include "pfs_msgs/msg/Status.h"
#include "pfsd/dds/dds.hpp"

namespace pfs_test {

/// Loads config/qos/pfsd_qos.xml into the participant factory (once per process).
inline void load_shipped_profiles() {
  static const bool loaded = [] {
    pfsd::dds::load_profiles(PFS_SOURCE_DIR "/config/qos/pfsd_qos.xml");
    return true;
  }();
  (void)loaded;
}

/// A participant on `domain` that talks over loopback only.
inline pfsd::dds::ParticipantOptions loopback_participant(int domain, std::string name) {
  pfsd::dds::ParticipantOptions o;
  o.domain_id = domain;
  o.name = std::move(name);
  o.transport = pfsd::dds::Transport::kLoopbackOnly;
  return o;
}

/// The entry of `topic` in a Status' inputs[] (nullptr when there is none).
inline const pfs_msgs::msg::InputStatus* status_input(const pfs_msgs::msg::Status& s,
                                                      std::string_view topic) {
  for (const auto& in : s.inputs())
    if (in.topic().to_string() == topic) return &in;
  return nullptr;
}

/// How many samples of an input were rejected for `reason` (0 when the reason is not listed).
inline std::uint64_t rejected_count(const pfs_msgs::msg::InputStatus& in, std::string_view reason) {
  for (const auto& rc : in.rejected())
    if (rc.reason().to_string() == reason) return rc.count();
  return 0;
}

}  // namespace pfs_test
