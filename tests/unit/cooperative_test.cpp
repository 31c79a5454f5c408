// The cooperative map (pfs/cooperative.hpp): a received map placed in the ego's frame adds free
// space the ego has not seen, never frees what the ego sees occupied, fades with age and
// placement uncertainty, and keeps a margin of its placement uncertainty off its boundary.
#include "pfs/cooperative.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "pfs/map_query.hpp"

namespace {

using pfs::CooperativeInput;
using pfs::CooperativeMapper;
using pfs::CooperativeOptions;
using pfs::CooperativeReport;
using pfs::GridView;
using pfs::PfsMap;
using pfs::Pose2;
using pfs::Vec2;

constexpr double kRes = 0.2;
const Vec2 kOrigin(-5.0, -20.0);
constexpr int kSize = 200;  // 40 m x 40 m

// A street along +x (free, |y| < 3), walls at |y| in [3, 3.6] (occupied) except a gap at
// x in [12, 16] on the left side that the ego has not seen through (unknown), unknown beyond.
struct EgoGrid {
  std::vector<float> p = std::vector<float>(kSize * kSize, 0.5f);
  EgoGrid() {
    for (int r = 0; r < kSize; ++r) {
      for (int c = 0; c < kSize; ++c) {
        const Vec2 x = center(c, r);
        float& v = p[static_cast<std::size_t>(r * kSize + c)];
        if (x.x() < -1.0 || x.x() > 30.0) continue;
        if (std::abs(x.y()) < 3.0) v = 0.9f;
        const bool in_gap = x.y() > 0 && x.x() > 12.0 && x.x() < 16.0;
        if (std::abs(x.y()) >= 3.0 && std::abs(x.y()) < 3.6 && !in_gap) v = 0.1f;
      }
    }
  }
  static Vec2 center(int c, int r) {
    return kOrigin + Vec2((c + 0.5) * kRes, (r + 0.5) * kRes);
  }
  float at(const Vec2& x) const {
    const int c = static_cast<int>(std::floor((x.x() - kOrigin.x()) / kRes));
    const int r = static_cast<int>(std::floor((x.y() - kOrigin.y()) / kRes));
    return p[static_cast<std::size_t>(r * kSize + c)];
  }
  GridView view() const { return GridView{p.data(), kSize, kSize, kSize, kRes, kOrigin}; }
};

// The other vehicle's map: a plaza x in [9, 19], y in [1, 12] joined to the street, as a degree-1
// closed curve (its boundary is the control polygon), in a map frame at `pose` (odometry frame),
// obstacle everywhere but the side towards the street.
PfsMap plaza_map(const Pose2& pose) {
  PfsMap m;
  m.degree = 1;
  m.map_pose_in_world = pose;
  const std::vector<Vec2> world = {Vec2(9, 1),  Vec2(12, 1), Vec2(16, 1), Vec2(19, 1),
                                   Vec2(19, 12), Vec2(9, 12)};
  for (const Vec2& x : world) m.control_points.push_back(pose.inverse_transform(x));
  // Attribute i colours the stretch around control point i: the street side is unknown.
  m.attributes = {pfs::BoundaryAttribute::kUnknown, pfs::BoundaryAttribute::kUnknown,
                  pfs::BoundaryAttribute::kUnknown, pfs::BoundaryAttribute::kObstacle,
                  pfs::BoundaryAttribute::kObstacle, pfs::BoundaryAttribute::kObstacle};
  return m;
}

// The ego map as the pipeline makes it: extracted from the ego grid at `pose`, in the map frame.
PfsMap ego_map_at(const Pose2& pose) {
  static const EgoGrid grid;
  pfs::Extractor extractor({});
  const pfs::ExtractionResult& r = extractor.extract(grid.view(), pose);
  PfsMap m;
  pfs::transform_map(r.map, pose.inverse(), m);
  m.map_pose_in_world = pose;
  m.stamp_ns = 123;
  return m;
}

const Pose2 kEgo{2.0, 0.0, 0.0};
const Pose2 kSenderFrame{20.0, 15.0, -2.0};

TEST(Cooperative, ReceivedFreeSpaceOpensThePlazaButNeverFreesEgoObstacles) {
  const EgoGrid ego;
  CooperativeMapper mapper({}, {});
  const PfsMap received = plaza_map(kSenderFrame);
  const CooperativeInput in{7, &received, 0.1, 0.1, 0.002};
  CooperativeReport rep;
  const PfsMap& coop = mapper.update(ego.view(), ego_map_at(kEgo), {&in, 1}, &rep);
  EXPECT_TRUE(rep.extracted);
  EXPECT_EQ(rep.maps_used, 1u);
  EXPECT_GT(rep.cells_free_evidence, 1000u);  // ~10 m x 10 m of plaza at 0.2 m
  EXPECT_GT(rep.cells_protected, 0u);         // the wall beside the gap lies inside the plaza
  const GridView fused = mapper.fused();
  int plaza_free = 0, plaza_cells = 0, wall_changed = 0, wall_cells = 0;
  for (int r = 0; r < kSize; ++r) {
    for (int c = 0; c < kSize; ++c) {
      const Vec2 x = EgoGrid::center(c, r);
      const float before = ego.p[static_cast<std::size_t>(r * kSize + c)];
      const float after = fused.at(c, r);
      if (before < 0.45f) {  // every cell the ego sees occupied stays as occupied
        ++wall_cells;
        if (after > before) ++wall_changed;
      }
      if (x.x() > 10.5 && x.x() < 17.5 && x.y() > 4.0 && x.y() < 10.5) {
        ++plaza_cells;
        if (after >= 0.7f) ++plaza_free;
      }
    }
  }
  EXPECT_EQ(wall_changed, 0) << "of " << wall_cells << " occupied cells";
  EXPECT_EQ(plaza_free, plaza_cells);
  // The cooperative map reaches into the plaza through the gap; the ego's street is in it too.
  ASSERT_FALSE(coop.control_points.empty());
  EXPECT_EQ(coop.map_pose_in_world.x_m, kEgo.x_m);
  EXPECT_EQ(coop.stamp_ns, 123);
  const pfs::MapQuery q(coop);
  EXPECT_TRUE(q.is_free(kEgo.inverse_transform(Vec2(14.0, 7.0))));
  EXPECT_TRUE(q.is_free(kEgo.inverse_transform(Vec2(8.0, 0.0))));
  EXPECT_FALSE(q.is_free(kEgo.inverse_transform(Vec2(10.5, 3.3))));  // the wall
  // The ego map alone stops at the wall's gap.
  const pfs::MapQuery ego_only(ego_map_at(kEgo));
  EXPECT_TRUE(ego_only.is_free(kEgo.inverse_transform(Vec2(8.0, 0.0))));
  EXPECT_FALSE(ego_only.is_free(kEgo.inverse_transform(Vec2(14.0, 7.0))));
}

// Free cells the ego grid has beyond both maps (seen across an impassable row of posts) stay out
// of the cooperative map even where received space touches them.
TEST(Cooperative, FreeSpaceInNeitherMapStaysOut) {
  EgoGrid ego;
  // The ego sees a yard (x 17..28, y 4..12) as free beyond the wall it cannot pass (so it is
  // not in the ego map); the received plaza, all of its boundary unknown, overlaps its side.
  for (int r = 0; r < kSize; ++r)
    for (int c = 0; c < kSize; ++c) {
      const Vec2 x = EgoGrid::center(c, r);
      if (x.x() > 17.0 && x.x() < 28.0 && x.y() > 4.0 && x.y() < 12.0)
        ego.p[static_cast<std::size_t>(r * kSize + c)] = 0.9f;
    }
  CooperativeMapper mapper({}, {});
  PfsMap received = plaza_map(kSenderFrame);
  received.attributes.assign(received.attributes.size(), pfs::BoundaryAttribute::kUnknown);
  const CooperativeInput in{7, &received, 0.1, 0.1, 0.002};
  pfs::Extractor extractor({});
  PfsMap ego_map;
  pfs::transform_map(extractor.extract(ego.view(), kEgo).map, kEgo.inverse(), ego_map);
  ego_map.map_pose_in_world = kEgo;
  const PfsMap& coop = mapper.update(ego.view(), ego_map, {&in, 1});
  const pfs::MapQuery q(coop);
  EXPECT_TRUE(q.is_free(kEgo.inverse_transform(Vec2(14.0, 7.0))));   // the received plaza
  EXPECT_FALSE(q.is_free(kEgo.inverse_transform(Vec2(24.0, 8.0))));  // the yard: in neither
  EXPECT_EQ(mapper.fused().at(static_cast<int>((24.0 - kOrigin.x()) / kRes),
                              static_cast<int>((8.0 - kOrigin.y()) / kRes)),
            0.5f);
}

TEST(Cooperative, MarginOfThePlacementUncertaintyIsKeptOffTheReceivedBoundary) {
  const EgoGrid ego;
  const PfsMap received = plaza_map(kSenderFrame);
  CooperativeOptions opt;
  opt.max_sigma_m = 2.0;
  CooperativeMapper mapper(opt, {});
  const CooperativeInput in{7, &received, 0.0, 0.5, 0.0};  // margin 2 sigma = 1 m
  mapper.update(ego.view(), ego_map_at(kEgo), {&in, 1});
  const GridView fused = mapper.fused();
  const pfs::MapQuery q(received);
  int near_edge_gained = 0, deep_gained = 0, deep = 0;
  for (int r = 0; r < kSize; ++r) {
    for (int c = 0; c < kSize; ++c) {
      const Vec2 x = EgoGrid::center(c, r);
      if (ego.p[static_cast<std::size_t>(r * kSize + c)] != 0.5f) continue;  // ego-unknown only
      const double d = q.signed_distance(kSenderFrame.inverse_transform(x));
      const bool gained = fused.at(c, r) > 0.5f;
      if (d > 0.0 && d < 0.9 && gained) ++near_edge_gained;
      if (d > 1.3) {
        ++deep;
        if (gained) ++deep_gained;
      }
    }
  }
  EXPECT_EQ(near_edge_gained, 0);
  EXPECT_EQ(deep_gained, deep);
  EXPECT_GT(deep, 500);
}

TEST(Cooperative, OldOrUncertainMapsAddNothingAndFreshnessWeighs) {
  const EgoGrid ego;
  const PfsMap received = plaza_map(kSenderFrame);
  CooperativeMapper mapper({}, {});
  const PfsMap ego_map = ego_map_at(kEgo);
  CooperativeReport rep;
  const CooperativeInput old{7, &received, 1.5, 0.1, 0.0};
  const PfsMap& a = mapper.update(ego.view(), ego_map, {&old, 1}, &rep);
  EXPECT_EQ(rep.maps_too_old, 1u);
  EXPECT_FALSE(rep.extracted);
  EXPECT_EQ(a.stamp_ns, ego_map.stamp_ns);  // the ego map, copied
  const CooperativeInput vague{7, &received, 0.0, 3.0, 0.0};
  mapper.update(ego.view(), ego_map, {&vague, 1}, &rep);
  EXPECT_EQ(rep.maps_too_uncertain, 1u);
  EXPECT_FALSE(rep.extracted);

  // The same map 0.1 s and 0.9 s old: the older one adds less free evidence.
  const Vec2 plaza(14.0, 7.0);
  const auto fused_at = [&](double age_s) {
    const CooperativeInput in{7, &received, age_s, 0.1, 0.0};
    mapper.update(ego.view(), ego_map, {&in, 1});
    const GridView f = mapper.fused();
    const int c = static_cast<int>(std::floor((plaza.x() - kOrigin.x()) / kRes));
    const int r = static_cast<int>(std::floor((plaza.y() - kOrigin.y()) / kRes));
    return f.at(c, r);
  };
  const float fresh = fused_at(0.1), older = fused_at(0.9);
  EXPECT_GT(fresh, older);
  EXPECT_GT(older, 0.5f);
  // w = exp(-age / 2 s) / (1 + (sigma / 1 m)^2), free probability sigmoid(0 + 1.4 w).
  EXPECT_NEAR(fresh, 1.0 / (1.0 + std::exp(-1.4 * std::exp(-0.1 / 2.0) / 1.01)), 1e-4);
}

TEST(Cooperative, BadOptionsAreNamed) {
  CooperativeOptions o;
  o.age_time_constant_s = 0.0;
  EXPECT_THROW(CooperativeMapper(o, {}), std::invalid_argument);
  o = {};
  o.ego_occupied_below = 0.7;
  EXPECT_THROW(CooperativeMapper(o, {}), std::invalid_argument);
  o = {};
  o.max_maps = 0;
  EXPECT_THROW(CooperativeMapper(o, {}), std::invalid_argument);
}

}  // namespace
