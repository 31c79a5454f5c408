// The text of every message type's IDL file (idl/), embedded at build time
// (cmake/embed_idl.cmake), for self-describing recordings: an MCAP schema with encoding
// "ros2idl" holds the type's IDL and that of every type it includes.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace pfsd {

struct IdlText {
  std::string_view type_name;  ///< ROS 2 name, e.g. "pfs_msgs/msg/RadarScan"
  std::string_view text;       ///< the .idl file as written
};

/// Every embedded IDL file, sorted by name.
const std::vector<IdlText>& idl_texts();

/// The IDL file of one type; none when there is no such type.
std::optional<std::string_view> idl_text(std::string_view type_name);

/// MCAP "ros2idl" schema data for a type: its IDL, then for each type it includes (directly or
/// not, each once) a line of 80 '=', a line "IDL: <type name>" and that type's IDL. Throws
/// std::invalid_argument for an unknown type or an include that names one.
std::string ros2idl_schema(std::string_view type_name);

}  // namespace pfsd
