// pfs::transformed / pfs::transform_map (pfs_map.hpp): a PFS map moved by a pose, the one place
// that moves control points, primitive centres and rectangle yaws between frames.
#include <gtest/gtest.h>

#include <cmath>

#include "pfs/pfs_map.hpp"

namespace pfs {
namespace {

PfsMap sample_map() {
  PfsMap m;
  m.stamp_ns = 123;
  m.map_pose_in_world = Pose2{5.0, 6.0, 0.5};
  m.degree = 3;
  m.control_points = {Vec2(1, 0), Vec2(0, 2), Vec2(-3, -1)};
  m.attributes = {BoundaryAttribute::kObstacle, BoundaryAttribute::kUnknown,
                  BoundaryAttribute::kObstacle};
  m.primitives = {Primitive::circle(Vec2(2, 0), 0.5),
                  Primitive::rectangle(Vec2(0, -1), 4.0, 2.0, 3.0)};
  return m;
}

TEST(PfsMapTransform, MovesPointsCentresAndRectangleYaws) {
  const PfsMap m = sample_map();
  const Pose2 pose{10.0, -2.0, M_PI / 2};  // a quarter turn: (x, y) -> (10 - y, -2 + x)
  const PfsMap w = transformed(m, pose);
  ASSERT_EQ(w.control_points.size(), 3u);
  EXPECT_NEAR(w.control_points[0].x(), 10.0, 1e-12);
  EXPECT_NEAR(w.control_points[0].y(), -1.0, 1e-12);
  EXPECT_NEAR(w.control_points[1].x(), 8.0, 1e-12);
  EXPECT_NEAR(w.control_points[1].y(), -2.0, 1e-12);
  EXPECT_NEAR(w.control_points[2].x(), 11.0, 1e-12);
  EXPECT_NEAR(w.control_points[2].y(), -5.0, 1e-12);
  EXPECT_NEAR(w.primitives[0].center_m.x(), 10.0, 1e-12);
  EXPECT_NEAR(w.primitives[0].center_m.y(), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(w.primitives[0].radius_m, 0.5);
  EXPECT_DOUBLE_EQ(w.primitives[0].yaw_rad, 0.0);  // circles have no orientation
  EXPECT_NEAR(w.primitives[1].center_m.x(), 11.0, 1e-12);
  EXPECT_NEAR(w.primitives[1].center_m.y(), -2.0, 1e-12);
  // 3 + pi/2 wraps to 3 + pi/2 - 2 pi.
  EXPECT_NEAR(w.primitives[1].yaw_rad, 3.0 + M_PI / 2 - 2 * M_PI, 1e-12);
  EXPECT_DOUBLE_EQ(w.primitives[1].length_m, 4.0);
  // Everything that is not geometry is copied.
  EXPECT_EQ(w.stamp_ns, 123);
  EXPECT_EQ(w.degree, 3);
  EXPECT_EQ(w.attributes, m.attributes);
  EXPECT_DOUBLE_EQ(w.map_pose_in_world.x_m, 5.0);
}

TEST(PfsMapTransform, InversePoseUndoesTheMove) {
  const PfsMap m = sample_map();
  const Pose2 pose{-7.5, 3.25, -2.2};
  const Pose2 inv = pose.inverse();
  for (const Vec2& p : {Vec2(1, 2), Vec2(-40, 17)})
    EXPECT_NEAR((inv.transform(p) - pose.inverse_transform(p)).norm(), 0.0, 1e-12);
  PfsMap back;
  transform_map(transformed(m, pose), inv, back);
  for (std::size_t i = 0; i < m.control_points.size(); ++i)
    EXPECT_NEAR((back.control_points[i] - m.control_points[i]).norm(), 0.0, 1e-12);
  for (std::size_t i = 0; i < m.primitives.size(); ++i) {
    EXPECT_NEAR((back.primitives[i].center_m - m.primitives[i].center_m).norm(), 0.0, 1e-12);
    EXPECT_NEAR(std::remainder(back.primitives[i].yaw_rad - m.primitives[i].yaw_rad, 2 * M_PI),
                0.0, 1e-12);
  }
}

TEST(PfsMapTransform, InPlaceAndCapacityReuse) {
  PfsMap m = sample_map();
  const PfsMap expected = transformed(m, Pose2{1.0, 1.0, 1.0});
  transform_map(m, Pose2{1.0, 1.0, 1.0}, m);  // out may be in
  for (std::size_t i = 0; i < m.control_points.size(); ++i)
    EXPECT_EQ(m.control_points[i], expected.control_points[i]);
  EXPECT_EQ(m.attributes, expected.attributes);
  // Into a map that already has the capacity: the buffers are kept, not reallocated.
  PfsMap out = sample_map();
  const Vec2* points = out.control_points.data();
  const Primitive* prims = out.primitives.data();
  transform_map(sample_map(), Pose2{2.0, 0.0, 0.0}, out);
  EXPECT_EQ(out.control_points.data(), points);
  EXPECT_EQ(out.primitives.data(), prims);
  EXPECT_NEAR(out.control_points[0].x(), 3.0, 1e-12);
}

}  // namespace
}  // namespace pfs
