// V2V codec (docs/v2v-format.md). The encoder places every position on an absolute hexagonal
// lattice of the map frame (so errors never accumulate along the curve): control points on one
// of step a (their nearest points, or, when a had to be coarsened, the choice among the 4 nearest
// that keeps the decoded curve closest), primitives on their own finer one; then it codes the
// integer control points predictively with adaptive Rice codes; the predictor and code
// parameters are chosen per sample by exact bit counting, so the smallest candidate is written.
#include "pfs/v2v_codec.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>

#include "v2v_bits.hpp"

namespace pfs {
namespace {

using v2v_detail::AdaptiveK;
using v2v_detail::BitCounter;
using v2v_detail::BitReader;
using v2v_detail::BitWriter;

constexpr std::int64_t kMaxAbsSteps = std::int64_t{1} << 30;

// Widths of the bit stream's fixed-size fields, in bits: the one table that the writers
// (put_sized, put_header, put_body) and the readers (get_sized, decode_header, decode_body) take
// them from.
namespace field {
// Header integers of variable size (vehicle id, pose position) are a 6-bit bit length L and then
// L bits, so small values (the usual ids, an odometry frame near its origin) cost little.
constexpr int kLength = 6;
constexpr int kStamp = 64;    // map stamp, ns
constexpr int kPoseYaw = 22;  // reference yaw: pi / 2^22 = 7.5e-7 rad, 0.075 mm at 100 m
// Shared-frame reference (after a kFlag that says whether it is there): latitude + 90 deg and
// longitude + 180 deg in 1e-7 deg, the heading in kPoseYaw bits, two confidence classes.
constexpr int kLatitude = 31;   // 0 .. 1.8e9
constexpr int kLongitude = 32;  // 0 .. 3.6e9
constexpr int kConfidence = 3;
constexpr int kStepCode = 8;  // position step code; the primitives' step code too
constexpr int kDegree = 3;
constexpr int kCount = 8;    // control points n, primitives m
constexpr int kError = 8;    // achieved error, mm
constexpr int kMode = 4;     // control point predictor mode
constexpr int kParam = 5;    // Rice parameters k0, k_first, k_pos, k_size
constexpr int kReset = 2;    // adaptive k reset code
constexpr int kOutlier = 1;  // adaptive k outlier code
constexpr int kYawBits = 4;  // primitive yaw bits - kV2vMinYawBits
constexpr int kFlag = 1;     // coupling, attribute runs, attribute bit, rectangle
constexpr int kRunK = 3;     // Rice parameter of the attribute runs
// Not a width: the fixed Rice parameter of the attribute run count, written and read once each.
constexpr int kRunCountRiceK = 1;
}  // namespace field
// Flags are read with BitReader::get_bit.
static_assert(field::kFlag == 1);

constexpr int kMaxParamK = (1 << field::kParam) - 1;
constexpr double kTwoPi = 2.0 * M_PI;
constexpr int kMaxIdBits = 32;
constexpr int kMaxPoseBits = 33;  // zigzag of an int32
constexpr double kMaxPoseAbs_m = 2.2e6;  // coarse pre-check before the int32 millimetre check

// Integer form of a map: lattice coordinates (x = i, y = j) and sizes in steps. Fixed-size, on
// the stack: the encoder allocates nothing.
struct Quantised {
  std::size_t n = 0;
  std::size_t m = 0;
  std::array<std::int64_t, kV2vMaxControlPoints> x{};
  std::array<std::int64_t, kV2vMaxControlPoints> y{};
  std::array<std::uint8_t, kV2vMaxControlPoints> attr{};
  std::array<std::uint8_t, kV2vMaxPrimitives> kind{};
  std::array<std::int64_t, kV2vMaxPrimitives> cx{};
  std::array<std::int64_t, kV2vMaxPrimitives> cy{};
  std::array<std::int64_t, kV2vMaxPrimitives> s1{};  // radius (circle) or length (rectangle)
  std::array<std::int64_t, kV2vMaxPrimitives> s2{};  // width (rectangle)
  std::array<std::uint32_t, kV2vMaxPrimitives> yaw{};
  std::int64_t pstep_code = 0;  // primitives' step in mm (when m > 0)
  int yaw_bits = 0;             // rectangle yaw bits (when m > 0)
  std::uint32_t error_code = 0;  // achieved error in mm, rounded up, 255 = 255 mm or more
};

struct Params {
  int mode = 0;
  bool couple = false;
  int k0 = 0;
  int reset_code = 0;  // n_max = 4 << reset_code
  int outlier_code = 0;  // outlier cap (1, 2) x mean + (2, 4)
  int k_first = 0;  // first control point
  int k_pos = 0;    // primitive centres
  int k_size = 0;
  bool attr_rle = false;
  int k_run = 0;
};

std::uint32_t n_max_of(int reset_code) { return 4u << reset_code; }
// Two outlier caps of the adaptive Rice parameter, chosen per sample: tight (1 x mean + 2) suits
// smooth curves, loose (2 x mean + 4) curves with many corners. Tuned on the test maps.
std::uint64_t outlier_cap_of(int code) { return code == 0 ? 1 : 2; }
std::uint64_t outlier_add_of(int code) { return code == 0 ? 2 : 4; }

// Predictors of control point i from the three before it (a, b, c = P[i-1], P[i-2], P[i-3]):
// P = a + (alpha * v + beta * w) / 4 with velocity v = a - b and acceleration w = v - (b - c).
// Mode = 4 * alpha index + beta index: (0, 0) is first order, (4, 0) second order (constant
// velocity), (4, 4) third order (constant acceleration, smooth curves), the others damped forms
// for curves whose spacing varies or that are noisy. The shift is a floor division (C++20).
// With |a|, |b|, |c| <= 2^30 the prediction stays within 2^34.
constexpr std::array<std::int64_t, 4> kAlpha4 = {0, 2, 3, 4};
constexpr std::array<std::int64_t, 4> kBeta4 = {0, 1, 2, 4};
constexpr int kModeCount = 1 << field::kMode;

// i = number of points before this one (1, 2 or more): the first predictions use what exists.
std::int64_t predict(int mode, std::size_t i, std::int64_t a, std::int64_t b, std::int64_t c) {
  if (i < 2) return a;
  const std::int64_t v = a - b;
  const std::int64_t w = i < 3 ? 0 : v - (b - c);
  return a + ((kAlpha4[static_cast<std::size_t>(mode >> 2)] * v +
               kBeta4[static_cast<std::size_t>(mode & 3)] * w) >> 2);
}

std::int64_t predicted(int mode, const std::array<std::int64_t, kV2vMaxControlPoints>& v,
                       std::size_t i) {
  return predict(mode, i, v[i - 1], i >= 2 ? v[i - 2] : 0, i >= 3 ? v[i - 3] : 0);
}

// Axis coupling: a residual of a boundary point lies mostly along the direction of travel d
// (the spacing of control points changes far more than the curve's direction does). The axis
// along which d is longer is coded first; the other one is then predicted as r1 * num / den
// (the same direction), which leaves mostly the residual across the curve. All integer, so
// encoder and decoder agree bit for bit on every platform.
struct Coupling {
  bool y_first = false;
  std::int64_t num = 0;
  std::int64_t den = 1;
};

Coupling coupling_of(bool on, std::int64_t dx, std::int64_t dy) {
  Coupling c;
  if (!on) return c;
  constexpr std::int64_t kLimit = std::int64_t{1} << 20;  // keeps r1 * num below 2^55
  while (dx > kLimit || dx < -kLimit || dy > kLimit || dy < -kLimit) dx /= 2, dy /= 2;
  if (dx == 0 && dy == 0) return c;
  c.y_first = (dy < 0 ? -dy : dy) > (dx < 0 ? -dx : dx);
  c.num = c.y_first ? dx : dy;
  c.den = c.y_first ? dy : dx;
  return c;
}

double quantised_abs_m(std::int64_t q, double step_m) {
  return static_cast<double>(q < 0 ? -q : q) * step_m;
}

// Step codes (8 bits, monotone, v2v_step_mm_of_code): the coarsening searches over codes, so
// the search is the same below 192 mm (1 mm per code) and above (2.8-8 % per code).
double step_of(std::int64_t code) { return v2v_step_of_code(static_cast<int>(code)); }
double step_mm_of(std::int64_t code) {
  return static_cast<double>(v2v_step_mm_of_code(static_cast<int>(code)));
}
// The finest code whose step is at least `mm` (255 when none is).
std::int64_t code_at_least_mm(double mm) {
  int lo = 1, hi = kV2vMaxStepCode;
  while (lo < hi) {
    const int mid = lo + (hi - lo) / 2;
    if (static_cast<double>(v2v_step_mm_of_code(mid)) >= mm)
      hi = mid;
    else
      lo = mid + 1;
  }
  return lo;
}

// Positions live on a hexagonal lattice of constant a (the step): point (i, j) is
// i * (a, 0) + j * (a/2, a*sqrt(3)/2). Its covering radius is a/sqrt(3), so for the same worst
// error it needs 2.6/2 = 1.3 times fewer points per area than a square grid (0.19 bit less per
// coordinate). Prediction and coupling are linear, so they work on (i, j) unchanged.
constexpr double kRowHeight = 0.86602540378443864676;  // sqrt(3)/2

Vec2 lattice_point(std::int64_t i, std::int64_t j, double step_m) {
  return {static_cast<double>(2 * i + j) * (0.5 * step_m),
          static_cast<double>(j) * (kRowHeight * step_m)};
}

bool lattice_point_in_range(std::int64_t i, std::int64_t j, double step_m) {
  const Vec2 p = lattice_point(i, j, step_m);
  return std::abs(p.x()) <= kV2vMaxLocalCoordinate_m && std::abs(p.y()) <= kV2vMaxLocalCoordinate_m;
}

// ---------------------------------------------------------------------------------------------
// Encoder

void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("encode_v2v: ") + what);
}

bool finite_local(double v) { return std::isfinite(v) && std::abs(v) <= kV2vMaxLocalCoordinate_m; }

void validate_map(const PfsMap& map) {
  require(map.control_points.size() <= kV2vMaxControlPoints, "more than 255 control points");
  require(map.primitives.size() <= kV2vMaxPrimitives, "more than 255 primitives");
  require(map.degree >= kV2vMinDegree && map.degree <= kV2vMaxDegree, "degree outside 1..7");
  require(map.attributes.size() == map.control_points.size(),
          "attributes must have one entry per control point");
  require(is_finite(map.map_pose_in_world), "non-finite map_pose_in_world");
  require(std::abs(map.map_pose_in_world.x_m) <= kMaxPoseAbs_m &&
              std::abs(map.map_pose_in_world.y_m) <= kMaxPoseAbs_m,
          "map_pose_in_world position beyond 2147 km");
  for (const double v : {map.map_pose_in_world.x_m, map.map_pose_in_world.y_m}) {
    const long long mm = std::llround(v / kV2vPoseUnit_m);
    require(mm >= std::numeric_limits<std::int32_t>::min() &&
                mm <= std::numeric_limits<std::int32_t>::max(),
            "map_pose_in_world position beyond 2147 km");
  }
  for (const Vec2& p : map.control_points)
    require(finite_local(p.x()) && finite_local(p.y()),
            "control point non-finite or beyond 100 km");
  for (const BoundaryAttribute a : map.attributes)
    require(a == BoundaryAttribute::kObstacle || a == BoundaryAttribute::kUnknown,
            "unknown boundary attribute value");
  for (const Primitive& p : map.primitives) {
    require(p.kind == Primitive::Kind::kCircle || p.kind == Primitive::Kind::kRectangle,
            "unknown primitive kind");
    require(finite_local(p.center_m.x()) && finite_local(p.center_m.y()),
            "primitive centre non-finite or beyond 100 km");
    if (p.kind == Primitive::Kind::kCircle) {
      require(finite_local(p.radius_m) && p.radius_m >= 0.0, "circle radius negative or non-finite");
    } else {
      require(finite_local(p.length_m) && p.length_m >= 0.0 && finite_local(p.width_m) &&
                  p.width_m >= 0.0,
              "rectangle size negative or non-finite");
      require(std::isfinite(p.yaw_rad), "rectangle yaw non-finite");
    }
  }
}

std::uint32_t angle_code(double yaw_rad, int bits) {
  const double levels = std::ldexp(1.0, bits);
  const double u = (Pose2::wrap_angle(yaw_rad) + M_PI) / kTwoPi * levels;  // [0, levels]
  const auto code = static_cast<std::uint64_t>(std::llround(u));
  return static_cast<std::uint32_t>(code & ((std::uint64_t{1} << bits) - 1u));
}

double angle_of_code(std::uint64_t code, int bits) {
  return static_cast<double>(code) * (kTwoPi / std::ldexp(1.0, bits)) - M_PI;
}

// Nearest lattice point: it lies in one of the two rows around p (the cell reaches only
// a/sqrt(3) < a*sqrt(3)/2 above and below its point), and within a row at the rounded i.
void quantise_point(const Vec2& p, double step_m, std::int64_t& i, std::int64_t& j) {
  const auto j0 = static_cast<std::int64_t>(std::floor(p.y() / (kRowHeight * step_m)));
  double best = std::numeric_limits<double>::infinity();
  for (std::int64_t jj = j0; jj <= j0 + 1; ++jj) {
    const std::int64_t ii = std::llround(p.x() / step_m - 0.5 * static_cast<double>(jj));
    const double d = (lattice_point(ii, jj, step_m) - p).squaredNorm();
    if (d < best) best = d, i = ii, j = jj;
  }
  require(lattice_point_in_range(i, j, step_m), "coordinate beyond 100 km after quantisation");
}

// Control points at their nearest lattice points (the map fits at the requested step: every
// point within step / sqrt(3)).
void quantise_points_nearest(const PfsMap& map, double step_m, Quantised& q) {
  q.n = map.control_points.size();
  for (std::size_t i = 0; i < q.n; ++i) {
    quantise_point(map.control_points[i], step_m, q.x[i], q.y[i]);
    q.attr[i] = static_cast<std::uint8_t>(map.attributes[i]);
  }
}

// The k nearest lattice points of p, nearest first (ties by lattice order, so encoder runs are
// deterministic). They lie within two rows of p's and two columns of its rounded position.
constexpr int kCand = kV2vSearchCandidates;
struct Candidates {
  int count = 0;
  std::array<std::int64_t, kCand> i{}, j{};
  std::array<Vec2, kCand> e{};  // lattice point - p
};

void nearest_candidates(const Vec2& p, double step_m, int k, Candidates& c) {
  const auto j0 = static_cast<std::int64_t>(std::floor(p.y() / (kRowHeight * step_m)));
  std::array<std::int64_t, 24> ii{}, jj{};
  std::array<double, 24> d2{};
  int m = 0;
  for (std::int64_t j = j0 - 1; j <= j0 + 2; ++j) {
    const std::int64_t i0 = std::llround(p.x() / step_m - 0.5 * static_cast<double>(j));
    for (std::int64_t i = i0 - 2; i <= i0 + 2; ++i) {
      if (!lattice_point_in_range(i, j, step_m)) continue;
      ii[static_cast<std::size_t>(m)] = i;
      jj[static_cast<std::size_t>(m)] = j;
      d2[static_cast<std::size_t>(m)] = (lattice_point(i, j, step_m) - p).squaredNorm();
      ++m;
    }
  }
  std::array<int, 24> order{};
  for (int t = 0; t < m; ++t) order[static_cast<std::size_t>(t)] = t;
  const int take = std::min(k, m);
  std::partial_sort(order.begin(), order.begin() + take, order.begin() + m, [&](int l, int r) {
    const double a = d2[static_cast<std::size_t>(l)], b = d2[static_cast<std::size_t>(r)];
    return a != b ? a < b : l < r;
  });
  c.count = take;
  for (int t = 0; t < take; ++t) {
    const auto o = static_cast<std::size_t>(order[static_cast<std::size_t>(t)]);
    c.i[static_cast<std::size_t>(t)] = ii[o];
    c.j[static_cast<std::size_t>(t)] = jj[o];
    c.e[static_cast<std::size_t>(t)] = lattice_point(ii[o], jj[o], step_m) - p;
  }
  require(take > 0, "coordinate beyond 100 km after quantisation");
}

// Largest |A t^2 + B t + C| over t in [0, 1]: the squared norm is a quartic whose extrema are
// the ends and the real roots of its cubic derivative; the roots are bracketed by the roots of
// the cubic's own derivative (a quadratic), then bisected. Exact to rounding.
double max_norm_quadratic(const Vec2& a, const Vec2& b, const Vec2& c) {
  const auto f = [&](double t) { return ((a * t + b) * t + c).squaredNorm(); };
  // g = f' / 2 = 2|A|^2 t^3 + 3 A.B t^2 + (|B|^2 + 2 A.C) t + B.C
  const double g3 = 2.0 * a.squaredNorm(), g2 = 3.0 * a.dot(b), g1 = b.squaredNorm() + 2.0 * a.dot(c),
               g0 = b.dot(c);
  const auto g = [&](double t) { return ((g3 * t + g2) * t + g1) * t + g0; };
  std::array<double, 4> knots{0.0, 1.0, 1.0, 1.0};
  int nk = 1;
  // g' = 3 g3 t^2 + 2 g2 t + g1
  const double qa = 3.0 * g3, qb = 2.0 * g2, qc = g1;
  if (qa != 0.0) {
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc > 0.0) {
      const double sq = std::sqrt(disc);
      for (const double r : {(-qb - sq) / (2.0 * qa), (-qb + sq) / (2.0 * qa)})
        if (r > 0.0 && r < 1.0) knots[static_cast<std::size_t>(nk++)] = r;
    }
  } else if (qb != 0.0) {
    const double r = -qc / qb;
    if (r > 0.0 && r < 1.0) knots[static_cast<std::size_t>(nk++)] = r;
  }
  std::sort(knots.begin(), knots.begin() + nk);
  knots[static_cast<std::size_t>(nk++)] = 1.0;
  double best = std::max(f(0.0), f(1.0));
  for (int s = 0; s + 1 < nk; ++s) {
    double lo = knots[static_cast<std::size_t>(s)], hi = knots[static_cast<std::size_t>(s + 1)];
    double glo = g(lo);
    if ((glo > 0.0) == (g(hi) > 0.0)) continue;  // monotone piece without a root
    for (int it = 0; it < 48; ++it) {  // 2^-48 of the parameter: far below rounding of the norm
      const double mid = 0.5 * (lo + hi);
      const double gm = g(mid);
      if ((gm > 0.0) == (glo > 0.0)) lo = mid, glo = gm;
      else hi = mid;
    }
    best = std::max(best, f(0.5 * (lo + hi)));
  }
  return std::sqrt(best);
}

// Largest deviation of a degree-2 uniform B-spline segment whose three control points are off
// by e0, e1, e2: the segment is the quadratic Bezier curve with points (e0+e1)/2, e1, (e1+e2)/2.
double segment_error(const Vec2& e0, const Vec2& e1, const Vec2& e2) {
  const Vec2 b0 = 0.5 * (e0 + e1), b2 = 0.5 * (e1 + e2);
  return max_norm_quadratic(b0 - 2.0 * e1 + b2, 2.0 * (e1 - b0), b0);
}

// Achieved errors of the quantised control points against the map's: the curve's (degree 2:
// exact per segment; otherwise the largest control-point error, an upper bound, since every
// curve point is a convex combination of control points) and the control points' own.
void curve_errors(const PfsMap& map, const Quantised& q, double step_m, double& curve_m,
                  double& point_m) {
  curve_m = point_m = 0.0;
  const std::size_t n = q.n;
  if (n == 0) return;
  std::array<Vec2, kV2vMaxControlPoints> e;
  for (std::size_t i = 0; i < n; ++i) {
    e[i] = lattice_point(q.x[i], q.y[i], step_m) - map.control_points[i];
    point_m = std::max(point_m, e[i].norm());
  }
  if (map.degree != 2) {
    curve_m = point_m;
    return;
  }
  // Cheap lower bound first (knots and mid-segment points), then the exact maximum only where
  // the segment's convex hull (its Bezier points (e0+e1)/2, e1, (e1+e2)/2) could exceed it.
  double worst2 = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2& e0 = e[k];
    const Vec2& e1 = e[(k + 1) % n];
    const Vec2& e2 = e[(k + 2) % n];
    worst2 = std::max({worst2, (0.5 * (e0 + e1)).squaredNorm(),
                       (0.125 * (e0 + e2) + 0.75 * e1).squaredNorm()});
  }
  curve_m = std::sqrt(worst2);
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2& e0 = e[k];
    const Vec2& e1 = e[(k + 1) % n];
    const Vec2& e2 = e[(k + 2) % n];
    const double hull2 = std::max({(0.5 * (e0 + e1)).squaredNorm(), e1.squaredNorm(),
                                   (0.5 * (e1 + e2)).squaredNorm()});
    if (hull2 > curve_m * curve_m) curve_m = std::max(curve_m, segment_error(e0, e1, e2));
  }
}

// Curve search (degree 2, closed): picks for every control point one of its kCand nearest
// lattice points so that the curve's largest deviation is as small as possible (ties: the
// smaller sum of squared deviations). Segment k blends P_k, P_k+1, P_k+2, so a Viterbi pass
// with state (choice of P_k-1, choice of P_k) is exact for an open chain; the closed curve is
// handled by fixing the first two choices (nearest points in the first pass) and a second pass
// rotated by n/2 that fixes two choices from the first and re-optimises the rest, the wrap
// included. The cost of a segment is sampled at t = 0, 1/4, 1/2, 3/4 (t = 1 is the next
// segment's 0); the reported error is computed exactly afterwards. Fixed-size scratch: no
// allocation.
struct SearchScratch {
  std::array<Candidates, kV2vMaxControlPoints> cand;
  std::array<std::array<std::uint8_t, kCand * kCand>, kV2vMaxControlPoints> back;
  std::array<std::uint8_t, kV2vMaxControlPoints> choice;
};

struct PathCost {
  double max2 = 0.0;  // largest sampled squared deviation
  double sum2 = 0.0;  // sum of sampled squared deviations
};
bool better(const PathCost& a, const PathCost& b) {
  return a.max2 != b.max2 ? a.max2 < b.max2 : a.sum2 < b.sum2;
}
PathCost add_segment(PathCost c, const Vec2& e0, const Vec2& e1, const Vec2& e2) {
  // Uniform quadratic B-spline weights at t = 0, 1/4, 1/2, 3/4.
  const Vec2 d0 = 0.5 * (e0 + e1);
  const Vec2 d1 = 0.28125 * e0 + 0.6875 * e1 + 0.03125 * e2;
  const Vec2 d2 = 0.125 * (e0 + e2) + 0.75 * e1;
  const Vec2 d3 = 0.03125 * e0 + 0.6875 * e1 + 0.28125 * e2;
  const double s0 = d0.squaredNorm(), s1 = d1.squaredNorm(), s2 = d2.squaredNorm(),
               s3 = d3.squaredNorm();
  c.max2 = std::max({c.max2, s0, s1, s2, s3});
  c.sum2 += s0 + s1 + s2 + s3;
  return c;
}

void search_pass(SearchScratch& w, std::size_t n, std::size_t rot) {
  constexpr int kStates = kCand * kCand;
  const auto at = [&](std::size_t k) -> const Candidates& { return w.cand[(rot + k) % n]; };
  const int a = w.choice[rot % n], b = w.choice[(rot + 1) % n];
  std::array<PathCost, kStates> cost{}, next{};
  std::array<bool, kStates> valid{}, next_valid{};
  valid[static_cast<std::size_t>(a * kCand + b)] = true;
  for (std::size_t k = 2; k < n; ++k) {
    const Candidates& c0 = at(k - 2);
    const Candidates& c1 = at(k - 1);
    const Candidates& c2 = at(k);
    next_valid.fill(false);
    for (int s = 0; s < kStates; ++s) {
      if (!valid[static_cast<std::size_t>(s)]) continue;
      const int p = s / kCand, r = s % kCand;
      for (int c = 0; c < c2.count; ++c) {
        const PathCost pc = add_segment(cost[static_cast<std::size_t>(s)], c0.e[static_cast<std::size_t>(p)],
                                        c1.e[static_cast<std::size_t>(r)], c2.e[static_cast<std::size_t>(c)]);
        const auto t = static_cast<std::size_t>(r * kCand + c);
        if (!next_valid[t] || better(pc, next[t])) {
          next[t] = pc;
          next_valid[t] = true;
          w.back[k][t] = static_cast<std::uint8_t>(p);
        }
      }
    }
    cost = next;
    valid = next_valid;
  }
  // Close the loop: segments (n-2, n-1, 0) and (n-1, 0, 1) with the fixed first two choices.
  int best_state = -1;
  PathCost best{};
  for (int s = 0; s < kStates; ++s) {
    if (!valid[static_cast<std::size_t>(s)]) continue;
    const int p = s / kCand, r = s % kCand;
    PathCost pc = add_segment(cost[static_cast<std::size_t>(s)], at(n - 2).e[static_cast<std::size_t>(p)],
                              at(n - 1).e[static_cast<std::size_t>(r)], at(0).e[static_cast<std::size_t>(a)]);
    pc = add_segment(pc, at(n - 1).e[static_cast<std::size_t>(r)], at(0).e[static_cast<std::size_t>(a)],
                     at(1).e[static_cast<std::size_t>(b)]);
    if (best_state < 0 || better(pc, best)) best = pc, best_state = s;
  }
  int p = best_state / kCand, r = best_state % kCand;
  for (std::size_t k = n - 1; k >= 2; --k) {
    w.choice[(rot + k) % n] = static_cast<std::uint8_t>(r);
    const int prev = w.back[k][static_cast<std::size_t>(p * kCand + r)];
    r = p;
    p = prev;
  }
}

void quantise_points_searched(const PfsMap& map, double step_m, Quantised& q, SearchScratch& w) {
  quantise_points_nearest(map, step_m, q);  // also validates the range of the nearest points
  const std::size_t n = q.n;
  if (map.degree != 2 || n < 4) return;  // degree 1: nearest is optimal; others: not searched
  for (std::size_t i = 0; i < n; ++i) {
    nearest_candidates(map.control_points[i], step_m, kCand, w.cand[i]);
    w.choice[i] = 0;
  }
  search_pass(w, n, 0);
  search_pass(w, n, n / 2);
  for (std::size_t i = 0; i < n; ++i) {
    q.x[i] = w.cand[i].i[w.choice[i]];
    q.y[i] = w.cand[i].j[w.choice[i]];
  }
}

// Primitives on their own lattice (step pstep) with `yaw_bits` of rectangle yaw: every
// primitive gets the combination of centre (its kCand nearest lattice points), sizes (floor or
// ceiling in steps) and yaw code (the two around it) with the smallest outline error: circles
// |dc| + |dr| (the distance between the two circles), rectangles the largest corner
// displacement. Returns the largest error.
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

// Rice parameters of the two code values of a control point: adaptive per value role, and the
// second one at least what the first one's size suggests (a corner shows in both values).
constexpr int kSecondFromFirst = 3;  // k2 >= bit_len(u1) - 3; tuned on the test maps
class PointCoder {
 public:
  PointCoder(int k0, int reset_code, int outlier_code)
      : k1_(k0, n_max_of(reset_code), outlier_cap_of(outlier_code), outlier_add_of(outlier_code)),
        k2_(k0, n_max_of(reset_code), outlier_cap_of(outlier_code), outlier_add_of(outlier_code)) {}
  int k_first() const { return k1_.k(); }
  int k_second(std::uint64_t u1) const {
    return std::min(v2v_detail::kMaxRiceK, std::max(k2_.k(), v2v_detail::bit_len(u1) - kSecondFromFirst));
  }
  void update(std::uint64_t u1, std::uint64_t u2) {
    k1_.update(u1);
    k2_.update(u2);
  }

 private:
  AdaptiveK k1_, k2_;
};

// The two code values of control point i >= 1 (first coded axis, then the other).
void residuals(const Quantised& q, int mode, bool couple, std::size_t i, std::uint64_t& u1,
               std::uint64_t& u2) {
  using v2v_detail::zigzag;
  const std::int64_t rx = q.x[i] - predicted(mode, q.x, i);
  const std::int64_t ry = q.y[i] - predicted(mode, q.y, i);
  const Coupling c = i >= 2 ? coupling_of(couple, q.x[i - 1] - q.x[i - 2], q.y[i - 1] - q.y[i - 2])
                            : Coupling{};
  const std::int64_t r1 = c.y_first ? ry : rx;
  const std::int64_t r2 = c.y_first ? rx : ry;
  u1 = zigzag(r1);
  u2 = zigzag(r2 - r1 * c.num / c.den);
}

template <class Sink>
void put_sized(Sink& s, std::uint64_t u) {
  const int len = v2v_detail::bit_len(u);
  s.put(static_cast<std::uint64_t>(len), field::kLength);
  s.put(u, len);
}

std::int64_t pose_mm(double v_m) { return std::llround(v_m / kV2vPoseUnit_m); }

constexpr std::int64_t kLatOffset = 900'000'000;    // 90 deg in 1e-7 deg
constexpr std::int64_t kLonOffset = 1'800'000'000;  // 180 deg
std::uint64_t lat_code(double deg) {
  return static_cast<std::uint64_t>(std::llround(deg / kV2vLatLonUnit_deg) + kLatOffset);
}
std::uint64_t lon_code(double deg) {
  return static_cast<std::uint64_t>(std::llround(deg / kV2vLatLonUnit_deg) + kLonOffset);
}

// Writes (or counts) the header fields after the format byte.
template <class Sink>
void put_header(Sink& s, std::uint32_t vehicle_id, StampNs stamp_ns, const Pose2& pose,
                const V2vSharedPose& shared, std::int64_t step_code) {
  using v2v_detail::zigzag;
  put_sized(s, vehicle_id);
  s.put(static_cast<std::uint64_t>(stamp_ns), field::kStamp);
  s.put(shared.valid ? 1u : 0u, field::kFlag);
  if (shared.valid) {
    s.put(lat_code(shared.latitude_deg), field::kLatitude);
    s.put(lon_code(shared.longitude_deg), field::kLongitude);
    s.put(angle_code(shared.heading_rad, field::kPoseYaw), field::kPoseYaw);
    s.put(static_cast<std::uint64_t>(v2v_position_class(shared.sigma_position_m)),
          field::kConfidence);
    s.put(static_cast<std::uint64_t>(v2v_heading_class(shared.sigma_heading_rad)),
          field::kConfidence);
  } else {
    put_sized(s, zigzag(pose_mm(pose.x_m)));
    put_sized(s, zigzag(pose_mm(pose.y_m)));
    s.put(angle_code(pose.yaw_rad, field::kPoseYaw), field::kPoseYaw);
  }
  s.put(static_cast<std::uint64_t>(step_code), field::kStepCode);
}

// Writes (or counts) the bit stream after the header: the one place that defines it.
template <class Sink>
void put_body(Sink& s, const Quantised& q, int degree, const Params& p) {
  using v2v_detail::put_rice;
  using v2v_detail::zigzag;
  s.put(static_cast<std::uint64_t>(degree), field::kDegree);
  s.put(q.n, field::kCount);
  s.put(q.m, field::kCount);
  // The achieved error travels with the sample, so a receiver knows what it can rely on (its
  // size does not depend on the value: counted before the value is known).
  if (q.n > 0 || q.m > 0) s.put(q.error_code, field::kError);
  if (q.n > 0) {
    s.put(static_cast<std::uint64_t>(p.mode), field::kMode);
    s.put(p.couple ? 1u : 0u, field::kFlag);
    s.put(static_cast<std::uint64_t>(p.k0), field::kParam);
    s.put(static_cast<std::uint64_t>(p.reset_code), field::kReset);
    s.put(static_cast<std::uint64_t>(p.outlier_code), field::kOutlier);
    s.put(static_cast<std::uint64_t>(p.k_first), field::kParam);
  }
  if (q.m > 0) {
    s.put(static_cast<std::uint64_t>(q.pstep_code), field::kStepCode);
    s.put(static_cast<std::uint64_t>(q.yaw_bits - kV2vMinYawBits), field::kYawBits);
    s.put(static_cast<std::uint64_t>(p.k_pos), field::kParam);
    s.put(static_cast<std::uint64_t>(p.k_size), field::kParam);
  }
  if (q.n > 0) {
    put_rice(s, zigzag(q.x[0]), p.k_first);
    put_rice(s, zigzag(q.y[0]), p.k_first);
    PointCoder coder(p.k0, p.reset_code, p.outlier_code);
    for (std::size_t i = 1; i < q.n; ++i) {
      std::uint64_t u1 = 0, u2 = 0;
      residuals(q, p.mode, p.couple, i, u1, u2);
      put_rice(s, u1, coder.k_first());
      put_rice(s, u2, coder.k_second(u1));
      coder.update(u1, u2);
    }
    // Attributes: raw bitmap, or runs (they come in long runs along the curve).
    s.put(p.attr_rle ? 1u : 0u, field::kFlag);
    if (!p.attr_rle) {
      for (std::size_t i = 0; i < q.n; ++i) s.put(q.attr[i], field::kFlag);
    } else {
      s.put(q.attr[0], field::kFlag);
      s.put(static_cast<std::uint64_t>(p.k_run), field::kRunK);
      std::size_t runs = 1;
      for (std::size_t i = 1; i < q.n; ++i) runs += q.attr[i] != q.attr[i - 1] ? 1 : 0;
      put_rice(s, runs - 1, field::kRunCountRiceK);
      std::size_t len = 1;
      for (std::size_t i = 1; i < q.n; ++i) {  // all runs but the last (implied by n)
        if (q.attr[i] != q.attr[i - 1]) {
          put_rice(s, len - 1, p.k_run);
          len = 1;
        } else {
          ++len;
        }
      }
    }
  }
  for (std::size_t j = 0; j < q.m; ++j) {
    s.put(q.kind[j], field::kFlag);
    put_rice(s, zigzag(q.cx[j]), p.k_pos);
    put_rice(s, zigzag(q.cy[j]), p.k_pos);
    put_rice(s, static_cast<std::uint64_t>(q.s1[j]), p.k_size);
    if (q.kind[j] == 1) {
      put_rice(s, static_cast<std::uint64_t>(q.s2[j]), p.k_size);
      s.put(q.yaw[j], q.yaw_bits);
    }
  }
}

// Parameter search by exact bit cost. Each part is independent, so each is minimised alone.
// quick = a smaller search (the best predictor by the proxy only), for the coarsening trials:
// its size is never below the full search's, so a step that fits quickly also fits in full.
Params choose_params(const Quantised& q, bool quick) {
  using v2v_detail::rice_bits;
  using v2v_detail::zigzag;
  Params best;
  // Absolute positions (first control point, primitive centres) and sizes: one fixed k each.
  std::size_t best_pos = std::numeric_limits<std::size_t>::max();
  std::size_t best_size = best_pos, best_first = best_pos;
  for (int k = 0; k <= kMaxParamK; ++k) {
    std::size_t pos = 0, size = 0;
    if (q.n > 0) {
      const std::size_t first = rice_bits(zigzag(q.x[0]), k) + rice_bits(zigzag(q.y[0]), k);
      if (first < best_first) best_first = first, best.k_first = k;
    }
    for (std::size_t j = 0; j < q.m; ++j) {
      pos += rice_bits(zigzag(q.cx[j]), k) + rice_bits(zigzag(q.cy[j]), k);
      size += rice_bits(static_cast<std::uint64_t>(q.s1[j]), k);
      if (q.kind[j] == 1) size += rice_bits(static_cast<std::uint64_t>(q.s2[j]), k);
    }
    if (pos < best_pos) best_pos = pos, best.k_pos = k;
    if (size < best_size) best_size = size, best.k_size = k;
  }
  if (q.n == 0) return best;

  // Control points: predictor x coupling, ranked by a cheap proxy (sum of bit lengths, about
  // what an ideally adapted Rice code spends); the best few then get the exact search over
  // initial k x adaptation speed. Keeps the encoder near 50 us without losing a byte on average.
  constexpr int kCombos = 2 * kModeCount;
  constexpr int kMaxFinalists = 3;
  const int finalists = quick ? 1 : kMaxFinalists;
  std::array<std::size_t, kCombos> proxy{};
  for (int combo = 0; combo < kCombos; ++combo) {
    std::size_t sum = 0;
    for (std::size_t i = 1; i < q.n; ++i) {
      std::uint64_t u1 = 0, u2 = 0;
      residuals(q, combo / 2, (combo & 1) != 0, i, u1, u2);
      sum += static_cast<std::size_t>(v2v_detail::bit_len(u1) + v2v_detail::bit_len(u2));
    }
    proxy[static_cast<std::size_t>(combo)] = sum;
  }
  std::array<int, kCombos> order{};
  for (int c = 0; c < kCombos; ++c) order[static_cast<std::size_t>(c)] = c;
  std::partial_sort(order.begin(), order.begin() + kMaxFinalists, order.end(), [&](int l, int r) {
    const auto pl = proxy[static_cast<std::size_t>(l)], pr = proxy[static_cast<std::size_t>(r)];
    return pl != pr ? pl < pr : l < r;
  });

  std::array<std::uint64_t, kV2vMaxControlPoints> ux{}, uy{};
  std::size_t best_cp = std::numeric_limits<std::size_t>::max();
  for (int f = 0; f < finalists; ++f) {
    const int combo = order[static_cast<std::size_t>(f)];
    const int mode = combo / 2;
    const bool couple = (combo & 1) != 0;
    std::uint64_t head_sum = 0;
    std::size_t head_count = 0;
    for (std::size_t i = 1; i < q.n; ++i) {
      residuals(q, mode, couple, i, ux[i], uy[i]);
      if (i <= 8) head_sum += ux[i] + uy[i], head_count += 2;
    }
    const int k_est = head_count > 0 ? v2v_detail::bit_len(head_sum / head_count) : 0;
    for (int k0 = std::max(0, k_est - 2); k0 <= std::min(kMaxParamK, k_est + 1); ++k0) {
      for (int adapt = 0; adapt < 8; ++adapt) {
        const int reset = adapt >> 1;
        const int outlier = adapt & 1;
        PointCoder coder(k0, reset, outlier);
        std::size_t bits = 0;
        for (std::size_t i = 1; i < q.n && bits < best_cp; ++i) {
          bits += rice_bits(ux[i], coder.k_first()) + rice_bits(uy[i], coder.k_second(ux[i]));
          coder.update(ux[i], uy[i]);
        }
        if (bits < best_cp) {
          best_cp = bits;
          best.mode = mode;
          best.couple = couple;
          best.k0 = k0;
          best.reset_code = reset;
          best.outlier_code = outlier;
        }
      }
    }
  }

  // Attributes: runs with the best k, or the raw bitmap when that is smaller.
  std::size_t runs = 1;
  for (std::size_t i = 1; i < q.n; ++i) runs += q.attr[i] != q.attr[i - 1] ? 1 : 0;
  std::size_t best_rle = std::numeric_limits<std::size_t>::max();
  for (int k = 0; k < 8; ++k) {
    std::size_t bits = 1 + 3 + rice_bits(runs - 1, 1), len = 1;
    for (std::size_t i = 1; i < q.n; ++i) {
      if (q.attr[i] != q.attr[i - 1]) {
        bits += rice_bits(len - 1, k);
        len = 1;
      } else {
        ++len;
      }
    }
    if (bits < best_rle) best_rle = bits, best.k_run = k;
  }
  best.attr_rle = best_rle < q.n;
  return best;
}

// Primitives' precision: the yaw bits that keep every rectangle's corners within a quarter of
// the target from the yaw's rounding alone, then the coarsest step (scanning down from twice
// the target) at which the searched primitives are within the target. A circle at step p is
// within 1.08 p and a rectangle within 0.93 p + the yaw part, so the scan ends by p = 0.75 x
// target for every input; only a rectangle longer than ~50 km could miss it, and then the
// finest step is kept and the report says so. Fixed values from the options are used as given.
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

std::size_t encode_impl(const PfsMap& map, std::uint32_t vehicle_id, const V2vSharedPose& shared,
                        const V2vEncodeOptions& options, std::vector<std::uint8_t>& out,
                        V2vEncodeReport* report) {
  require(!shared.valid || (std::isfinite(shared.latitude_deg) &&
                            std::abs(shared.latitude_deg) <= 90.0 &&
                            std::isfinite(shared.longitude_deg) &&
                            std::abs(shared.longitude_deg) <= 180.0 &&
                            std::isfinite(shared.heading_rad)),
          "shared pose: latitude outside [-90, 90], longitude outside [-180, 180] or heading "
          "not finite");
  require(std::isfinite(options.position_step_m) && options.position_step_m >= kV2vMinStep_m &&
              options.position_step_m <= kV2vMaxStep_m,
          "position_step_m outside [0.001, 3.936] m");
  require(std::isfinite(options.max_position_step_m) &&
              options.max_position_step_m >= options.position_step_m &&
              options.max_position_step_m <= kV2vMaxStep_m,
          "max_position_step_m outside [position_step_m, 3.936] m");
  require(std::isfinite(options.max_error_m) && options.max_error_m > 0.0 &&
              options.max_error_m <= 0.1,
          "max_error_m outside (0, 0.1] m");
  require(options.primitive_step_m == 0.0 ||
              (std::isfinite(options.primitive_step_m) && options.primitive_step_m >= kV2vMinStep_m &&
               options.primitive_step_m <= kV2vMaxStep_m),
          "primitive_step_m neither 0 nor within [0.001, 3.936] m");
  require(options.yaw_bits == 0 ||
              (options.yaw_bits >= kV2vMinYawBits && options.yaw_bits <= kV2vMaxYawBits),
          "yaw_bits neither 0 nor within [8, 23]");
  validate_map(map);

  const std::int64_t first_code = v2v_step_code_of(options.position_step_m);
  const std::int64_t last_code =
      options.allow_coarsening
          ? std::max(first_code, static_cast<std::int64_t>(v2v_step_code_of(options.max_position_step_m)))
          : first_code;

  Quantised q;
  // Primitives do not depend on the control points' step: chosen once.
  double primitive_error_m = choose_primitive_precision(map, options, q);
  const int auto_yaw_bits = q.yaw_bits;
  // Last resort for maps that do not fit even at max_position_step_m with the primitives at
  // their own fine step (street networks of 300 m): the primitives share the control points'
  // step, as in version 2.
  bool coupled = false;
  SearchScratch scratch;
  Params params;
  std::size_t measured_total = 0;  // the sample size q and params currently give
  bool searched = false;
  const auto size_at = [&](std::int64_t c, bool quick, bool search) {
    const double step_m = step_of(c);
    if (coupled && q.m > 0 && q.pstep_code != c) {
      q.pstep_code = c;
      primitive_error_m = quantise_primitives(map, step_m, q.yaw_bits, q);
    }
    if (search)
      quantise_points_searched(map, step_m, q, scratch);
    else
      quantise_points_nearest(map, step_m, q);
    searched = search;
    params = choose_params(q, quick);
    BitCounter counter;
    put_header(counter, vehicle_id, map.stamp_ns, map.map_pose_in_world, shared, c);
    put_body(counter, q, map.degree, params);
    measured_total = kV2vFixedBytes + (counter.bits() + 7) / 8 + kV2vCrcBytes;
    return measured_total;
  };
  const auto too_large = [&](std::size_t needed, std::int64_t c) {
    return std::length_error(
        "encode_v2v: map needs " + std::to_string(needed) + " bytes at step " +
        std::to_string(step_of(c)) + " m, more than max_bytes " +
        std::to_string(options.max_bytes) +
        (options.allow_coarsening ? " even at max_position_step_m" : " (coarsening disabled)"));
  };

  using Search = V2vEncodeOptions::CurveSearch;
  const bool search_always = options.curve_search == Search::kAlways;
  const bool search_coarsened = options.curve_search != Search::kNever;
  std::int64_t code = first_code;
  std::size_t total = size_at(code, false, search_always);
  // Coarsening (the map does not fit at first_code; total = its size there).
  const auto coarsen = [&]() {
    // Coarsening: the finest step code that fits, found with nearest-point rounding (cheap).
    // Every coded coordinate and size (about 2n of them) gets log2(ratio) bits cheaper when the
    // step grows by `ratio`, so the excess predicts the step; measuring there (and again from
    // there while it does not fit) brackets the answer, and a bisection over the (monotone)
    // codes inside the bracket finds it. About 4 trial encodings instead of 8-10 for a plain
    // bisection.
    const double values = static_cast<double>(2 * q.n + 1);
    std::int64_t lo = first_code;  // does not fit
    std::size_t lo_total = size_at(first_code, true, false);
    if (lo_total <= options.max_bytes) return false;  // no coarsening needed after all
    std::int64_t hi = 0;  // fits (0: none found yet)
    while (hi == 0) {
      const double excess_bits = 8.0 * static_cast<double>(lo_total - options.max_bytes);
      const double ratio = std::exp2(excess_bits / values);
      const std::int64_t guess = code_at_least_mm(std::ceil(step_mm_of(lo) * ratio));
      const std::int64_t c = std::clamp(guess, lo + 1, last_code);
      const std::size_t t = size_at(c, true, false);
      if (t <= options.max_bytes || (c >= last_code && size_at(c, false, false) <= options.max_bytes)) {
        hi = c;  // (at the last step the full parameter search may still make it fit)
      } else if (c >= last_code && (coupled || q.m == 0 || q.pstep_code >= last_code)) {
        throw too_large(measured_total, last_code);
      } else if (c >= last_code) {
        coupled = true;  // and measure again from the requested step
        q.yaw_bits = options.yaw_bits > 0 ? auto_yaw_bits : 10;
        lo = first_code;
        lo_total = size_at(lo, true, false);
        if (lo_total <= options.max_bytes) hi = lo;
      } else {
        lo = c;
        lo_total = t;
      }
    }
    while (hi - lo > 1) {
      const std::int64_t mid = lo + (hi - lo) / 2;
      if (size_at(mid, true, false) <= options.max_bytes)
        hi = mid;
      else
        lo = mid;
    }
    // At that step the control points are chosen by the curve search. Its points are not the
    // nearest ones, so the sample may grow by a few bits: then the next two codes and two about
    // 2.5 % coarser each are tried, and if none fits (rare) the nearest points at `hi`, known to fit.
    code = hi;
    bool done = false;
    const std::int64_t c1 = std::max(hi + 3, code_at_least_mm(step_mm_of(hi + 2) * 1.025));  // ~a byte
    const std::int64_t c2 = std::max(c1 + 1, code_at_least_mm(step_mm_of(c1) * 1.025));
    const std::array<std::int64_t, 5> tries = {hi, hi + 1, hi + 2, c1, c2};
    for (std::size_t t = 0; t < tries.size() && !done; ++t) {
      const std::int64_t c = tries[t];
      if (c > last_code || (t > 0 && c == tries[t - 1])) continue;
      if (size_at(c, false, search_coarsened) <= options.max_bytes) code = c, done = true;
    }
    if (!done) size_at(hi, false, false);  // <= the quick size there: fits
    total = measured_total;
    return true;
  };
  if (total > options.max_bytes) {
    if (last_code <= first_code) throw too_large(total, first_code);
    if (!coarsen()) throw std::logic_error("encode_v2v: quick size below the full one");
    // Balance: when even the searched curve misses the target, primitives held to the target
    // only take bytes from the curve. They are then held to the curve's error instead, and the
    // bytes they free make the curve's step finer: the map's worst error gets smaller.
    double curve_m = 0.0, point_m = 0.0;
    curve_errors(map, q, step_of(code), curve_m, point_m);
    if (!coupled && q.m > 0 && options.primitive_step_m == 0.0 && curve_m > options.max_error_m) {
      V2vEncodeOptions balanced = options;
      balanced.max_error_m = curve_m;
      primitive_error_m = choose_primitive_precision(map, balanced, q);
      if (!coarsen()) {  // it would fit at the requested step: keep the primitives at the target
        primitive_error_m = choose_primitive_precision(map, options, q);
        coarsen();
      }
    }
  }

  const double step_m = step_of(code);
  double curve_m = 0.0, point_m = 0.0;
  curve_errors(map, q, step_m, curve_m, point_m);
  const double worst_m = std::max(curve_m, primitive_error_m);
  q.error_code = static_cast<std::uint32_t>(
      std::min(255.0, std::ceil(worst_m / kV2vErrorUnit_m - 1e-9)));
  out.assign(total, 0);  // within capacity once warmed up: no allocation
  std::uint8_t* b = out.data();
  b[0] = kV2vFormatByte;
  BitWriter writer(std::span<std::uint8_t>(b + kV2vFixedBytes, total - kV2vFixedBytes - kV2vCrcBytes));
  put_header(writer, vehicle_id, map.stamp_ns, map.map_pose_in_world, shared, code);
  put_body(writer, q, map.degree, params);
  const std::uint16_t crc =
      v2v_detail::crc16(std::span<const std::uint8_t>(b, total - kV2vCrcBytes));
  b[total - 2] = static_cast<std::uint8_t>(crc >> 8);
  b[total - 1] = static_cast<std::uint8_t>(crc & 0xFFu);

  if (report != nullptr) {
    report->bytes = total;
    report->position_step_m = step_m;
    report->max_position_error_m = v2v_max_position_error_m(step_m);
    report->coarsened = code != first_code;
    report->curve_searched = searched;
    report->prediction_mode = params.mode;
    report->max_curve_error_m = curve_m;
    report->max_control_point_error_m = point_m;
    report->max_primitive_error_m = primitive_error_m;
    report->primitive_step_m = step_of(q.pstep_code);
    report->yaw_bits = q.yaw_bits;
    report->error_within_target = report->max_curve_error_m <= options.max_error_m &&
                                  report->max_primitive_error_m <= options.max_error_m;
  }
  return total;
}

// ---------------------------------------------------------------------------------------------
// Decoder

V2vDecodeResult fail(V2vDecodeError e, std::string_view message) { return {e, message}; }

// Static texts, so that a result's message needs no storage.
constexpr std::string_view kOtherVersion[16] = {
    "format version 0; this decoder reads version 5", "format version 1; this decoder reads version 5",
    "format version 2; this decoder reads version 5", "format version 3; this decoder reads version 5",
    "format version 4 (odometry-frame pose only); this decoder reads version 5",
    "format version 5", "format version 6; this decoder reads version 5",
    "format version 7; this decoder reads version 5", "format version 8; this decoder reads version 5",
    "format version 9; this decoder reads version 5", "format version 10; this decoder reads version 5",
    "format version 11; this decoder reads version 5", "format version 12; this decoder reads version 5",
    "format version 13; this decoder reads version 5", "format version 14; this decoder reads version 5",
    "format version 15; this decoder reads version 5"};
static_assert(kV2vVersion == 5, "update kOtherVersion");

void clear_map(PfsMap& m) {
  m.stamp_ns = 0;
  m.map_pose_in_world = Pose2{};
  m.degree = 2;
  m.control_points.clear();
  m.attributes.clear();
  m.primitives.clear();
}

// A failed read is truncation when the reader ran out of bits, otherwise a malformed code word.
V2vDecodeResult read_failure(const BitReader& r, std::string_view what) {
  return r.failed() ? fail(V2vDecodeError::kTruncated, what)
                    : fail(V2vDecodeError::kInvalidField, what);
}

// A put_sized value of at most max_bits bits.
bool get_sized(BitReader& r, int max_bits, std::uint64_t& u) {
  std::uint64_t len = 0;
  if (!r.get(field::kLength, len)) return false;
  if (len > static_cast<std::uint64_t>(max_bits)) return false;
  return r.get(static_cast<int>(len), u);
}

V2vDecodeResult decode_shared_pose(BitReader& r, V2vSharedPose& p) {
  std::uint64_t lat = 0, lon = 0, heading = 0, pos_class = 0, heading_class = 0;
  if (!r.get(field::kLatitude, lat) || !r.get(field::kLongitude, lon) ||
      !r.get(field::kPoseYaw, heading) || !r.get(field::kConfidence, pos_class) ||
      !r.get(field::kConfidence, heading_class))
    return fail(V2vDecodeError::kTruncated, "bit stream ends in the shared-frame pose");
  if (lat > static_cast<std::uint64_t>(2 * kLatOffset))
    return fail(V2vDecodeError::kOutOfRange, "latitude beyond 90 degrees");
  if (lon > static_cast<std::uint64_t>(2 * kLonOffset))
    return fail(V2vDecodeError::kOutOfRange, "longitude beyond 180 degrees");
  p.valid = true;
  p.latitude_deg =
      static_cast<double>(static_cast<std::int64_t>(lat) - kLatOffset) * kV2vLatLonUnit_deg;
  p.longitude_deg =
      static_cast<double>(static_cast<std::int64_t>(lon) - kLonOffset) * kV2vLatLonUnit_deg;
  p.heading_rad = angle_of_code(heading, field::kPoseYaw);
  p.sigma_position_m = v2v_position_of_class(static_cast<int>(pos_class));
  p.sigma_heading_rad = v2v_heading_of_class(static_cast<int>(heading_class));
  return {};
}

V2vDecodeResult decode_header(BitReader& r, V2vHeader& h) {
  using v2v_detail::unzigzag;
  std::uint64_t id = 0, stamp = 0, x = 0, y = 0, yaw = 0, step = 0;
  if (!get_sized(r, kMaxIdBits, id)) return read_failure(r, "vehicle id");
  if (!r.get(field::kStamp, stamp))
    return fail(V2vDecodeError::kTruncated, "bit stream ends in the stamp");
  unsigned shared = 0;
  if (!r.get_bit(shared)) return fail(V2vDecodeError::kTruncated, "bit stream ends in the header");
  if (shared != 0) {
    if (const V2vDecodeResult p = decode_shared_pose(r, h.shared); !p.ok()) return p;
  } else {
    if (!get_sized(r, kMaxPoseBits, x) || !get_sized(r, kMaxPoseBits, y))
      return read_failure(r, "reference pose position");
    if (!r.get(field::kPoseYaw, yaw))
      return fail(V2vDecodeError::kTruncated, "bit stream ends in the header");
    const std::int64_t x_mm = unzigzag(x), y_mm = unzigzag(y);
    constexpr std::int64_t kMin = std::numeric_limits<std::int32_t>::min();
    constexpr std::int64_t kMax = std::numeric_limits<std::int32_t>::max();
    if (x_mm < kMin || x_mm > kMax || y_mm < kMin || y_mm > kMax)
      return fail(V2vDecodeError::kOutOfRange, "reference pose beyond 2147 km");
    h.reference_pose_in_world.x_m = static_cast<double>(x_mm) * kV2vPoseUnit_m;
    h.reference_pose_in_world.y_m = static_cast<double>(y_mm) * kV2vPoseUnit_m;
    h.reference_pose_in_world.yaw_rad = angle_of_code(yaw, field::kPoseYaw);
  }
  if (!r.get(field::kStepCode, step))
    return fail(V2vDecodeError::kTruncated, "bit stream ends in the header");
  if (step == 0) return fail(V2vDecodeError::kInvalidField, "position step 0");
  h.vehicle_id = static_cast<std::uint32_t>(id);
  h.stamp_ns = static_cast<StampNs>(stamp);
  h.position_step_m = step_of(static_cast<std::int64_t>(step));
  return {};
}

V2vDecodeResult decode_body(BitReader& r, V2vHeader& h, PfsMap& out) {
  const double step_m = h.position_step_m;
  using v2v_detail::get_rice;
  using v2v_detail::unzigzag;
  std::uint64_t degree = 0, n64 = 0, m64 = 0;
  if (!r.get(field::kDegree, degree) || !r.get(field::kCount, n64) || !r.get(field::kCount, m64))
    return fail(V2vDecodeError::kTruncated, "bit stream ends in the counts");
  std::uint64_t error_code = 0;
  if ((n64 > 0 || m64 > 0) && !r.get(field::kError, error_code))
    return fail(V2vDecodeError::kTruncated, "bit stream ends in the error field");
  h.max_error_m = static_cast<double>(error_code) * kV2vErrorUnit_m;
  if (degree < static_cast<std::uint64_t>(kV2vMinDegree))
    return fail(V2vDecodeError::kInvalidField, "degree 0");
  const auto n = static_cast<std::size_t>(n64);
  const auto m = static_cast<std::size_t>(m64);
  std::uint64_t mode = 0, couple = 0, k0 = 0, reset = 0, outlier = 0, k_first = 0, k_pos = 0,
                k_size = 0, pstep = 0, yaw_field = 0;
  if (n > 0 && (!r.get(field::kMode, mode) || !r.get(field::kFlag, couple) ||
                !r.get(field::kParam, k0) || !r.get(field::kReset, reset) ||
                !r.get(field::kOutlier, outlier) || !r.get(field::kParam, k_first)))
    return fail(V2vDecodeError::kTruncated, "bit stream ends in the predictor parameters");
  if (m > 0 && (!r.get(field::kStepCode, pstep) || !r.get(field::kYawBits, yaw_field) ||
                !r.get(field::kParam, k_pos) || !r.get(field::kParam, k_size)))
    return fail(V2vDecodeError::kTruncated, "bit stream ends in the primitive parameters");
  if (m > 0 && pstep == 0) return fail(V2vDecodeError::kInvalidField, "primitive step 0");
  const double pstep_m = step_of(static_cast<std::int64_t>(pstep));
  const int yaw_bits = static_cast<int>(yaw_field) + kV2vMinYawBits;
  h.primitive_step_m = pstep_m;
  h.yaw_bits = m > 0 ? yaw_bits : 0;

  out.degree = static_cast<int>(degree);
  out.control_points.resize(n);
  out.attributes.resize(n);
  out.primitives.resize(m);

  // Keeps every integer within 2^30 steps, so predictions (below 2^33) and residuals never
  // overflow, and every coordinate within the range an encoder accepts.
  const auto in_range = [](std::int64_t v) { return v >= -kMaxAbsSteps && v <= kMaxAbsSteps; };
  const auto size_in_range = [pstep_m](std::int64_t v) {
    return v <= kMaxAbsSteps && quantised_abs_m(v, pstep_m) <= kV2vMaxLocalCoordinate_m;
  };
  const auto get_signed = [&](int k, std::int64_t& v) {
    std::uint64_t u = 0;
    if (!get_rice(r, k, u)) return false;
    v = unzigzag(u);
    return true;
  };

  if (n > 0) {
    std::int64_t x0 = 0, y0 = 0;
    if (!get_signed(static_cast<int>(k_first), x0) || !get_signed(static_cast<int>(k_first), y0))
      return read_failure(r, "first control point");
    if (!in_range(x0) || !in_range(y0) || !lattice_point_in_range(x0, y0, step_m))
      return fail(V2vDecodeError::kOutOfRange, "first control point beyond 100 km");
    std::int64_t ax = x0, ay = y0, bx = 0, by = 0, cx = 0, cy = 0;  // P[i-1], P[i-2], P[i-3]
    out.control_points[0] = lattice_point(x0, y0, step_m);
    PointCoder coder(static_cast<int>(k0), static_cast<int>(reset), static_cast<int>(outlier));
    for (std::size_t i = 1; i < n; ++i) {
      const std::int64_t px = predict(static_cast<int>(mode), i, ax, bx, cx);
      const std::int64_t py = predict(static_cast<int>(mode), i, ay, by, cy);
      const Coupling c = i >= 2 ? coupling_of(couple != 0, ax - bx, ay - by) : Coupling{};
      std::uint64_t u1 = 0, u2 = 0;
      if (!get_rice(r, coder.k_first(), u1)) return read_failure(r, "control point residual");
      const std::int64_t r1 = unzigzag(u1);  // |r1| < 2^61: no overflow with |prediction| < 2^33
      const std::int64_t first = (c.y_first ? py : px) + r1;
      if (!in_range(first)) return fail(V2vDecodeError::kOutOfRange, "control point beyond 100 km");
      // In range, so |r1| < 2^34 and r1 * num stays below 2^55.
      if (!get_rice(r, coder.k_second(u1), u2)) return read_failure(r, "control point residual");
      coder.update(u1, u2);
      const std::int64_t second = (c.y_first ? px : py) + unzigzag(u2) + r1 * c.num / c.den;
      if (!in_range(second)) return fail(V2vDecodeError::kOutOfRange, "control point beyond 100 km");
      const std::int64_t x = c.y_first ? second : first;
      const std::int64_t y = c.y_first ? first : second;
      if (!lattice_point_in_range(x, y, step_m))
        return fail(V2vDecodeError::kOutOfRange, "control point beyond 100 km");
      cx = bx, cy = by, bx = ax, by = ay, ax = x, ay = y;
      out.control_points[i] = lattice_point(x, y, step_m);
    }

    unsigned rle = 0;
    if (!r.get_bit(rle)) return fail(V2vDecodeError::kTruncated, "bit stream ends in attributes");
    if (rle == 0) {
      for (std::size_t i = 0; i < n; ++i) {
        unsigned bit = 0;
        if (!r.get_bit(bit)) return fail(V2vDecodeError::kTruncated, "bit stream ends in attributes");
        out.attributes[i] = static_cast<BoundaryAttribute>(bit);
      }
    } else {
      unsigned value = 0;
      std::uint64_t k_run = 0, extra_runs = 0;
      if (!r.get_bit(value) || !r.get(field::kRunK, k_run))
        return fail(V2vDecodeError::kTruncated, "bit stream ends in attributes");
      if (!get_rice(r, field::kRunCountRiceK, extra_runs))
        return read_failure(r, "attribute run count");
      if (extra_runs >= n) return fail(V2vDecodeError::kInvalidField, "more attribute runs than points");
      std::size_t pos = 0;
      for (std::uint64_t j = 0; j < extra_runs; ++j) {
        std::uint64_t len_minus_1 = 0;
        if (!get_rice(r, static_cast<int>(k_run), len_minus_1))
          return read_failure(r, "attribute run length");
        // The last run must keep at least one point: pos + len <= n - 1.
        if (len_minus_1 >= n - 1 - pos)
          return fail(V2vDecodeError::kInvalidField, "attribute runs longer than the curve");
        const std::size_t end = pos + static_cast<std::size_t>(len_minus_1) + 1;
        for (; pos < end; ++pos) out.attributes[pos] = static_cast<BoundaryAttribute>(value);
        value ^= 1u;
      }
      for (; pos < n; ++pos) out.attributes[pos] = static_cast<BoundaryAttribute>(value);
    }
  }

  for (std::size_t j = 0; j < m; ++j) {
    unsigned rect = 0;
    std::int64_t cx = 0, cy = 0;
    std::uint64_t s1 = 0, s2 = 0, yaw = 0;
    if (!r.get_bit(rect)) return fail(V2vDecodeError::kTruncated, "bit stream ends in a primitive");
    if (!get_signed(static_cast<int>(k_pos), cx) || !get_signed(static_cast<int>(k_pos), cy))
      return read_failure(r, "primitive centre");
    if (!get_rice(r, static_cast<int>(k_size), s1)) return read_failure(r, "primitive size");
    if (rect != 0) {
      if (!get_rice(r, static_cast<int>(k_size), s2)) return read_failure(r, "primitive size");
      if (!r.get(yaw_bits, yaw)) return fail(V2vDecodeError::kTruncated, "bit stream ends in a yaw");
    }
    const auto is1 = static_cast<std::int64_t>(s1);  // s1, s2 < 2^48
    const auto is2 = static_cast<std::int64_t>(s2);
    if (!in_range(cx) || !in_range(cy) || !lattice_point_in_range(cx, cy, pstep_m) ||
        !size_in_range(is1) || !size_in_range(is2))
      return fail(V2vDecodeError::kOutOfRange, "primitive beyond 100 km");
    const Vec2 c = lattice_point(cx, cy, pstep_m);
    out.primitives[j] =
        rect != 0 ? Primitive::rectangle(c, static_cast<double>(is1) * pstep_m,
                                         static_cast<double>(is2) * pstep_m,
                                         angle_of_code(yaw, yaw_bits))
                  : Primitive::circle(c, static_cast<double>(is1) * pstep_m);
  }

  // The encoder pads with fewer than 8 zero bits; anything else is not a sample it wrote.
  const std::size_t rest = r.remaining();
  std::uint64_t padding = 0;
  if (rest >= 8) return fail(V2vDecodeError::kTrailingData, "bytes after the last field");
  if (!r.get(static_cast<int>(rest), padding) || padding != 0)
    return fail(V2vDecodeError::kTrailingData, "non-zero padding bits");
  return {};
}

}  // namespace

int v2v_step_code_of(double step_m) {
  if (!std::isfinite(step_m)) return 1;
  const double mm = step_m / kV2vStepUnit_m;
  const auto c = static_cast<int>(code_at_least_mm(mm));
  if (c > 1 && mm - static_cast<double>(v2v_step_mm_of_code(c - 1)) <=
                   static_cast<double>(v2v_step_mm_of_code(c)) - mm)
    return c - 1;
  return c;
}

std::string_view to_string(V2vDecodeError e) {
  switch (e) {
    case V2vDecodeError::kOk:
      return "ok";
    case V2vDecodeError::kTooShort:
      return "too_short";
    case V2vDecodeError::kBadMagic:
      return "bad_magic";
    case V2vDecodeError::kUnsupportedVersion:
      return "unsupported_version";
    case V2vDecodeError::kCrcMismatch:
      return "crc_mismatch";
    case V2vDecodeError::kTruncated:
      return "truncated";
    case V2vDecodeError::kInvalidField:
      return "invalid_field";
    case V2vDecodeError::kOutOfRange:
      return "out_of_range";
    case V2vDecodeError::kTrailingData:
      return "trailing_data";
  }
  return "unknown";
}

std::size_t encode_v2v(const PfsMap& map, std::uint32_t vehicle_id, const V2vSharedPose& shared,
                       const V2vEncodeOptions& options, std::vector<std::uint8_t>& out,
                       V2vEncodeReport* report) {
  try {
    return encode_impl(map, vehicle_id, shared, options, out, report);
  } catch (...) {
    out.clear();
    throw;
  }
}

std::size_t encode_v2v(const PfsMap& map, std::uint32_t vehicle_id,
                       const V2vEncodeOptions& options, std::vector<std::uint8_t>& out,
                       V2vEncodeReport* report) {
  return encode_v2v(map, vehicle_id, V2vSharedPose{}, options, out, report);
}

int v2v_position_class(double sigma_m) {
  // Larger, infinite or NaN, and 0 or less (not set: nobody knows a position exactly).
  if (!(sigma_m <= kV2vPositionClass_m[6]) || !(sigma_m > 0.0)) return 7;
  int c = 0;
  while (kV2vPositionClass_m[c] < sigma_m) ++c;
  return c;
}

int v2v_heading_class(double sigma_rad) {
  const double deg = sigma_rad * 180.0 / M_PI;
  if (!(deg <= kV2vHeadingClass_deg[6]) || !(deg > 0.0)) return 7;
  int c = 0;
  while (kV2vHeadingClass_deg[c] < deg * (1.0 - 1e-12)) ++c;
  return c;
}

double v2v_position_of_class(int c) {
  return c >= 0 && c < 7 ? kV2vPositionClass_m[c] : std::numeric_limits<double>::infinity();
}

double v2v_heading_of_class(int c) {
  return c >= 0 && c < 7 ? kV2vHeadingClass_deg[c] * M_PI / 180.0
                         : std::numeric_limits<double>::infinity();
}

V2vSharedPose shared_pose_of(const geo::EnuFrame& frame, const Pose2& map_pose_in_enu,
                             double sigma_position_m, double sigma_heading_rad) {
  V2vSharedPose p;
  p.valid = true;
  const geo::Wgs84 g = frame.to_wgs84(map_pose_in_enu.position());
  p.latitude_deg = g.latitude_deg;
  p.longitude_deg = g.longitude_deg;
  p.heading_rad = frame.heading_at(map_pose_in_enu.position(), map_pose_in_enu.yaw_rad);
  p.sigma_position_m = sigma_position_m;
  p.sigma_heading_rad = sigma_heading_rad;
  return p;
}

Pose2 pose_in_enu(const geo::EnuFrame& frame, const V2vSharedPose& shared) {
  const Vec2 xy = frame.to_enu(shared.latitude_deg, shared.longitude_deg);
  return {xy.x(), xy.y(),
          frame.yaw_in_frame(shared.latitude_deg, shared.longitude_deg, shared.heading_rad)};
}

V2vDecodeResult decode_v2v(std::span<const std::uint8_t> bytes, PfsMap& out, V2vHeader& header) {
  clear_map(out);
  header = V2vHeader{};
  if (bytes.size() < kV2vMinBytes) return fail(V2vDecodeError::kTooShort, "shorter than 20 bytes");
  if ((bytes[0] >> 4) != kV2vMagic) return fail(V2vDecodeError::kBadMagic, "first byte is not 0xB_");
  if ((bytes[0] & 0x0Fu) != kV2vVersion)
    return fail(V2vDecodeError::kUnsupportedVersion, kOtherVersion[bytes[0] & 0x0Fu]);
  const std::size_t size = bytes.size();
  const std::uint16_t crc = v2v_detail::crc16(bytes.first(size - kV2vCrcBytes));
  const auto stored = static_cast<std::uint16_t>((bytes[size - 2] << 8) | bytes[size - 1]);
  if (crc != stored) return fail(V2vDecodeError::kCrcMismatch, "CRC-16 mismatch");

  BitReader reader(bytes.subspan(kV2vFixedBytes, size - kV2vFixedBytes - kV2vCrcBytes));
  V2vHeader h;
  const V2vDecodeResult head = decode_header(reader, h);
  if (!head.ok()) return head;
  const V2vDecodeResult body = decode_body(reader, h, out);
  if (!body.ok()) {
    clear_map(out);
    return body;
  }
  h.version = static_cast<std::uint8_t>(bytes[0] & 0x0Fu);
  header = h;
  out.stamp_ns = header.stamp_ns;
  out.map_pose_in_world = header.reference_pose_in_world;
  return {};
}

V2vDecodeResult decode_v2v(std::span<const std::uint8_t> bytes, PfsMap& out,
                           std::uint32_t& vehicle_id) {
  V2vHeader header;
  const V2vDecodeResult r = decode_v2v(bytes, out, header);
  vehicle_id = header.vehicle_id;
  return r;
}

}  // namespace pfs
