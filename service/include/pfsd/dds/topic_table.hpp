// Every topic pfsd reads or writes, with its type and QoS profiles, in one table: what pfs record
// subscribes to and pfs replay publishes, and how a recording's channels are recognised.
#pragma once

#include <fastdds/dds/topic/TopicDataType.hpp>

#include <memory>
#include <span>
#include <string>

namespace pfsd::topics {

enum class Direction { kInput, kOutput };
enum class Domain { kVehicle, kV2v };

struct TopicInfo {
  const char* topic;
  const char* ros_type;  ///< "pfs_msgs/msg/RadarScan": MCAP schema name, ROS 2 type
  const char* reader_profile;
  const char* writer_profile;
  Direction direction;
  Domain domain;
  /// The generated type support (its getName() is the DDS type name on the wire).
  std::unique_ptr<eprosima::fastdds::dds::TopicDataType> (*make_type)();
};

std::span<const TopicInfo> all();
/// The entry of a topic, or nullptr.
const TopicInfo* find(const std::string& topic);

}  // namespace pfsd::topics
