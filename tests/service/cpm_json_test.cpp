// The CPM perception region as JSON: a hand-made square gives the hand-written text; a 70-point
// map's line stays small (its size is printed for docs/consumers.md).
#include "pfsd/formats/cpm_json.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "../unit/v2v_test_maps.hpp"

namespace pfsd {
namespace {

TEST(CpmJson, SquareKnownText) {
  pfs::PfsMap m;
  m.degree = 1;
  m.stamp_ns = 42;
  m.map_pose_in_world = {10.5, -2.0, 0.25};
  m.control_points = {{0, 0}, {4, 0}, {4, 4}, {0, 4}};
  m.attributes = {pfs::BoundaryAttribute::kObstacle, pfs::BoundaryAttribute::kUnknown,
                  pfs::BoundaryAttribute::kObstacle, pfs::BoundaryAttribute::kObstacle};
  const auto r = pfs::to_cpm_region(pfs::MapQuery(m));
  ASSERT_TRUE(r.has_value());
  const std::string json = cpm_region_json(*r, m);
  const std::string head =
      "{\"stamp_ns\": 42, \"referencePose\": {\"x_m\": 10.5, \"y_m\": -2, \"yaw_rad\": 0.25}, "
      "\"perceptionRegion\": {\"perceptionRegionConfidence\": 95, \"perceptionRegionShape\": "
      "{\"polygonal\": {\"polygon\": [{\"xCoordinate\": 0, \"yCoordinate\": 0}, {\"xCoordinate\": "
      "400, \"yCoordinate\": 0}, {\"xCoordinate\": 400, \"yCoordinate\": 400}, {\"xCoordinate\": 0, "
      "\"yCoordinate\": 400}]}}, \"shadowingApplies\": true}, \"pfs\": {\"edgeAttributes\": "
      "[\"obstacle\", \"unknown\", \"obstacle\", \"obstacle\"], \"maxErrorM\": ";
  EXPECT_EQ(json.substr(0, head.size()), head);
  EXPECT_EQ(json.back(), '}');
}

TEST(CpmJson, SeventyPointMapSize) {
  std::mt19937_64 rng(3);
  const pfs::PfsMap m = pfs::v2v_test::star_map(rng, pfs::v2v_test::Spacing::kCurvature, 0.05);
  const auto r = pfs::to_cpm_region(pfs::MapQuery(m));
  ASSERT_TRUE(r.has_value());
  const std::string json = cpm_region_json(*r, m);
  EXPECT_LT(json.size(), 1500u);
  std::printf("CPM JSON of a 70-point map: %zu bytes, %zu vertices, error %.3f m\n", json.size(),
              r->polygon_cm.size(), r->max_error_m);
}

}  // namespace
}  // namespace pfsd
