#include "pfsd/formats/map_json.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace pfsd {
namespace {

using pfs::BoundaryAttribute;
using pfs::Primitive;

pfs::PfsMap small_map() {
  pfs::PfsMap m;
  m.degree = 2;
  m.control_points = {{0.0, 0.0}, {2.5, -1.0}, {3.0, 4.0}};
  m.attributes = {BoundaryAttribute::kObstacle, BoundaryAttribute::kUnknown,
                  BoundaryAttribute::kObstacle};
  m.primitives = {Primitive::circle({1.0, 1.5}, 0.25),
                  Primitive::rectangle({2.0, 1.0}, 1.5, 0.5, 0.125)};
  return m;
}

pfs::ExtractionTiming timing(double total) {
  pfs::ExtractionTiming t;
  t.total_us = total;
  for (int s = 0; s < pfs::ExtractionTiming::kStageCount; ++s) {
    t.stage_us[static_cast<std::size_t>(s)] = s + 0.5;
  }
  return t;
}

TEST(MapJson, BoundaryAndPrimitivesInTheDocumentedLayout) {
  const std::string json = map_to_json(small_map(), timing(123.0));
  // The hand-written expected text of everything before the timing object.
  const std::string expected_head =
      "{\n"
      "  \"boundary\": {\"degree\": 2, \"closed\": true, \"uniform\": true,\n"
      "    \"control_points\": [[0, 0], [2.5, -1], [3, 4]],\n"
      "    \"attributes\": [\"obstacle\", \"unknown\", \"obstacle\"]},\n"
      "  \"primitives\": [\n"
      "    {\"kind\": \"circle\", \"center\": [1, 1.5], \"radius\": 0.25},\n"
      "    {\"kind\": \"rectangle\", \"center\": [2, 1], \"length\": 1.5, \"width\": 0.5, "
      "\"yaw\": 0.125}\n"
      "  ],\n"
      "  \"timing_us\": {\"total\": 123, ";
  EXPECT_EQ(json.substr(0, expected_head.size()), expected_head) << json;
}

TEST(MapJson, ParsesBackWithEveryValueAndEveryStage) {
  // JSON is valid YAML 1.2 flow syntax, so yaml-cpp serves as an independent parser here.
  pfs::PfsMap m = small_map();
  m.control_points[1] = {0.1 + 0.2, -1.0 / 3.0};  // values with no short decimal form
  const YAML::Node doc = YAML::Load(map_to_json(m, timing(77.25)));
  ASSERT_TRUE(doc.IsMap());
  const YAML::Node b = doc["boundary"];
  EXPECT_EQ(b["degree"].as<int>(), 2);
  EXPECT_TRUE(b["closed"].as<bool>());
  EXPECT_TRUE(b["uniform"].as<bool>());
  ASSERT_EQ(b["control_points"].size(), 3U);
  // Shortest round-trip formatting: the doubles come back bit for bit.
  EXPECT_EQ(b["control_points"][1][0].as<double>(), 0.1 + 0.2);
  EXPECT_EQ(b["control_points"][1][1].as<double>(), -1.0 / 3.0);
  EXPECT_EQ(b["attributes"][1].as<std::string>(), "unknown");
  const YAML::Node p = doc["primitives"];
  ASSERT_EQ(p.size(), 2U);
  EXPECT_EQ(p[0]["kind"].as<std::string>(), "circle");
  EXPECT_EQ(p[1]["kind"].as<std::string>(), "rectangle");
  EXPECT_EQ(p[1]["width"].as<double>(), 0.5);
  EXPECT_FALSE(p[0]["yaw"].IsDefined());
  const YAML::Node t = doc["timing_us"];
  EXPECT_EQ(t["total"].as<double>(), 77.25);
  ASSERT_EQ(t.size(), static_cast<std::size_t>(pfs::ExtractionTiming::kStageCount) + 1);
  for (int s = 0; s < pfs::ExtractionTiming::kStageCount; ++s) {
    const std::string name = pfs::ExtractionTiming::stage_name(s);
    ASSERT_TRUE(t[name].IsDefined()) << name;
    EXPECT_EQ(t[name].as<double>(), s + 0.5) << name;
  }
}

TEST(MapJson, EmptyMapHasEmptyArrays) {
  pfs::PfsMap m;
  m.degree = 3;
  const std::string json = map_to_json(m, timing(5.0));
  EXPECT_NE(json.find("\"control_points\": [],"), std::string::npos) << json;
  EXPECT_NE(json.find("\"attributes\": []}"), std::string::npos) << json;
  EXPECT_NE(json.find("\"primitives\": [],"), std::string::npos) << json;
  const YAML::Node doc = YAML::Load(json);
  EXPECT_EQ(doc["boundary"]["degree"].as<int>(), 3);
  EXPECT_EQ(doc["boundary"]["control_points"].size(), 0U);
  EXPECT_TRUE(doc["boundary"]["control_points"].IsSequence());
}

TEST(MapJson, NonFiniteNumbersBecomeNull) {
  pfs::PfsMap m = small_map();
  m.control_points[0].x() = std::numeric_limits<double>::quiet_NaN();
  m.primitives[0].radius_m = std::numeric_limits<double>::infinity();
  const std::string json = map_to_json(m, timing(1.0));
  EXPECT_NE(json.find("[[null, 0],"), std::string::npos) << json;
  EXPECT_NE(json.find("\"radius\": null"), std::string::npos) << json;
  EXPECT_EQ(json.find("nan"), std::string::npos);
  EXPECT_EQ(json.find("inf"), std::string::npos);
}

TEST(MapJson, MismatchedAttributesAreRejected) {
  pfs::PfsMap m = small_map();
  m.attributes.pop_back();
  EXPECT_THROW(map_to_json(m, timing(1.0)), std::invalid_argument);
  EXPECT_THROW(map_to_json_line(m), std::invalid_argument);
}

// `pfs echo`'s form: the same boundary and primitives on one line, with stamp and pose.
TEST(MapJson, OneLineFormCarriesStampAndPose) {
  pfs::PfsMap m = small_map();
  m.stamp_ns = 1700000000123456789;
  m.map_pose_in_world = pfs::Pose2{12.5, -3.0, 0.25};
  const std::string json = map_to_json_line(m);
  EXPECT_EQ(json,
            "{\"stamp_ns\": 1700000000123456789, \"map_pose_in_world\": [12.5, -3, 0.25], "
            "\"boundary\": {\"degree\": 2, \"closed\": true, \"uniform\": true, "
            "\"control_points\": [[0, 0], [2.5, -1], [3, 4]], "
            "\"attributes\": [\"obstacle\", \"unknown\", \"obstacle\"]}, "
            "\"primitives\": [{\"kind\": \"circle\", \"center\": [1, 1.5], \"radius\": 0.25}, "
            "{\"kind\": \"rectangle\", \"center\": [2, 1], \"length\": 1.5, \"width\": 0.5, "
            "\"yaw\": 0.125}]}");
  EXPECT_EQ(json.find('\n'), std::string::npos);
  const YAML::Node doc = YAML::Load(json);
  EXPECT_EQ(doc["boundary"]["control_points"].size(), 3U);
  m.primitives.clear();
  EXPECT_NE(map_to_json_line(m).find("\"primitives\": []}"), std::string::npos);
}

}  // namespace
}  // namespace pfsd
