#include "pfs/types.hpp"

#include <gtest/gtest.h>

namespace pfs {
namespace {

TEST(Pose2, TransformAndInverseRoundTrip) {
  const Pose2 pose{3.0, -2.0, 0.7};
  const Vec2 p(1.5, 4.0);
  const Vec2 q = pose.inverse_transform(pose.transform(p));
  EXPECT_NEAR(q.x(), p.x(), 1e-12);
  EXPECT_NEAR(q.y(), p.y(), 1e-12);
}

TEST(Pose2, TransformRotatesCounterClockwise) {
  const Pose2 pose{1.0, 0.0, M_PI / 2};
  const Vec2 q = pose.transform(Vec2(1.0, 0.0));
  EXPECT_NEAR(q.x(), 1.0, 1e-12);
  EXPECT_NEAR(q.y(), 1.0, 1e-12);
}

TEST(Pose2, ComposeThenBetweenGivesBack) {
  const Pose2 a{2.0, 1.0, 0.3};
  const Pose2 delta{0.5, -0.2, -1.1};
  const Pose2 b = a.compose(delta);
  const Pose2 d = a.between(b);
  EXPECT_NEAR(d.x_m, delta.x_m, 1e-12);
  EXPECT_NEAR(d.y_m, delta.y_m, 1e-12);
  EXPECT_NEAR(d.yaw_rad, delta.yaw_rad, 1e-12);
}

TEST(Pose2, WrapAngleStaysInHalfOpenPiRange) {
  EXPECT_NEAR(Pose2::wrap_angle(3 * M_PI), -M_PI, 1e-12);
  EXPECT_NEAR(Pose2::wrap_angle(-0.5), -0.5, 1e-12);
  EXPECT_NEAR(Pose2::wrap_angle(2 * M_PI + 0.25), 0.25, 1e-12);
}

}  // namespace
}  // namespace pfs
