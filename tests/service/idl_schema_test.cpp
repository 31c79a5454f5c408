// The MCAP schemas of recordings: a type's IDL, then every type it includes once, each after
// the ros2idl separator.
#include "pfsd/formats/idl_schema.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

namespace pfsd::idl {
namespace {

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

TEST(IdlSchema, ATypeComesFirstThenEachIncludedTypeOnce) {
  const std::string s = ros2idl_schema("pfs_msgs/msg/RadarScan");
  EXPECT_EQ(s.find("#ifndef __pfs_msgs__msg__RadarScan__idl"), 0u);
  const std::string sep = std::string(80, '=') + "\nIDL: ";
  for (const char* dep : {"std_msgs/msg/Header", "builtin_interfaces/msg/Time",
                          "geometry_msgs/msg/Pose", "geometry_msgs/msg/Point",
                          "geometry_msgs/msg/Quaternion", "pfs_msgs/msg/RadarDetection"}) {
    EXPECT_EQ(count(s, sep + dep + "\n"), 1u) << dep;
  }
  EXPECT_EQ(count(s, "struct RadarScan {"), 1u);
}

TEST(IdlSchema, RosTypeNamesFromDdsTypeNames) {
  EXPECT_EQ(ros_type_name("pfs_msgs::msg::dds_::RadarScan_"), "pfs_msgs/msg/RadarScan");
  EXPECT_EQ(ros_type_name("sensor_msgs::msg::dds_::LaserScan_"), "sensor_msgs/msg/LaserScan");
}

TEST(IdlSchema, AnUnknownTypeIsAnError) {
  EXPECT_THROW(ros2idl_schema("pfs_msgs/msg/NoSuchType"), std::invalid_argument);
}

}  // namespace
}  // namespace pfsd::idl
