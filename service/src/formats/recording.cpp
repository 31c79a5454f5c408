#include "pfsd/formats/recording.hpp"

#include <stdexcept>

#include "pfsd/formats/idl_schema.hpp"

namespace pfsd {

RecordingWriter::RecordingWriter(const std::string& path, mcap::WriterOptions options)
    : writer_(path, std::move(options)) {}

std::string RecordingWriter::ros_type_of(const char* dds_type_name) {
  return idl::ros_type_name(dds_type_name);
}

std::uint16_t RecordingWriter::channel(const std::string& topic, const std::string& ros_type) {
  if (const auto it = channels_.find(topic); it != channels_.end()) return it->second;
  auto s = schemas_.find(ros_type);
  if (s == schemas_.end()) {
    const std::string text = idl::ros2idl_schema(ros_type);
    const std::uint16_t id = writer_.add_schema(
        ros_type, idl::kSchemaEncoding,
        std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(text.data()),
                                      text.size()));
    s = schemas_.emplace(ros_type, id).first;
  }
  // ROS 2's MCAP storage reads offered_qos_profiles; pfsd's QoS is in its XML profiles.
  std::string dds_name = ros_type;
  if (const auto p = dds_name.rfind('/'); p != std::string::npos)
    dds_name = dds_name.substr(0, p) + "/dds_/" + dds_name.substr(p + 1) + "_";
  for (std::size_t p = 0; (p = dds_name.find('/', p)) != std::string::npos;)
    dds_name.replace(p, 1, "::");
  const std::uint16_t id = writer_.add_channel(s->second, topic, "cdr",
                                               {{"dds_type", dds_name},
                                                {"offered_qos_profiles", ""}});
  channels_.emplace(topic, id);
  return id;
}

void RecordingWriter::write(std::uint16_t channel, std::uint64_t log_time_ns,
                            std::uint64_t publish_time_ns, std::span<const std::uint8_t> payload) {
  const std::uint32_t seq = ++sequence_[channel];
  writer_.write(channel, seq, log_time_ns, publish_time_ns, payload.data(), payload.size());
}

}  // namespace pfsd
