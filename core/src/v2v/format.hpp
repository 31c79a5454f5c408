// What the V2V encoder and decoder share (docs/v2v-format.md), private to core/src/v2v: the
// table of field widths, the integer form of a map, the predictors and the axis coupling, the
// step codes, the hexagonal lattice, the angle and latitude/longitude codes, and the adaptive
// Rice parameters of a control point. Everything here is small and inline: it runs per value.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "pfs/v2v_codec.hpp"
#include "bits.hpp"

namespace pfs::v2v_detail {

inline constexpr std::int64_t kMaxAbsSteps = std::int64_t{1} << 30;

// Widths of the bit stream's fixed-size fields, in bits: the one table that the writers
// (put_sized, put_header, put_body in bitstream.cpp) and the readers (get_sized, decode_header,
// decode_body in decoder.cpp) take them from.
namespace field {
// Header integers of variable size (vehicle id, pose position) are a 6-bit bit length L and then
// L bits, so small values (the usual ids, an odometry frame near its origin) cost little.
inline constexpr int kLength = 6;
inline constexpr int kStamp = 64;    // map stamp, ns
inline constexpr int kPoseYaw = 22;  // reference yaw: pi / 2^22 = 7.5e-7 rad, 0.075 mm at 100 m
// Shared-frame reference (after a kFlag that says whether it is there): latitude + 90 deg and
// longitude + 180 deg in 1e-7 deg, the heading in kPoseYaw bits, two confidence classes.
inline constexpr int kLatitude = 31;   // 0 .. 1.8e9
inline constexpr int kLongitude = 32;  // 0 .. 3.6e9
inline constexpr int kConfidence = 3;
inline constexpr int kStepCode = 8;  // position step code; the primitives' step code too
inline constexpr int kDegree = 3;
inline constexpr int kCount = 8;    // control points n, primitives m
inline constexpr int kError = 8;    // achieved error, mm
inline constexpr int kMode = 4;     // control point predictor mode
inline constexpr int kParam = 5;    // Rice parameters k0, k_first, k_pos, k_size
inline constexpr int kReset = 2;    // adaptive k reset code
inline constexpr int kOutlier = 1;  // adaptive k outlier code
inline constexpr int kYawBits = 4;  // primitive yaw bits - kV2vMinYawBits
inline constexpr int kFlag = 1;     // coupling, attribute runs, attribute bit, rectangle
inline constexpr int kRunK = 3;     // Rice parameter of the attribute runs
// Not a width: the fixed Rice parameter of the attribute run count, written and read once each.
inline constexpr int kRunCountRiceK = 1;
}  // namespace field
// Flags are read with BitReader::get_bit.
static_assert(field::kFlag == 1);

inline constexpr int kMaxParamK = (1 << field::kParam) - 1;
inline constexpr double kTwoPi = 2.0 * M_PI;
inline constexpr int kMaxIdBits = 32;
inline constexpr int kMaxPoseBits = 33;  // zigzag of an int32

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

// The coding parameters of one sample (chosen by choose_params, written by put_body).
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

inline std::uint32_t n_max_of(int reset_code) { return 4u << reset_code; }
// Two outlier caps of the adaptive Rice parameter, chosen per sample: tight (1 x mean + 2) suits
// smooth curves, loose (2 x mean + 4) curves with many corners. Tuned on the test maps.
inline std::uint64_t outlier_cap_of(int code) { return code == 0 ? 1 : 2; }
inline std::uint64_t outlier_add_of(int code) { return code == 0 ? 2 : 4; }

// Predictors of control point i from the three before it (a, b, c = P[i-1], P[i-2], P[i-3]):
// P = a + (alpha * v + beta * w) / 4 with velocity v = a - b and acceleration w = v - (b - c).
// Mode = 4 * alpha index + beta index: (0, 0) is first order, (4, 0) second order (constant
// velocity), (4, 4) third order (constant acceleration, smooth curves), the others damped forms
// for curves whose spacing varies or that are noisy. The shift is a floor division (C++20).
// With |a|, |b|, |c| <= 2^30 the prediction stays within 2^34.
inline constexpr std::array<std::int64_t, 4> kAlpha4 = {0, 2, 3, 4};
inline constexpr std::array<std::int64_t, 4> kBeta4 = {0, 1, 2, 4};
inline constexpr int kModeCount = 1 << field::kMode;

// i = number of points before this one (1, 2 or more): the first predictions use what exists.
inline std::int64_t predict(int mode, std::size_t i, std::int64_t a, std::int64_t b,
                            std::int64_t c) {
  if (i < 2) return a;
  const std::int64_t v = a - b;
  const std::int64_t w = i < 3 ? 0 : v - (b - c);
  return a + ((kAlpha4[static_cast<std::size_t>(mode >> 2)] * v +
               kBeta4[static_cast<std::size_t>(mode & 3)] * w) >> 2);
}

inline std::int64_t predicted(int mode, const std::array<std::int64_t, kV2vMaxControlPoints>& v,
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

inline Coupling coupling_of(bool on, std::int64_t dx, std::int64_t dy) {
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

// Rice parameters of the two code values of a control point: adaptive per value role, and the
// second one at least what the first one's size suggests (a corner shows in both values).
inline constexpr int kSecondFromFirst = 3;  // k2 >= bit_len(u1) - 3; tuned on the test maps
class PointCoder {
 public:
  PointCoder(int k0, int reset_code, int outlier_code)
      : k1_(k0, n_max_of(reset_code), outlier_cap_of(outlier_code), outlier_add_of(outlier_code)),
        k2_(k0, n_max_of(reset_code), outlier_cap_of(outlier_code), outlier_add_of(outlier_code)) {}
  int k_first() const { return k1_.k(); }
  int k_second(std::uint64_t u1) const {
    return std::min(kMaxRiceK, std::max(k2_.k(), bit_len(u1) - kSecondFromFirst));
  }
  void update(std::uint64_t u1, std::uint64_t u2) {
    k1_.update(u1);
    k2_.update(u2);
  }

 private:
  AdaptiveK k1_, k2_;
};

inline double quantised_abs_m(std::int64_t q, double step_m) {
  return static_cast<double>(q < 0 ? -q : q) * step_m;
}

// Step codes (8 bits, monotone, v2v_step_mm_of_code): the coarsening searches over codes, so
// the search is the same below 192 mm (1 mm per code) and above (2.8-8 % per code).
inline double step_of(std::int64_t code) { return v2v_step_of_code(static_cast<int>(code)); }
inline double step_mm_of(std::int64_t code) {
  return static_cast<double>(v2v_step_mm_of_code(static_cast<int>(code)));
}
// The finest code whose step is at least `mm` (255 when none is).
inline std::int64_t code_at_least_mm(double mm) {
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
inline constexpr double kRowHeight = 0.86602540378443864676;  // sqrt(3)/2

inline Vec2 lattice_point(std::int64_t i, std::int64_t j, double step_m) {
  return {static_cast<double>(2 * i + j) * (0.5 * step_m),
          static_cast<double>(j) * (kRowHeight * step_m)};
}

inline bool lattice_point_in_range(std::int64_t i, std::int64_t j, double step_m) {
  const Vec2 p = lattice_point(i, j, step_m);
  return std::abs(p.x()) <= kV2vMaxLocalCoordinate_m && std::abs(p.y()) <= kV2vMaxLocalCoordinate_m;
}

// Angles in `bits` bits: [-pi, pi) in equal parts.
inline std::uint32_t angle_code(double yaw_rad, int bits) {
  const double levels = std::ldexp(1.0, bits);
  const double u = (Pose2::wrap_angle(yaw_rad) + M_PI) / kTwoPi * levels;  // [0, levels]
  const auto code = static_cast<std::uint64_t>(std::llround(u));
  return static_cast<std::uint32_t>(code & ((std::uint64_t{1} << bits) - 1u));
}

inline double angle_of_code(std::uint64_t code, int bits) {
  return static_cast<double>(code) * (kTwoPi / std::ldexp(1.0, bits)) - M_PI;
}

// Odometry-frame reference position in kV2vPoseUnit_m.
inline std::int64_t pose_mm(double v_m) { return std::llround(v_m / kV2vPoseUnit_m); }

// Shared-frame latitude and longitude in kV2vLatLonUnit_deg, offset to be non-negative.
inline constexpr std::int64_t kLatOffset = 900'000'000;    // 90 deg in 1e-7 deg
inline constexpr std::int64_t kLonOffset = 1'800'000'000;  // 180 deg
inline std::uint64_t lat_code(double deg) {
  return static_cast<std::uint64_t>(std::llround(deg / kV2vLatLonUnit_deg) + kLatOffset);
}
inline std::uint64_t lon_code(double deg) {
  return static_cast<std::uint64_t>(std::llround(deg / kV2vLatLonUnit_deg) + kLonOffset);
}

}  // namespace pfs::v2v_detail
