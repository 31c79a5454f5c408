// Primitives' quantisation and precision (primitives.hpp).
#include "primitives.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "lattice.hpp"

namespace pfs::v2v_detail {
namespace {

// Corners of a rectangle with centre c, length l, width w and yaw (cos, sin) = (cy, sy).
std::array<Vec2, 4> rect_corners(const Vec2& c, double l, double w, double cy, double sy) {
  std::array<Vec2, 4> out;
  std::size_t k = 0;
  for (const double fx : {-0.5, 0.5}) {
    for (const double fy : {-0.5, 0.5}) {
      const double u = fx * l, v = fy * w;
      out[k++] = c + Vec2(cy * u - sy * v, sy * u + cy * v);
    }
  }
  return out;
}

// Largest squared corner displacement against the original corners `a`.
double rect_error2(const std::array<Vec2, 4>& a, const Vec2& c, double l, double w, double cy,
                   double sy) {
  const std::array<Vec2, 4> b = rect_corners(c, l, w, cy, sy);
  double worst = 0.0;
  for (std::size_t k = 0; k < 4; ++k) worst = std::max(worst, (a[k] - b[k]).squaredNorm());
  return worst;
}

}  // namespace

double quantise_primitives(const PfsMap& map, double pstep_m, int yaw_bits, Quantised& q) {
  q.m = map.primitives.size();
  double worst = 0.0;
  // Sizes (>= 0): the floor and the ceiling in steps, the ceiling only when in range.
  const auto size_options = [&](double v, std::array<std::int64_t, 2>& o) {
    o[0] = static_cast<std::int64_t>(std::floor(v / pstep_m));
    require(quantised_abs_m(o[0], pstep_m) <= kV2vMaxLocalCoordinate_m,
            "primitive size beyond 100 km after quantisation");
    o[1] = quantised_abs_m(o[0] + 1, pstep_m) <= kV2vMaxLocalCoordinate_m ? o[0] + 1 : o[0];
  };
  const std::uint32_t yaw_mask = (std::uint32_t{1} << yaw_bits) - 1u;
  for (std::size_t j = 0; j < q.m; ++j) {
    const Primitive& p = map.primitives[j];
    const bool rect = p.kind == Primitive::Kind::kRectangle;
    q.kind[j] = rect ? 1 : 0;
    Candidates cc;
    nearest_candidates(p.center_m, pstep_m, kCand, cc);
    std::array<std::int64_t, 2> s1{}, s2{};
    size_options(rect ? p.length_m : p.radius_m, s1);
    if (rect) size_options(p.width_m, s2);
    std::array<std::uint32_t, 2> yc{};
    if (rect) {
      const double levels = std::ldexp(1.0, yaw_bits);
      const double u = (Pose2::wrap_angle(p.yaw_rad) + M_PI) / kTwoPi * levels;
      const auto lo = static_cast<std::uint64_t>(std::floor(u));
      yc[0] = static_cast<std::uint32_t>(lo & yaw_mask);
      yc[1] = static_cast<std::uint32_t>((lo + 1) & yaw_mask);
    }
    // Trigonometry once per primitive, not per candidate.
    std::array<double, 2> ycos{}, ysin{};
    std::array<Vec2, 4> orig{};
    if (rect) {
      for (std::size_t t = 0; t < 2; ++t) {
        const double yaw = angle_of_code(yc[t], yaw_bits);
        ycos[t] = std::cos(yaw);
        ysin[t] = std::sin(yaw);
      }
      orig = rect_corners(p.center_m, p.length_m, p.width_m, std::cos(p.yaw_rad), std::sin(p.yaw_rad));
    }
    double best = std::numeric_limits<double>::infinity();
    for (int c = 0; c < cc.count; ++c) {
      const auto ci = static_cast<std::size_t>(c);
      const Vec2 centre = p.center_m + cc.e[ci];
      for (const std::int64_t a : s1) {
        if (!rect) {
          const double err = cc.e[ci].norm() + std::abs(static_cast<double>(a) * pstep_m - p.radius_m);
          if (err < best) best = err, q.cx[j] = cc.i[ci], q.cy[j] = cc.j[ci], q.s1[j] = a, q.s2[j] = 0, q.yaw[j] = 0;
          continue;
        }
        for (const std::int64_t b : s2) {
          for (std::size_t t = 0; t < 2; ++t) {
            const double err = std::sqrt(rect_error2(orig, centre, static_cast<double>(a) * pstep_m,
                                                     static_cast<double>(b) * pstep_m, ycos[t], ysin[t]));
            if (err < best) best = err, q.cx[j] = cc.i[ci], q.cy[j] = cc.j[ci], q.s1[j] = a, q.s2[j] = b, q.yaw[j] = yc[t];
          }
        }
      }
    }
    worst = std::max(worst, best);
  }
  return worst;
}

double choose_primitive_precision(const PfsMap& map, const V2vEncodeOptions& o, Quantised& q) {
  q.m = map.primitives.size();
  if (q.m == 0) {
    q.pstep_code = 0;
    q.yaw_bits = 0;
    return 0.0;
  }
  q.yaw_bits = o.yaw_bits;
  if (q.yaw_bits == 0) {
    for (q.yaw_bits = 10; q.yaw_bits < kV2vMaxYawBits; ++q.yaw_bits) {
      double worst = 0.0;
      const double levels = std::ldexp(1.0, q.yaw_bits);
      for (const Primitive& p : map.primitives) {
        if (p.kind != Primitive::Kind::kRectangle) continue;
        const double u = (Pose2::wrap_angle(p.yaw_rad) + M_PI) / kTwoPi * levels;
        const double dyaw = std::abs(u - std::round(u)) * kTwoPi / levels;
        worst = std::max(worst, 0.5 * std::hypot(p.length_m, p.width_m) * dyaw);
      }
      if (worst <= 0.25 * o.max_error_m) break;
    }
  }
  if (o.primitive_step_m > 0.0) {
    q.pstep_code = v2v_step_code_of(o.primitive_step_m);
    return quantise_primitives(map, step_of(q.pstep_code), q.yaw_bits, q);
  }
  // The coarsest code not above twice the target (max_error_m <= 0.1: at most code 193).
  std::int64_t start = code_at_least_mm(std::floor(2.0 * o.max_error_m / kV2vStepUnit_m));
  if (start > 1 && step_mm_of(start) > 2.0 * o.max_error_m / kV2vStepUnit_m) --start;
  double err = 0.0;
  // Steps of about 6 % (1 mm at the default target): a primitive costs a few bits per halving
  // of its step, so a finer scan would save well under a bit per primitive. Above 192 mm one
  // code is already 3-8 %.
  for (q.pstep_code = start; q.pstep_code >= 1;
       q.pstep_code -= q.pstep_code > kV2vExactStepCodes
                           ? 1
                           : std::max<std::int64_t>(1, q.pstep_code / 16)) {
    err = quantise_primitives(map, step_of(q.pstep_code), q.yaw_bits, q);
    if (err <= o.max_error_m || q.pstep_code == 1) break;
  }
  return err;
}

}  // namespace pfs::v2v_detail
