#include "pfs/bspline.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace pfs {
namespace {

void check_degree_and_t(int degree, double t) {
  if (degree < 0 || degree > kMaxBsplineDegree) {
    throw std::invalid_argument("B-spline degree " + std::to_string(degree) +
                                " is outside [0, " + std::to_string(kMaxBsplineDegree) + "]");
  }
  if (!std::isfinite(t) || t < 0.0 || t > 1.0) {
    throw std::invalid_argument("B-spline local parameter t = " + std::to_string(t) +
                                " is outside [0, 1]");
  }
}

}  // namespace

std::array<double, kMaxBsplineDegree + 1> uniform_bspline_basis(int degree, double t) {
  check_degree_and_t(degree, t);
  // Cox-de Boor recursion on the integer knots 0, 1, ..., 2p+1 at u = p + t. N[i] holds N_{i,d}.
  // Degree 0: only the interval [p, p+1) is active. It is forced active for t = 1 too, so the
  // polynomial pieces of segment k are continued to its end point instead of dropping to zero.
  std::array<double, 2 * kMaxBsplineDegree + 2> n{};
  const int p = degree;
  const double u = p + t;
  n[static_cast<std::size_t>(p)] = 1.0;
  for (int d = 1; d <= p; ++d) {
    for (int i = 0; i + d <= 2 * p; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      const double left = (u - i) / d * n[ui];
      const double right = (i + d + 1 - u) / d * n[ui + 1];
      n[ui] = left + right;
    }
  }
  std::array<double, kMaxBsplineDegree + 1> w{};
  for (int j = 0; j <= p; ++j) w[static_cast<std::size_t>(j)] = n[static_cast<std::size_t>(j)];
  return w;
}

Vec2 evaluate_closed_bspline(std::span<const Vec2> control_points, int degree, int segment,
                             double t) {
  const int count = static_cast<int>(control_points.size());
  if (count == 0) throw std::invalid_argument("B-spline has no control points");
  if (segment < 0 || segment >= count) {
    throw std::invalid_argument("B-spline segment " + std::to_string(segment) +
                                " is outside [0, " + std::to_string(count) + ")");
  }
  const auto w = uniform_bspline_basis(degree, t);
  Vec2 p = Vec2::Zero();
  for (int j = 0; j <= degree; ++j) {
    p += w[static_cast<std::size_t>(j)] * control_points[static_cast<std::size_t>((segment + j) % count)];
  }
  return p;
}

void sample_closed_bspline(std::span<const Vec2> control_points, int degree,
                           int samples_per_segment, std::vector<Vec2>& out) {
  if (samples_per_segment < 1) {
    throw std::invalid_argument("samples_per_segment must be >= 1, got " +
                                std::to_string(samples_per_segment));
  }
  const int count = static_cast<int>(control_points.size());
  if (count == 0) throw std::invalid_argument("B-spline has no control points");
  check_degree_and_t(degree, 0.0);
  out.resize(static_cast<std::size_t>(count) * static_cast<std::size_t>(samples_per_segment));
  std::size_t o = 0;
  for (int k = 0; k < count; ++k) {
    for (int i = 0; i < samples_per_segment; ++i) {
      out[o++] = evaluate_closed_bspline(control_points, degree, k,
                                         static_cast<double>(i) / samples_per_segment);
    }
  }
}

int dominant_basis_offset(int degree, double t) {
  const auto w = uniform_bspline_basis(degree, t);
  int best = 0;
  for (int j = 1; j <= degree; ++j) {
    if (w[static_cast<std::size_t>(j)] > w[static_cast<std::size_t>(best)]) best = j;
  }
  return best;
}

}  // namespace pfs
