// The bounds the project checks (pfsd/dds/msg_bounds.hpp) must be the bounds in the IDL files.
#include <gtest/gtest.h>

#include <fstream>
#include <cctype>
#include <sstream>
#include <string>

#include "pfs/mapping/sample_validation.hpp"
#include "pfsd/dds/msg_bounds.hpp"

namespace pfsd {
namespace {

std::string read_idl(const std::string& name, const std::string& package = "pfs_msgs") {
  std::ifstream in(std::string(PFS_SOURCE_DIR) + "/idl/" + package + "/msg/" + name + ".idl");
  EXPECT_TRUE(in.good()) << name;
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The bound N of `sequence<..., N> member;` or `string<N> member;` in an IDL text. Plain
/// string search: std::regex trips a GCC 12 false -Wmaybe-uninitialized under the sanitizers.
std::size_t bound_of(const std::string& idl, const std::string& member) {
  const std::string needle = "> " + member + ";";
  const std::size_t end = idl.find(needle);
  if (end == std::string::npos) {
    ADD_FAILURE() << "no bounded member " << member;
    return 0;
  }
  std::size_t begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(idl[begin - 1]))) --begin;
  if (begin == end) {
    ADD_FAILURE() << "member " << member << " has no numeric bound";
    return 0;
  }
  return std::stoul(idl.substr(begin, end - begin));
}

TEST(MsgBounds, MatchTheIdl) {
  EXPECT_EQ(bound_of(read_idl("RadarScan"), "detections"), bounds::kRadarDetections);
  EXPECT_EQ(bound_of(read_idl("DisparityImage"), "data"), bounds::kDisparityPixels);
  EXPECT_EQ(bound_of(read_idl("PfsMap"), "control_points"), bounds::kControlPoints);
  EXPECT_EQ(bound_of(read_idl("PfsMap"), "attributes"), bounds::kControlPoints);
  EXPECT_EQ(bound_of(read_idl("PfsMap"), "primitives"), bounds::kPrimitives);
  EXPECT_EQ(bound_of(read_idl("PfsMapV2V"), "payload"), bounds::kV2vPayloadBytes);
  EXPECT_EQ(bound_of(read_idl("Status"), "inputs"), bounds::kStatusInputs);
  EXPECT_EQ(bound_of(read_idl("Status"), "summary"), bounds::kSummaryChars);
  EXPECT_EQ(bound_of(read_idl("InputStatus"), "rejected"), bounds::kRejectReasons);
  EXPECT_EQ(bound_of(read_idl("InputStatus"), "topic"), bounds::kTopicChars);
  EXPECT_EQ(bound_of(read_idl("RejectCount"), "reason"), bounds::kReasonChars);
}

TEST(MsgBounds, RosTypesStayUnboundedAndTheProjectLimitsThem) {
  // ROS 2's own types are unbounded: a bound in the IDL would change the type on the wire and
  // no ROS 2 node would match. The project's limits (bounds::kLaserBeams, kGridCells) and the
  // configured limit (limits.max_laser_beams, at most kLaserBeams) stand in for the bound.
  const std::string laser = read_idl("LaserScan", "sensor_msgs");
  EXPECT_NE(laser.find("sequence<float> ranges;"), std::string::npos);
  EXPECT_NE(laser.find("sequence<float> intensities;"), std::string::npos);
  EXPECT_NE(read_idl("OccupancyGrid", "nav_msgs").find("sequence<int8> data;"),
            std::string::npos);
  EXPECT_GE(bounds::kLaserBeams, pfs::SampleLimits{}.max_laser_beams);
}

}  // namespace
}  // namespace pfsd
