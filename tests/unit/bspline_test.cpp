#include "pfs/bspline.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <stdexcept>
#include <vector>

namespace pfs {
namespace {

TEST(UniformBsplineBasis, QuadraticMatchesClosedForm) {
  // The uniform quadratic basis: (1-t)^2/2, (1 + 2t - 2t^2)/2, t^2/2.
  for (double t : {0.0, 0.25, 0.5, 0.8, 1.0}) {
    const auto w = uniform_bspline_basis(2, t);
    EXPECT_NEAR(w[0], (1 - t) * (1 - t) / 2, 1e-12) << t;
    EXPECT_NEAR(w[1], (1 + 2 * t - 2 * t * t) / 2, 1e-12) << t;
    EXPECT_NEAR(w[2], t * t / 2, 1e-12) << t;
  }
}

TEST(UniformBsplineBasis, CubicMatchesClosedForm) {
  for (double t : {0.0, 0.3, 1.0}) {
    const auto w = uniform_bspline_basis(3, t);
    EXPECT_NEAR(w[0], std::pow(1 - t, 3) / 6, 1e-12);
    EXPECT_NEAR(w[1], (3 * t * t * t - 6 * t * t + 4) / 6, 1e-12);
    EXPECT_NEAR(w[2], (-3 * t * t * t + 3 * t * t + 3 * t + 1) / 6, 1e-12);
    EXPECT_NEAR(w[3], t * t * t / 6, 1e-12);
  }
}

TEST(UniformBsplineBasis, PartitionOfUnityForEveryDegree) {
  for (int p = 0; p <= kMaxBsplineDegree; ++p) {
    for (double t : {0.0, 0.17, 0.5, 0.99, 1.0}) {
      const auto w = uniform_bspline_basis(p, t);
      double sum = 0.0;
      for (int j = 0; j <= p; ++j) {
        EXPECT_GE(w[static_cast<std::size_t>(j)], -1e-12);
        sum += w[static_cast<std::size_t>(j)];
      }
      EXPECT_NEAR(sum, 1.0, 1e-9) << "degree " << p << " t " << t;
    }
  }
}

TEST(UniformBsplineBasis, RejectsBadArguments) {
  EXPECT_THROW(uniform_bspline_basis(-1, 0.5), std::invalid_argument);
  EXPECT_THROW(uniform_bspline_basis(kMaxBsplineDegree + 1, 0.5), std::invalid_argument);
  EXPECT_THROW(uniform_bspline_basis(2, 1.5), std::invalid_argument);
  EXPECT_THROW(uniform_bspline_basis(2, std::nan("")), std::invalid_argument);
}

TEST(ClosedBspline, SegmentsJoinContinuouslyAroundTheLoop) {
  const std::vector<Vec2> cp = {{0, 0}, {4, 0}, {4, 3}, {1, 5}, {-1, 2}};
  for (int p = 1; p <= 4; ++p) {
    for (int k = 0; k < 5; ++k) {
      const Vec2 end = evaluate_closed_bspline(cp, p, k, 1.0);
      const Vec2 start = evaluate_closed_bspline(cp, p, (k + 1) % 5, 0.0);
      EXPECT_NEAR((end - start).norm(), 0.0, 1e-12) << "degree " << p << " segment " << k;
    }
  }
}

TEST(ClosedBspline, QuadraticSegmentStartsAtMidpointOfItsFirstTwoControlPoints) {
  // Degree 2, t = 0: weights (1/2, 1/2, 0), so segment 4 starts halfway between P_4 and P_0
  // (indices wrap).
  const std::vector<Vec2> cp = {{0, 0}, {4, 0}, {4, 3}, {1, 5}, {-2, 2}};
  const Vec2 p = evaluate_closed_bspline(cp, 2, 4, 0.0);
  EXPECT_NEAR(p.x(), -1.0, 1e-12);
  EXPECT_NEAR(p.y(), 1.0, 1e-12);
}

TEST(ClosedBspline, RegularPolygonGivesCurveInsideIt) {
  // Control points on a circle of radius 10: the closed spline is a smooth curve inside the
  // control polygon and close to a circle of radius slightly below 10.
  std::vector<Vec2> cp;
  const int n = 24;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    cp.emplace_back(10 * std::cos(a), 10 * std::sin(a));
  }
  std::vector<Vec2> samples;
  sample_closed_bspline(cp, 2, 10, samples);
  ASSERT_EQ(samples.size(), static_cast<std::size_t>(n * 10));
  for (const Vec2& s : samples) {
    EXPECT_LT(s.norm(), 10.0 + 1e-9);
    EXPECT_GT(s.norm(), 9.8);
  }
}

TEST(ClosedBspline, RejectsBadArguments) {
  const std::vector<Vec2> cp = {{0, 0}, {1, 0}, {1, 1}};
  const std::vector<Vec2> none;
  std::vector<Vec2> out;
  EXPECT_THROW(evaluate_closed_bspline(none, 2, 0, 0.0), std::invalid_argument);
  EXPECT_THROW(evaluate_closed_bspline(cp, 2, 3, 0.0), std::invalid_argument);
  EXPECT_THROW(evaluate_closed_bspline(cp, 2, -1, 0.0), std::invalid_argument);
  EXPECT_THROW(sample_closed_bspline(cp, 2, 0, out), std::invalid_argument);
  EXPECT_THROW(sample_closed_bspline(none, 2, 4, out), std::invalid_argument);
}

TEST(DominantBasisOffset, QuadraticAlwaysMiddleControlPoint) {
  // For degree 2 the middle weight (1 + 2t - 2t^2)/2 > 1/2 dominates on all of (0, 1]; at t = 0
  // it ties with the first weight and the tie goes to the lower index.
  for (double t = 0.05; t <= 1.0; t += 0.05) EXPECT_EQ(dominant_basis_offset(2, t), 1) << t;
  EXPECT_EQ(dominant_basis_offset(2, 0.0), 0);
}

TEST(DominantBasisOffset, CubicSwitchesAtHalf) {
  EXPECT_EQ(dominant_basis_offset(3, 0.2), 1);
  EXPECT_EQ(dominant_basis_offset(3, 0.8), 2);
  EXPECT_EQ(dominant_basis_offset(1, 0.2), 0);
  EXPECT_EQ(dominant_basis_offset(1, 0.7), 1);
}

}  // namespace
}  // namespace pfs
