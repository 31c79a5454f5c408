// Evaluation of closed uniform B-splines, the curve of a PFS map's outer boundary.
//
// A closed uniform B-spline of degree p with control points P_0..P_{n-1} has n segments; segment
// k (k = 0..n-1) blends P_k..P_{k+p} (indices mod n) with the uniform B-spline basis, at local
// parameter t in [0, 1]. Segment k at t = 1 equals segment k+1 at t = 0.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "pfs/types.hpp"

namespace pfs {

/// Highest degree supported: the basis is computed in fixed-size storage (no heap).
inline constexpr int kMaxBsplineDegree = 15;

/// Uniform B-spline basis weights of degree `degree` at local parameter `t` in [0, 1]:
/// weights[j] multiplies P_{k+j} in segment k, j = 0..degree. The weights are non-negative and
/// sum to 1. Throws std::invalid_argument for a degree outside [0, kMaxBsplineDegree] or t
/// outside [0, 1] (or not finite).
std::array<double, kMaxBsplineDegree + 1> uniform_bspline_basis(int degree, double t);

/// Point of segment `segment` at local parameter `t` of the closed uniform B-spline.
/// Throws std::invalid_argument for no control points, a bad degree or t, or a segment index
/// outside [0, n).
Vec2 evaluate_closed_bspline(std::span<const Vec2> control_points, int degree, int segment,
                             double t);

/// The whole closed curve sampled densely: `samples_per_segment` points per segment (t = i /
/// samples_per_segment, i = 0..samples_per_segment-1), segment after segment, written into `out`
/// (resized to n * samples_per_segment; its capacity is reused). Throws like
/// evaluate_closed_bspline, or for samples_per_segment < 1.
void sample_closed_bspline(std::span<const Vec2> control_points, int degree,
                           int samples_per_segment, std::vector<Vec2>& out);

/// Index offset j (0..degree) of the control point with the largest weight at local parameter t
/// of a segment; ties go to the lower index. Segment k's point at t "belongs" to control point
/// (k + j) mod n — the association used to colour a curve stretch by its control point's
/// attribute.
int dominant_basis_offset(int degree, double t);

}  // namespace pfs
