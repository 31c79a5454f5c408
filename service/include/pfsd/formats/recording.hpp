// Recordings: MCAP files of pfsd's topics as ROS 2 and Foxglove read them. One channel per
// topic, message encoding "cdr" (the serialized payload: encapsulation + CDR, exactly as on the
// wire), schema = the type's IDL (ros2idl, named like "pfs_msgs/msg/RadarScan"), channel metadata
// with the DDS type name. Log time = when the sample was received (or, offline, made), publish
// time = its DDS source timestamp. docs/recording.md.
#pragma once

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "pfsd/dds/cdr.hpp"
#include "pfsd/formats/mcap.hpp"

namespace pfsd {

class RecordingWriter {
 public:
  explicit RecordingWriter(const std::string& path, mcap::WriterOptions options = {});

  /// The channel of `topic` for a type (its ROS 2 name, "pfs_msgs/msg/EgoMotion"), made with
  /// its schema on first use. Throws std::invalid_argument for a type the project has no IDL of.
  std::uint16_t channel(const std::string& topic, const std::string& ros_type);

  void write(std::uint16_t channel, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
             std::span<const std::uint8_t> payload);

  /// Serializes a generated message and writes it on `topic`.
  template <class PubSubType, class Msg>
  void write_msg(const std::string& topic, const Msg& msg, std::uint64_t log_time_ns,
                 std::uint64_t publish_time_ns) {
    dds::serialize<PubSubType>(msg, scratch_);
    PubSubType type;
    write(channel(topic, ros_type_of(type.getName())), log_time_ns, publish_time_ns, scratch_);
  }

  void flush() { writer_.flush_chunk(); }
  void close() { writer_.close(); }
  const mcap::Statistics& statistics() const { return writer_.statistics(); }

 private:
  static std::string ros_type_of(const char* dds_type_name);

  mcap::Writer writer_;
  std::map<std::string, std::uint16_t> schemas_;   // ros type -> schema id
  std::map<std::string, std::uint16_t> channels_;  // topic -> channel id
  std::map<std::uint16_t, std::uint32_t> sequence_;
  std::vector<std::uint8_t> scratch_;
};

/// A recording's channel as pfs replay sees it.
struct RecordedChannel {
  std::string topic;
  std::string ros_type;  ///< the schema's name ("" without a schema)
  std::string encoding;  ///< message encoding
};

}  // namespace pfsd
