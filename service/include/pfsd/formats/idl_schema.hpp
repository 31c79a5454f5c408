// The project's message definitions (idl/, embedded at build time) as MCAP schemas: encoding
// "ros2idl", the type's IDL followed by that of every type it includes, each after a line of 80
// '=' and "IDL: pkg/msg/Type" (the layout ROS 2's MCAP storage writes for IDL-defined types).
#pragma once

#include <cstddef>
#include <string>

namespace pfsd::idl {

struct IdlText {
  const char* name;  ///< "pfs_msgs/msg/RadarScan"
  const char* text;  ///< the .idl file
};
extern const IdlText kIdlTexts[];
extern const std::size_t kIdlTextCount;

/// "pfs_msgs::msg::dds_::RadarScan_" -> "pfs_msgs/msg/RadarScan" (ROS 2's DDS type naming).
std::string ros_type_name(const std::string& dds_type_name);

/// The ros2idl schema text of a type (throws std::invalid_argument for a type not in idl/).
std::string ros2idl_schema(const std::string& ros_type);

inline constexpr const char* kSchemaEncoding = "ros2idl";

}  // namespace pfsd::idl
