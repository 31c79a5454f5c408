// V2V codec: size bound and fidelity on many realistic random maps, exact header fields,
// documented behaviour on pathological and invalid maps, and robustness of the decoder against
// corrupted, truncated, random and mutated byte strings (deterministic seeds).
#include "pfs/v2v_codec.hpp"

#include "v2v_test_maps.hpp"

#include "pfs/bspline.hpp"
#include "support/alloc_counter.hpp"
#include "support/v2v_deviation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace pfs {
namespace {

using pfs_test::curve_deviation;
using pfs_test::outline_deviation;
using v2v_test::random_attributes;
using v2v_test::random_header;
using v2v_test::random_primitives;
using v2v_test::fix_crc;
using v2v_test::road_map;
using v2v_test::set_bits;
using v2v_test::star_map;

constexpr double kStep = 0.033;  // the default lattice step
#if defined(__SANITIZE_ADDRESS__)
constexpr int kMapsPerSet = 40;  // sanitizer builds run ~10x slower
#else
constexpr int kMapsPerSet = 200;
#endif
constexpr double kTol = 1e-9;

double angle_diff(double a, double b) { return std::abs(Pose2::wrap_angle(a - b)); }

struct Errors {
  double point_m = 0, center_m = 0, size_m = 0, yaw_rad = 0, world_m = 0;
  double outline_m = 0;  // primitives: circles |dc| + |dr|, rectangles the largest corner shift
};

// Decodes and checks everything against the original; returns the worst errors.
Errors check_round_trip(const PfsMap& map, std::uint32_t id, const std::vector<std::uint8_t>& bytes) {
  PfsMap out;
  V2vHeader header;
  const V2vDecodeResult r = decode_v2v(bytes, out, header);
  EXPECT_TRUE(r.ok()) << r.message;
  Errors e;
  if (!r.ok()) return e;
  EXPECT_EQ(header.vehicle_id, id);
  EXPECT_EQ(out.stamp_ns, map.stamp_ns);
  EXPECT_EQ(header.stamp_ns, map.stamp_ns);
  EXPECT_EQ(out.degree, map.degree);
  EXPECT_EQ(out.attributes, map.attributes);
  EXPECT_NEAR(out.map_pose_in_world.x_m, map.map_pose_in_world.x_m, 0.0005 + kTol);
  EXPECT_NEAR(out.map_pose_in_world.y_m, map.map_pose_in_world.y_m, 0.0005 + kTol);
  EXPECT_LE(angle_diff(out.map_pose_in_world.yaw_rad, map.map_pose_in_world.yaw_rad),
            M_PI / (1 << 22) + kTol);  // 22-bit yaw
  EXPECT_EQ(out.control_points.size(), map.control_points.size());
  EXPECT_EQ(out.primitives.size(), map.primitives.size());
  if (out.control_points.size() != map.control_points.size() ||
      out.primitives.size() != map.primitives.size())
    return e;
  for (std::size_t i = 0; i < map.control_points.size(); ++i) {
    e.point_m = std::max(e.point_m, (out.control_points[i] - map.control_points[i]).norm());
    const Vec2 world_out = out.map_pose_in_world.transform(out.control_points[i]);
    const Vec2 world_in = map.map_pose_in_world.transform(map.control_points[i]);
    e.world_m = std::max(e.world_m, (world_out - world_in).norm());
  }
  for (std::size_t j = 0; j < map.primitives.size(); ++j) {
    const Primitive& a = map.primitives[j];
    const Primitive& b = out.primitives[j];
    EXPECT_EQ(a.kind, b.kind);
    e.center_m = std::max(e.center_m, (a.center_m - b.center_m).norm());
    e.outline_m = std::max(e.outline_m, outline_deviation(a, b));
    if (a.kind == Primitive::Kind::kCircle) {
      e.size_m = std::max(e.size_m, std::abs(a.radius_m - b.radius_m));
    } else {
      e.size_m = std::max({e.size_m, std::abs(a.length_m - b.length_m), std::abs(a.width_m - b.width_m)});
      e.yaw_rad = std::max(e.yaw_rad, angle_diff(a.yaw_rad, b.yaw_rad));
    }
  }
  return e;
}

struct SizeStats {
  std::vector<std::size_t> sizes;
  void print(const char* name) const {
    std::vector<std::size_t> s = sizes;
    std::sort(s.begin(), s.end());
    const double mean = std::accumulate(s.begin(), s.end(), 0.0) / static_cast<double>(s.size());
    std::printf("[ v2v size ] %-28s n=%zu mean=%.1f p50=%zu p99=%zu max=%zu bytes\n", name, s.size(),
                mean, s[s.size() / 2], s[s.size() * 99 / 100], s.back());
  }
};

using v2v_test::Spacing;

// Encodes `count` maps from `make` with the default options, decodes each and checks it. Maps
// sent at the default step must have every control point within step / sqrt(3); coarsened maps
// (their control points chosen by the curve search) are counted, and so are maps whose decoded
// curve or primitives miss the 1.91 cm target. With `must_meet_target`, none may miss it.
// Returns the number of coarsened maps; `missed` gets the number that missed the target.
int run_maps(const char* name, const std::function<PfsMap(std::mt19937_64&)>& make,
             std::uint64_t seed, int count, bool must_meet_target, int* missed = nullptr) {
  std::mt19937_64 rng(seed);
  const V2vEncodeOptions opt;  // defaults: 3.3 cm hexagonal lattice, 188 bytes, 1.91 cm target
  std::vector<std::uint8_t> bytes;
  SizeStats stats;
  Errors worst;
  int coarsened = 0, miss = 0;
  double worst_curve_m = 0.0;
  for (int i = 0; i < count; ++i) {
    const PfsMap map = make(rng);
    const auto id = static_cast<std::uint32_t>(rng());
    V2vEncodeReport report;
    const std::size_t n = encode_v2v(map, id, opt, bytes, &report);
    EXPECT_EQ(n, bytes.size());
    EXPECT_LE(n, kV2vDefaultMaxBytes) << name << " map " << i;
    PfsMap out;
    V2vHeader h;
    const bool decoded = decode_v2v(bytes, out, h).ok();
    EXPECT_TRUE(decoded);
    if (!decoded) continue;
    const double curve_m = curve_deviation(map, out, 8);  // 8: keeps the test fast
    EXPECT_LE(curve_m, report.max_curve_error_m + kTol) << name << " map " << i;
    EXPECT_GE(h.max_error_m, std::max(report.max_curve_error_m, report.max_primitive_error_m) - kTol);
    EXPECT_LE(h.max_error_m, std::max(report.max_curve_error_m, report.max_primitive_error_m) + 1e-3 + kTol);
    if (report.error_within_target) {
      EXPECT_LE(curve_m, opt.max_error_m + kTol);
      worst_curve_m = std::max(worst_curve_m, curve_m);
    } else {
      ++miss;
    }
    if (must_meet_target) {
      EXPECT_TRUE(report.error_within_target) << name << " map " << i;
    }
    // Coarsened maps are searched, unless the searched points do not fit even at the last step
    // (then the nearest ones, known to fit, are sent).
    EXPECT_TRUE(report.curve_searched == report.coarsened ||
                (report.coarsened && report.position_step_m == kV2vMaxStep_m));
    if (report.coarsened) {
      ++coarsened;
      EXPECT_LE(check_round_trip(map, id, bytes).point_m,
                v2v_max_searched_error_m(report.position_step_m) + kTol);
      continue;
    }
    EXPECT_DOUBLE_EQ(report.position_step_m, kStep);
    EXPECT_TRUE(report.error_within_target);
    stats.sizes.push_back(n);
    const Errors e = check_round_trip(map, id, bytes);
    worst.point_m = std::max(worst.point_m, e.point_m);
    worst.center_m = std::max(worst.center_m, e.center_m);
    worst.size_m = std::max(worst.size_m, e.size_m);
    worst.yaw_rad = std::max(worst.yaw_rad, e.yaw_rad);
    worst.world_m = std::max(worst.world_m, e.world_m);
    worst.outline_m = std::max(worst.outline_m, e.outline_m);
    EXPECT_LE(e.outline_m, report.max_primitive_error_m + 1e-6);
    EXPECT_LE(report.max_primitive_error_m, opt.max_error_m);
    // Yaw and sizes serve the outline: the search may take the code on the far side (one
    // code step) when that brings the corners closer.
    EXPECT_LE(e.yaw_rad, 2.0 * M_PI / std::ldexp(1.0, report.yaw_bits) + kTol);
  }
  if (missed != nullptr) *missed = miss;
  std::printf("[ v2v target] %-29s curve within target: %d/%d (worst %.4f m), coarsened %d\n",
              name, count - miss, count, worst_curve_m, coarsened);
  stats.print(name);
  std::printf("[ v2v error] %-30s point=%.4f primitive outline=%.4f (centre=%.4f size=%.4f m "
              "yaw=%.5f rad) world=%.4f m coarsened=%d/%d\n",
              name, worst.point_m, worst.outline_m, worst.center_m, worst.size_m, worst.yaw_rad,
              worst.world_m, coarsened, count);
  const double bound = v2v_max_position_error_m(kStep) + kTol;  // 1.91 cm
  EXPECT_LE(worst.point_m, bound);
  // Primitives on their own lattice: the outline (corners, circle) within the 1.9 cm target.
  EXPECT_LE(worst.outline_m, kV2vDefaultMaxError_m + 1e-6);
  // World frame, with the reference pose's own quantisation (1 mm, 2^-22 half turn), points
  // within ~60 m of the map origin.
  EXPECT_LE(worst.world_m, 0.02);
  return coarsened;
}

constexpr std::array<Spacing, 4> kSpacings = {Spacing::kParameter, Spacing::kArcLength,
                                              Spacing::kVarying, Spacing::kCurvature};
constexpr std::array<const char*, 4> kSpacingNames = {"parameter", "arc length", "varying 1:9",
                                                      "curvature"};

// 2 cm noise on the control points: about what a least-squares fit to a 10-20 cm grid boundary
// leaves. Every map must fit at the default step.
TEST(V2vCodec, StarShapedMapsFitWithin188BytesAtDefaultStep) {
  for (std::size_t s = 0; s < kSpacings.size(); ++s) {
    const std::string name = std::string("star, ") + kSpacingNames[s];
    run_maps(name.c_str(), [s](std::mt19937_64& rng) { return star_map(rng, kSpacings[s], 0.02); },
             100 + s, kMapsPerSet, true);
  }
}

TEST(V2vCodec, RoadLikeMapsFitWithin188BytesAtDefaultStep) {
  for (std::size_t s = 0; s < kSpacings.size(); ++s) {
    const std::string name = std::string("road, ") + kSpacingNames[s];
    // Curvature spacing on junctions (12 sharp corners, perimeters up to ~300 m) is the hardest
    // set: a few of its maps need a coarser step within 188 bytes.
    const bool curvature = kSpacings[s] == Spacing::kCurvature;
    int missed = 0;
    const int coarsened = run_maps(
        name.c_str(), [s](std::mt19937_64& rng) { return road_map(rng, kSpacings[s], 0.02); },
        200 + s, kMapsPerSet, !curvature, &missed);
    EXPECT_LE(coarsened, kMapsPerSet / 10) << name;
    EXPECT_LE(missed, kMapsPerSet / 40) << name;
  }
}

// Stress: 5 cm noise. Still within 188 bytes by construction; a few of the hardest road maps
// may need a coarser step, which is counted and reported.
TEST(V2vCodec, NoisyMapsStayWithinTheBound) {
  run_maps("star, arc length, 5 cm noise",
           [](std::mt19937_64& rng) { return star_map(rng, Spacing::kArcLength, 0.05); }, 7, kMapsPerSet, true);
  run_maps("road, curvature, 5 cm noise",
           [](std::mt19937_64& rng) { return road_map(rng, Spacing::kCurvature, 0.05); }, 8, kMapsPerSet, false);
}

TEST(V2vCodec, EmptyMapIsSmallestSample) {
  PfsMap map;
  std::vector<std::uint8_t> bytes;
  ASSERT_EQ(encode_v2v(map, 0, {}, bytes), kV2vMinBytes);  // id 0 at the origin: the smallest
  map.stamp_ns = -5;
  map.map_pose_in_world = Pose2{-12345.678, 9876.543, 3.0};
  // id 42 costs 6 bits more, the pose 2 x 25 bits more: 131 + 56 bits -> 7 bytes more.
  ASSERT_EQ(encode_v2v(map, 42, {}, bytes), kV2vMinBytes + 7);
  PfsMap out;
  std::uint32_t id = 0;
  ASSERT_TRUE(decode_v2v(bytes, out, id).ok());
  EXPECT_EQ(id, 42u);
  EXPECT_TRUE(out.empty());
  EXPECT_TRUE(out.primitives.empty());
  EXPECT_EQ(out.stamp_ns, -5);
  EXPECT_NEAR(out.map_pose_in_world.x_m, -12345.678, 1e-9);
  EXPECT_NEAR(out.map_pose_in_world.y_m, 9876.543, 1e-9);
  EXPECT_NEAR(out.map_pose_in_world.yaw_rad, 3.0, M_PI / (1 << 22));
}

// The header's bit layout (docs/v2v-format.md), read back by hand.
TEST(V2vCodec, HeaderLayout) {
  PfsMap map;
  map.stamp_ns = 0x0102030405060708LL;
  map.map_pose_in_world = Pose2{1.0, -0.002, 0.0};
  map.degree = 3;
  map.control_points = {Vec2(1.0, 2.0), Vec2(3.0, 2.0), Vec2(3.0, 4.0), Vec2(1.0, 4.0)};
  map.attributes.assign(4, BoundaryAttribute::kUnknown);
  std::vector<std::uint8_t> b;
  encode_v2v(map, 0xA1B2C3D4u, {}, b);
  ASSERT_GE(b.size(), kV2vMinBytes);
  EXPECT_EQ(b[0], 0xB5);  // magic nibble 0xB, version 5
  std::size_t pos = 8;
  const auto bits = [&](int n) {
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i, ++pos) v = (v << 1) | ((b[pos >> 3] >> (7 - (pos & 7))) & 1u);
    return v;
  };
  EXPECT_EQ(bits(6), 32u);  // vehicle id: bit length, then the bits
  EXPECT_EQ(bits(32), 0xA1B2C3D4u);
  EXPECT_EQ(bits(64), 0x0102030405060708u);  // stamp, int64 ns
  EXPECT_EQ(bits(1), 0u);  // no shared frame: the odometry pose follows
  EXPECT_EQ(bits(6), 11u);  // x = 1000 mm, zigzag 2000: 11 bits
  EXPECT_EQ(bits(11), 2000u);
  EXPECT_EQ(bits(6), 2u);  // y = -2 mm, zigzag 3
  EXPECT_EQ(bits(2), 3u);
  EXPECT_EQ(bits(22), 1u << 21);  // yaw 0 -> code 2^21 (22 bits over [-pi, pi))
  EXPECT_EQ(bits(8), 33u);  // step code 33 = 33 mm (codes up to 192 are exact millimetres)
  EXPECT_EQ(bits(3), 3u);  // degree
  EXPECT_EQ(bits(8), 4u);  // control points
  EXPECT_EQ(bits(8), 0u);  // primitives
  PfsMap out;
  std::uint32_t id = 0;
  ASSERT_TRUE(decode_v2v(b, out, id).ok());
  EXPECT_EQ(out.degree, 3);
  ASSERT_EQ(out.control_points.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i)
    EXPECT_LE((out.control_points[i] - map.control_points[i]).norm(), v2v_max_position_error_m(kStep) + kTol);
}

// The 8-bit step code (format 4): monotone, exact millimetres up to 192 mm (so every fine step
// and the default 33 mm are what they were), coarser increments above up to 3.936 m; every code
// round-trips through v2v_step_code_of, values in between go to the nearest code, and the code a
// sample carries is the one the encoder was given (control points and primitives).
TEST(V2vCodec, StepCodesAreMonotoneExactBelow192mmAndRoundTrip) {
  EXPECT_EQ(v2v_step_mm_of_code(0), 0);  // invalid codes
  EXPECT_EQ(v2v_step_mm_of_code(-1), 0);
  EXPECT_EQ(v2v_step_mm_of_code(256), 0);
  for (int c = 1; c <= kV2vExactStepCodes; ++c) EXPECT_EQ(v2v_step_mm_of_code(c), c);
  EXPECT_EQ(v2v_step_mm_of_code(193), 200);
  EXPECT_EQ(v2v_step_mm_of_code(204), 288);  // end of the 8 mm group
  EXPECT_EQ(v2v_step_mm_of_code(205), 304);  // 16 mm increments
  EXPECT_EQ(v2v_step_mm_of_code(255), 3936);
  EXPECT_DOUBLE_EQ(kV2vMaxStep_m, 3.936);
  EXPECT_DOUBLE_EQ(kV2vMinStep_m, 0.001);
  double worst_increment = 0.0;
  for (int c = 1; c <= kV2vMaxStepCode; ++c) {
    SCOPED_TRACE(c);
    const double step_m = v2v_step_of_code(c);
    EXPECT_EQ(v2v_step_code_of(step_m), c);  // round trip
    if (c == 1) continue;
    const int a = v2v_step_mm_of_code(c - 1), b = v2v_step_mm_of_code(c);
    EXPECT_GT(b, a);  // strictly monotone: a bisection over codes is a bisection over steps
    if (c > kV2vExactStepCodes) {
      const double increment = static_cast<double>(b - a) / static_cast<double>(a);
      worst_increment = std::max(worst_increment, increment);
      EXPECT_LE(increment, 0.085);  // the coarse codes still lose at most ~8 % of the step
    }
    // Between two codes: the nearest one (1 um either side of the midpoint).
    const double mid_m = 0.5 * (v2v_step_of_code(c - 1) + step_m);
    EXPECT_EQ(v2v_step_code_of(mid_m + 1e-6), c);
    EXPECT_EQ(v2v_step_code_of(mid_m - 1e-6), c - 1);
  }
  std::printf("[ v2v code ] step codes 1..255: 1 mm .. %.3f m, largest increment above 192 mm %.1f %%\n",
              kV2vMaxStep_m, 100.0 * worst_increment);
  EXPECT_EQ(v2v_step_code_of(0.0), 1);  // clamped
  EXPECT_EQ(v2v_step_code_of(-3.0), 1);
  EXPECT_EQ(v2v_step_code_of(100.0), kV2vMaxStepCode);
  EXPECT_EQ(v2v_step_code_of(std::numeric_limits<double>::quiet_NaN()), 1);

  // What goes on the wire: the step byte after the header (id 5, stamp 0, no shared frame and
  // pose 0 put it at bits 116..123) is the code; the decoder restores its step and the lattice at that step.
  PfsMap map;
  for (int i = 0; i < 12; ++i)
    map.control_points.emplace_back(30.0 * std::cos(0.5 * i), 25.0 * std::sin(0.5 * i));
  map.attributes.assign(map.control_points.size(), BoundaryAttribute::kObstacle);
  map.primitives = {Primitive::circle(Vec2(3.0, 4.0), 0.8),
                    Primitive::rectangle(Vec2(-5.0, 2.0), 4.5, 1.8, 0.3)};
  std::vector<std::uint8_t> b;
  for (const int c : {1, 33, 192, 193, 200, 230, 254, 255}) {
    SCOPED_TRACE(c);
    V2vEncodeOptions opt;
    opt.position_step_m = opt.max_position_step_m = v2v_step_of_code(c);
    opt.primitive_step_m = v2v_step_of_code(256 - c);
    opt.max_bytes = 1000;
    V2vEncodeReport rep;
    encode_v2v(map, 5, opt, b, &rep);
    std::uint64_t field = 0;
    for (std::size_t pos = 116; pos < 124; ++pos) field = (field << 1) | ((b[pos >> 3] >> (7 - (pos & 7))) & 1u);
    EXPECT_EQ(field, static_cast<std::uint64_t>(c));
    PfsMap out;
    V2vHeader h;
    ASSERT_TRUE(decode_v2v(b, out, h).ok());
    EXPECT_DOUBLE_EQ(h.position_step_m, v2v_step_of_code(c));
    EXPECT_DOUBLE_EQ(rep.position_step_m, v2v_step_of_code(c));
    EXPECT_DOUBLE_EQ(h.primitive_step_m, v2v_step_of_code(256 - c));
    const Errors e = check_round_trip(map, 5, b);
    EXPECT_LE(e.point_m, v2v_max_position_error_m(h.position_step_m) + kTol);
    EXPECT_LE(e.outline_m, rep.max_primitive_error_m + 1e-6);
  }
}

TEST(V2vCodec, ExtremeValuesRoundTrip) {
  PfsMap map;
  map.stamp_ns = std::numeric_limits<StampNs>::min();
  map.map_pose_in_world = Pose2{-2147483.0, 2147483.0, -M_PI};
  map.degree = 7;
  // Far jumps exercise the Rice escape.
  map.control_points = {Vec2(0, 0), Vec2(99999.975, -99999.975), Vec2(-50000.0, 0.025), Vec2(0.0, 0.0),
                        Vec2(0.05, -0.075), Vec2(1.0, 1.0), Vec2(-99999.975, 99999.975), Vec2(0, 0)};
  map.attributes = {BoundaryAttribute::kUnknown, BoundaryAttribute::kObstacle, BoundaryAttribute::kUnknown,
                    BoundaryAttribute::kObstacle, BoundaryAttribute::kUnknown, BoundaryAttribute::kObstacle,
                    BoundaryAttribute::kUnknown, BoundaryAttribute::kObstacle};
  map.primitives = {Primitive::rectangle(Vec2(-99999.975, 99999.975), 99999.975, 0.0, M_PI - 1e-9),
                    Primitive::circle(Vec2(0, 0), 0.0)};
  V2vEncodeOptions opt;
  opt.max_bytes = 1000;
  std::vector<std::uint8_t> b;
  encode_v2v(map, std::numeric_limits<std::uint32_t>::max(), opt, b);
  PfsMap out;
  V2vHeader h;
  const V2vDecodeResult r = decode_v2v(b, out, h);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(h.vehicle_id, std::numeric_limits<std::uint32_t>::max());
  EXPECT_EQ(out.stamp_ns, std::numeric_limits<StampNs>::min());
  EXPECT_EQ(out.degree, 7);
  EXPECT_EQ(out.attributes, map.attributes);
  EXPECT_NEAR(out.map_pose_in_world.x_m, -2147483.0, 1e-6);
  EXPECT_NEAR(out.map_pose_in_world.y_m, 2147483.0, 1e-6);
  for (std::size_t i = 0; i < map.control_points.size(); ++i)
    EXPECT_LE((out.control_points[i] - map.control_points[i]).norm(), v2v_max_position_error_m(kStep) + kTol) << i;
  EXPECT_NEAR(out.primitives[0].length_m, 99999.975, kStep / 2 + kTol);
  EXPECT_LE(angle_diff(out.primitives[0].yaw_rad, M_PI), M_PI / 1024 + kTol);
}

// Maps the format cannot represent are refused with std::invalid_argument, whatever the size.
TEST(V2vCodec, UnrepresentableMapsThrowInvalidArgument) {
  std::mt19937_64 rng(3);
  const PfsMap good = star_map(rng, Spacing::kParameter, 0.02);
  std::vector<std::uint8_t> b(10, 7);
  const auto throws = [&](PfsMap m, V2vEncodeOptions opt = {}) {
    EXPECT_THROW(encode_v2v(m, 1, opt, b), std::invalid_argument);
    EXPECT_TRUE(b.empty());
  };
  PfsMap m = good;
  m.control_points.resize(256, Vec2(1, 1));
  m.attributes.resize(256, BoundaryAttribute::kObstacle);
  throws(m);
  m = good;
  m.attributes.pop_back();
  throws(m);
  m = good;
  m.degree = 0;
  throws(m);
  m.degree = 8;
  throws(m);
  m = good;
  m.control_points[3].x() = std::nan("");
  throws(m);
  m = good;
  m.control_points[3].y() = 100001.0;
  throws(m);
  m = good;
  m.primitives[0] = Primitive::circle(Vec2(0, 0), -1.0);
  throws(m);
  m = good;
  m.primitives[0] = Primitive::rectangle(Vec2(0, 0), 1.0, 1.0, std::numeric_limits<double>::infinity());
  throws(m);
  m = good;
  m.map_pose_in_world.x_m = 2200000.0;
  throws(m);
  m = good;
  m.attributes[0] = static_cast<BoundaryAttribute>(2);
  throws(m);
  m = good;
  m.primitives.resize(256, Primitive::circle(Vec2(0, 0), 1.0));
  throws(m);
  V2vEncodeOptions opt;
  opt.position_step_m = 0.0;
  throws(good, opt);
  opt.position_step_m = 0.05;
  opt.max_position_step_m = 0.04;
  throws(good, opt);
}

// Pathological maps. Documented behaviour: when a map does not fit at the requested step, the
// step is coarsened (the finest step code that fits, carried in the sample) up to
// max_position_step_m (default 3.936 m, the largest code); when even that does not fit, or
// coarsening is off, encode throws std::length_error and leaves `out` empty. The bound is never
// exceeded.
TEST(V2vCodec, PathologicalMapsCoarsenOrThrowButNeverExceedTheBound) {
  std::mt19937_64 rng(11);
  std::vector<std::uint8_t> b;
  // A boundary with 2 m noise on every control point: coarsened, still decodes within the
  // bound of the step it used.
  double worst_step = 0;
  for (int t = 0; t < 30; ++t) {
    const PfsMap map = road_map(rng, Spacing::kCurvature, 2.0);
    V2vEncodeReport rep;
    const std::size_t n = encode_v2v(map, 9, {}, b, &rep);
    ASSERT_LE(n, 200u);
    EXPECT_TRUE(rep.coarsened);
    EXPECT_GT(rep.position_step_m, kStep);
    worst_step = std::max(worst_step, rep.position_step_m);
    PfsMap out;
    V2vHeader h;
    ASSERT_TRUE(decode_v2v(b, out, h).ok());
    EXPECT_DOUBLE_EQ(h.position_step_m, rep.position_step_m);
    // Coarsened: control points chosen by the curve search, within the candidates' bound; the
    // decoded curve within what the report says.
    for (std::size_t i = 0; i < map.control_points.size(); ++i)
      EXPECT_LE((out.control_points[i] - map.control_points[i]).norm(),
                v2v_max_searched_error_m(rep.position_step_m) + kTol);
    EXPECT_LE(curve_deviation(map, out), rep.max_curve_error_m + kTol);
    V2vEncodeOptions strict;
    strict.allow_coarsening = false;
    EXPECT_THROW(encode_v2v(map, 9, strict, b), std::length_error);
    EXPECT_TRUE(b.empty());
  }
  std::printf("[ v2v patho] 2 m noise: all coarsened, worst step %.3f m\n", worst_step);

  // 255 random points in an 80 m box: no curve to predict; too large even at 3.936 m.
  std::uniform_real_distribution<double> box(-40.0, 40.0);
  PfsMap noise;
  for (int i = 0; i < 255; ++i) noise.control_points.emplace_back(box(rng), box(rng));
  noise.attributes.assign(255, BoundaryAttribute::kUnknown);
  EXPECT_THROW(encode_v2v(noise, 9, {}, b), std::length_error);
  EXPECT_TRUE(b.empty());

  // Whatever the bound, the sample is within it or the encoder throws length_error.
  const PfsMap real = road_map(rng, Spacing::kCurvature, 0.02);
  // Tighter bounds coarsen more; once a bound succeeds every larger one does.
  bool succeeded_before = false;
  for (std::size_t max_bytes = 0; max_bytes <= 260; ++max_bytes) {
    V2vEncodeOptions opt;
    opt.max_bytes = max_bytes;
    V2vEncodeReport rep;
    try {
      EXPECT_LE(encode_v2v(real, 1, opt, b, &rep), max_bytes);
      succeeded_before = true;
      if (max_bytes >= 200) {
        EXPECT_FALSE(rep.coarsened);
      }
    } catch (const std::length_error&) {
      EXPECT_FALSE(succeeded_before) << max_bytes;
      EXPECT_TRUE(b.empty());
    }
  }
  EXPECT_TRUE(succeeded_before);
}

// The worst case the issue sizes the format for, from any source: 70 control points and 5
// primitives anywhere in an 80 m x 80 m box (the default grid) always fit 188 bytes once the step
// is coarse enough, and decode within what the report and the sample's error field say. Random
// points (no curve to predict) centred on the ego or in one quadrant, and the adversarial ones
// for the predictors: random corners of the box, random points on its sides, a random 3 x 3
// grid; the last layouts with the largest header (32-bit id, pose ~2000 km away) and
// alternating attributes (the raw bitmap). Also holds the bound the encoder's last resort relies
// on: at kV2vMaxStep_m with the primitives on the same step every such map fits.
TEST(V2vCodec, AnyMapInAnEightyMetreBoxFitsTheBudget) {
#if defined(__SANITIZE_ADDRESS__)
  constexpr int kSeeds = 6;
#else
  constexpr int kSeeds = 40;
#endif
  constexpr int kLayouts = 6;
  std::vector<std::uint8_t> b;
  std::size_t worst_bytes = 0, worst_last_resort = 0;
  double worst_step_m = 0.0, worst_curve_m = 0.0;
  int coupled = 0;
  for (int layout = 0; layout < kLayouts; ++layout) {
    for (int seed = 0; seed < kSeeds; ++seed) {
      SCOPED_TRACE(::testing::Message() << "layout " << layout << " seed " << seed);
      std::mt19937_64 rng(static_cast<std::uint64_t>(1000 * layout + seed));
      const double lo = layout == 1 ? 0.0 : -40.0;  // layout 1: the ego at a corner of the box
      std::uniform_real_distribution<double> box(lo, lo + 80.0), size(0.0, 20.0), yaw(-M_PI, M_PI);
      std::uniform_int_distribution<int> pick(0, 3);
      const bool large_header = layout >= 2;
      PfsMap map;
      map.degree = 2;
      map.stamp_ns = static_cast<StampNs>(rng());
      map.map_pose_in_world = large_header ? Pose2{-2.0e6, 2.1e6, 3.0} : Pose2{12345.6, -9876.5, 1.0};
      for (int i = 0; i < 70; ++i) {
        Vec2 p(box(rng), box(rng));
        if (layout == 3) p = Vec2(lo + 80.0 * (pick(rng) & 1), lo + 80.0 * (pick(rng) & 1));
        if (layout == 4) {
          const int side = pick(rng);
          p = side < 2 ? Vec2(lo + 80.0 * side, p.y()) : Vec2(p.x(), lo + 80.0 * (side - 2));
        }
        if (layout == 5) p = Vec2(lo + 40.0 * (pick(rng) % 3), lo + 40.0 * (pick(rng) % 3));
        map.control_points.push_back(p);
        map.attributes.push_back(static_cast<BoundaryAttribute>(large_header ? i % 2 : pick(rng) & 1));
      }
      for (int j = 0; j < 5; ++j) {
        const Vec2 c(box(rng), box(rng));
        map.primitives.push_back(pick(rng) < 2 ? Primitive::circle(c, size(rng))
                                               : Primitive::rectangle(c, size(rng), size(rng), yaw(rng)));
      }
      const std::uint32_t id = large_header ? 0xFFFFFFFFu : static_cast<std::uint32_t>(rng());

      V2vEncodeReport rep;
      ASSERT_NO_THROW(encode_v2v(map, id, {}, b, &rep));
      EXPECT_LE(b.size(), kV2vDefaultMaxBytes);
      EXPECT_TRUE(rep.coarsened);
      worst_bytes = std::max(worst_bytes, b.size());
      worst_step_m = std::max(worst_step_m, rep.position_step_m);
      worst_curve_m = std::max(worst_curve_m, rep.max_curve_error_m);
      coupled += rep.primitive_step_m == rep.position_step_m ? 1 : 0;
      PfsMap out;
      V2vHeader h;
      ASSERT_TRUE(decode_v2v(b, out, h).ok());
      const Errors e = check_round_trip(map, id, b);
      EXPECT_NEAR(e.point_m, rep.max_control_point_error_m, 1e-9);
      EXPECT_LE(e.point_m, v2v_max_searched_error_m(h.position_step_m) + kTol);
      EXPECT_LE(curve_deviation(map, out, 8), rep.max_curve_error_m + kTol);
      EXPECT_LE(e.outline_m, rep.max_primitive_error_m + 1e-6);
      // The error field: the worse of curve and primitives in mm, rounded up, 255 = "or more".
      const double worst_m = std::max(rep.max_curve_error_m, rep.max_primitive_error_m);
      EXPECT_GE(h.max_error_m, std::min(0.255, worst_m) - kTol);
      EXPECT_LE(h.max_error_m, worst_m + 1e-3 + kTol);

      // The encoder's last resort: nearest points, primitives on the control points' step, at
      // the coarsest code. It must fit for every such map, with the parameter search as used.
      V2vEncodeOptions last;
      last.position_step_m = last.max_position_step_m = last.primitive_step_m = kV2vMaxStep_m;
      last.yaw_bits = 10;
      last.curve_search = V2vEncodeOptions::CurveSearch::kNever;
      last.max_bytes = 1000;
      encode_v2v(map, id, last, b);
      EXPECT_LE(b.size(), kV2vDefaultMaxBytes);
      worst_last_resort = std::max(worst_last_resort, b.size());
    }
  }
  std::printf("[ v2v box  ] %d maps of 70 points + 5 primitives in an 80 m box: sent max %zu B, "
              "step max %.3f m, curve error max %.3f m, %d with the primitives on the shared step; "
              "at %.3f m (shared step) max %zu B\n",
              kLayouts * kSeeds, worst_bytes, worst_step_m, worst_curve_m, coupled, kV2vMaxStep_m,
              worst_last_resort);
}

// The curve search, on a map with a known answer: a zig-zag polygon (radius 20 m +- 1 m) whose
// control points all sit 0.49 step to the right (+x) of a lattice point. Rounded to the nearest
// lattice point every control point is off by the same -0.49 step, so the whole curve is
// shifted by exactly 0.49 step. Alternating between that point and its right neighbour (+0.51
// step) makes neighbouring errors cancel: the curve's error is largest at the middle of a
// segment, 0.25 x (-0.49) + 0.75 x 0.51 = 0.26 step, so the search must reach at most that.
TEST(V2vCodec, CurveSearchCancelsControlPointErrorsAlongTheCurve) {
  constexpr double kS = 0.05;  // 5 cm lattice: nearest points give a 2.45 cm curve error
  constexpr double kRow = 0.86602540378443864676;
  PfsMap map;
  map.degree = 2;
  const int n = 70;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n, r = 20.0 + (i % 2 == 0 ? 1.0 : -1.0);
    // The nearest lattice point of the zig-zag vertex, then 0.49 step to the right of it.
    const double jj = std::round(r * std::sin(a) / (kRow * kS));
    const double ii = std::round(r * std::cos(a) / kS - 0.5 * jj);
    map.control_points.emplace_back((ii + 0.5 * jj + 0.49) * kS, jj * kRow * kS);
  }
  map.attributes.assign(static_cast<std::size_t>(n), BoundaryAttribute::kObstacle);
  map.primitives = {Primitive::circle(Vec2(3.0, 4.0), 0.8),
                    Primitive::rectangle(Vec2(-5.0, 2.0), 4.5, 1.8, 0.3)};
  V2vEncodeOptions opt;
  opt.position_step_m = opt.max_position_step_m = kS;
  opt.max_bytes = 1000;
  std::vector<std::uint8_t> b;
  PfsMap out;
  V2vHeader h;

  opt.curve_search = V2vEncodeOptions::CurveSearch::kNever;
  V2vEncodeReport plain;
  encode_v2v(map, 1, opt, b, &plain);
  ASSERT_TRUE(decode_v2v(b, out, h).ok());
  EXPECT_NEAR(plain.max_curve_error_m, 0.49 * kS, 1e-9);
  EXPECT_NEAR(plain.max_control_point_error_m, 0.49 * kS, 1e-9);
  EXPECT_NEAR(curve_deviation(map, out), 0.49 * kS, 1e-9);
  EXPECT_FALSE(plain.curve_searched);
  EXPECT_FALSE(plain.error_within_target);  // 2.45 cm > 1.9 cm

  opt.curve_search = V2vEncodeOptions::CurveSearch::kAlways;
  V2vEncodeReport searched;
  encode_v2v(map, 1, opt, b, &searched);
  ASSERT_TRUE(decode_v2v(b, out, h).ok());
  EXPECT_TRUE(searched.curve_searched);
  const double dense_m = curve_deviation(map, out);
  std::printf("[ v2v search] zig-zag at 5 cm: nearest points curve %.4f m, searched curve %.4f m "
              "(dense %.4f), control points %.4f m, %zu vs %zu bytes\n",
              plain.max_curve_error_m, searched.max_curve_error_m, dense_m,
              searched.max_control_point_error_m, plain.bytes, searched.bytes);
  // The alternating choice reaches 0.26 step; the search samples t at quarters, so allow what
  // the exact maximum may lie above its sampled one (<< 1 mm here).
  EXPECT_LE(searched.max_curve_error_m, 0.27 * kS);
  EXPECT_TRUE(searched.error_within_target);
  EXPECT_NEAR(h.max_error_m, std::ceil(1000.0 * std::max(searched.max_curve_error_m,
                                                         searched.max_primitive_error_m)) / 1000.0, 1e-9);
  // The report is the exact maximum: dense samples never exceed it and come close to it.
  EXPECT_LE(dense_m, searched.max_curve_error_m + 1e-9);
  EXPECT_GE(dense_m, 0.99 * searched.max_curve_error_m);
  // The control points themselves are further off than the nearest ones, within the bound of
  // the candidates.
  EXPECT_GT(searched.max_control_point_error_m, 0.5 * kS);
  EXPECT_LE(searched.max_control_point_error_m, v2v_max_searched_error_m(kS) + 1e-9);
  double cp_m = 0.0;
  for (std::size_t i = 0; i < map.control_points.size(); ++i)
    cp_m = std::max(cp_m, (out.control_points[i] - map.control_points[i]).norm());
  EXPECT_NEAR(cp_m, searched.max_control_point_error_m, 1e-9);
  // Primitives are on their own lattice, within the target whatever the curve's step.
  EXPECT_LE(searched.max_primitive_error_m, opt.max_error_m);
  EXPECT_LT(searched.primitive_step_m, kS);
  EXPECT_DOUBLE_EQ(h.primitive_step_m, searched.primitive_step_m);
  EXPECT_EQ(h.yaw_bits, searched.yaw_bits);
}

bool decoded_map_is_valid(const PfsMap& m) {
  if (m.degree < 1 || m.degree > 7) return false;
  if (m.control_points.size() > 255 || m.primitives.size() > 255) return false;
  if (m.attributes.size() != m.control_points.size()) return false;
  for (const Vec2& p : m.control_points)
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || p.cwiseAbs().maxCoeff() > 1e5) return false;
  for (const Primitive& p : m.primitives)
    if (!p.center_m.allFinite() || p.radius_m < 0 || p.length_m < 0 || p.width_m < 0) return false;
  return is_finite(m.map_pose_in_world);
}

// Re-encoding an accepted sample at its own step gives back the same map: what the decoder
// accepts is exactly what an encoder can write.
void expect_reencodes(const PfsMap& m, const V2vHeader& h) {
  V2vEncodeOptions opt;
  opt.position_step_m = h.position_step_m;
  opt.max_position_step_m = h.position_step_m;
  opt.max_bytes = 100000;
  opt.allow_coarsening = false;
  opt.primitive_step_m = h.primitive_step_m;
  opt.yaw_bits = h.yaw_bits;
  opt.curve_search = V2vEncodeOptions::CurveSearch::kNever;
  std::vector<std::uint8_t> b;
  encode_v2v(m, h.vehicle_id, h.shared, opt, b);
  PfsMap again;
  V2vHeader h2;
  ASSERT_TRUE(decode_v2v(b, again, h2).ok());
  EXPECT_EQ(h2.vehicle_id, h.vehicle_id);
  EXPECT_EQ(h2.shared.valid, h.shared.valid);
  EXPECT_EQ(h2.shared.latitude_deg, h.shared.latitude_deg);
  EXPECT_EQ(h2.shared.longitude_deg, h.shared.longitude_deg);
  EXPECT_EQ(h2.shared.heading_rad, h.shared.heading_rad);
  EXPECT_EQ(h2.shared.sigma_position_m, h.shared.sigma_position_m);
  EXPECT_EQ(h2.shared.sigma_heading_rad, h.shared.sigma_heading_rad);
  EXPECT_EQ(again.stamp_ns, m.stamp_ns);
  EXPECT_EQ(again.control_points, m.control_points);
  EXPECT_EQ(again.attributes, m.attributes);
  ASSERT_EQ(again.primitives.size(), m.primitives.size());
  for (std::size_t j = 0; j < m.primitives.size(); ++j) {
    EXPECT_EQ(again.primitives[j].center_m, m.primitives[j].center_m);
    EXPECT_EQ(again.primitives[j].yaw_rad, m.primitives[j].yaw_rad);
  }
}


TEST(V2vCodec, EveryBitFlipAndTruncationIsRejected) {
  std::mt19937_64 rng(21);
  std::vector<std::uint8_t> b;
  PfsMap out;
  V2vHeader h;
  for (int t = 0; t < 6; ++t) {
    const PfsMap map = t % 2 == 0 ? star_map(rng, kSpacings[static_cast<std::size_t>(t % 4)], 0.02) : road_map(rng, Spacing::kCurvature, 0.02);
    encode_v2v(map, 5, {}, b);
    for (std::size_t bit = 0; bit < b.size() * 8; ++bit) {
      std::vector<std::uint8_t> c = b;
      c[bit / 8] ^= static_cast<std::uint8_t>(0x80u >> (bit % 8));
      const V2vDecodeResult r = decode_v2v(c, out, h);
      ASSERT_FALSE(r.ok()) << "bit " << bit;
      EXPECT_TRUE(out.empty());
    }
    for (std::size_t len = 0; len < b.size(); ++len) {
      const V2vDecodeResult r = decode_v2v(std::span<const std::uint8_t>(b.data(), len), out, h);
      ASSERT_FALSE(r.ok()) << "length " << len;
      // Even with a matching CRC, a truncated body is rejected by its structure.
      std::vector<std::uint8_t> c(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(len));
      if (len >= kV2vMinBytes) {
        fix_crc(c);
        EXPECT_FALSE(decode_v2v(c, out, h).ok()) << "length " << len << " with CRC fixed";
      }
    }
  }
}

TEST(V2vCodec, ReasonsNameTheFailedCheck) {
  std::mt19937_64 rng(5);
  std::vector<std::uint8_t> b;
  PfsMap map = road_map(rng, Spacing::kCurvature, 0.02);
  // Header at known bit positions: format byte (0..7), id 5 (8..16: length 3, then 3 bits),
  // stamp 0 (17..80), shared-frame flag 0 (81), x = 0 and y = 0 (82..93: lengths 0), yaw
  // (94..115), step (116..123), degree (124..126).
  map.stamp_ns = 0;
  map.map_pose_in_world = Pose2{};
  encode_v2v(map, 5, {}, b);
  PfsMap out;
  std::uint32_t id = 0;
  EXPECT_EQ(decode_v2v(std::span<const std::uint8_t>(b.data(), 10), out, id).error, V2vDecodeError::kTooShort);
  std::vector<std::uint8_t> c = b;
  c[0] = 0x51;
  EXPECT_EQ(decode_v2v(c, out, id).error, V2vDecodeError::kBadMagic);
  c = b;
  c[0] = 0xB1;  // version 1 (the old fixed-layout header) is not decoded
  EXPECT_EQ(decode_v2v(c, out, id).error, V2vDecodeError::kUnsupportedVersion);
  for (const std::uint8_t old : {std::uint8_t{0xB2}, std::uint8_t{0xB3}, std::uint8_t{0xB4},
                                 std::uint8_t{0xB6}}) {
    // versions 2 and 3 (1 mm step fields), 4 (odometry pose only) and any later one neither,
    // CRC repaired or not
    c = b;
    c[0] = old;
    EXPECT_EQ(decode_v2v(c, out, id).error, V2vDecodeError::kUnsupportedVersion);
    fix_crc(c);
    EXPECT_EQ(decode_v2v(c, out, id).error, V2vDecodeError::kUnsupportedVersion);
  }
  c = b;
  c[31] ^= 0x10;
  EXPECT_EQ(decode_v2v(c, out, id).error, V2vDecodeError::kCrcMismatch);
  c = b;
  set_bits(c, 116, 8, 0);  // step 0
  fix_crc(c);
  EXPECT_EQ(decode_v2v(c, out, id).error, V2vDecodeError::kInvalidField);
  c = b;
  set_bits(c, 8, 6, 33);  // a vehicle id of 33 bits
  fix_crc(c);
  EXPECT_EQ(decode_v2v(c, out, id).error, V2vDecodeError::kInvalidField);
  c = b;
  c.insert(c.end() - 2, std::uint8_t{0});
  fix_crc(c);
  EXPECT_EQ(decode_v2v(c, out, id).error, V2vDecodeError::kTrailingData);
  c = b;
  c.erase(c.end() - 3);
  fix_crc(c);
  EXPECT_EQ(decode_v2v(c, out, id).error, V2vDecodeError::kTruncated);
  EXPECT_EQ(to_string(V2vDecodeError::kCrcMismatch), "crc_mismatch");
  // Degree 0 in the first three bits after the header.
  c = b;
  set_bits(c, 124, 3, 0);
  fix_crc(c);
  const V2vDecodeResult r = decode_v2v(c, out, id);
  EXPECT_EQ(r.error, V2vDecodeError::kInvalidField);
  EXPECT_EQ(r.message, "degree 0");
}


TEST(V2vCodec, CrcIsCcittFalse) {
  // Check value of CRC-16/CCITT-FALSE for "123456789" is 0x29B1; the empty map's sample ends in
  // the CRC the independent implementation computes.
  std::vector<std::uint8_t> v = {'1', '2', '3', '4', '5', '6', '7', '8', '9', 0, 0};
  fix_crc(v);
  EXPECT_EQ(v[9], 0x29);
  EXPECT_EQ(v[10], 0xB1);
  std::vector<std::uint8_t> b;
  encode_v2v(PfsMap{}, 1, {}, b);
  std::vector<std::uint8_t> c = b;
  fix_crc(c);
  EXPECT_EQ(b, c);
}

// Fuzz-style: random strings (with and without a valid frame) and mutations of valid samples
// with the CRC repaired, so the body parser itself is attacked. Nothing may crash; whatever is
// accepted must be a valid map that re-encodes to itself.
TEST(V2vCodec, RandomAndMutatedInputsNeverCrash) {
  std::mt19937_64 rng(1234);
  std::vector<std::vector<std::uint8_t>> seeds;
  std::vector<std::uint8_t> b;
  for (int t = 0; t < 8; ++t) {
    // Half of them with a shared-frame pose (format 5), so its fields are attacked too.
    V2vSharedPose shared;
    shared.valid = t % 4 >= 2;
    shared.latitude_deg = 49.0 + 0.01 * t;
    shared.longitude_deg = -8.4 - 0.01 * t;
    shared.heading_rad = 0.3 * t - 1.0;
    shared.sigma_position_m = 0.3 * t;
    shared.sigma_heading_rad = 0.002 * t;
    encode_v2v(t % 2 ? star_map(rng, kSpacings[static_cast<std::size_t>(t % 4)], 0.02) : road_map(rng, Spacing::kCurvature, 0.02), 77, shared, {}, b);
    seeds.push_back(b);
  }
  encode_v2v(PfsMap{}, 1, {}, b);
  seeds.push_back(b);
  PfsMap out;
  V2vHeader h;
  long accepted = 0, rejected_raw = 0;
  std::array<long, 9> reasons{};
#if defined(__SANITIZE_ADDRESS__)
  constexpr int kIterations = 50000;  // sanitizer builds run ~10x slower
#else
  constexpr int kIterations = 200000;
#endif
  std::vector<std::uint8_t> c;
  for (int it = 0; it < kIterations; ++it) {
    const int kind = it % 4;
    if (kind == 0) {  // random bytes, random length
      c.resize(rng() % 260);
      for (auto& x : c) x = static_cast<std::uint8_t>(rng());
    } else {
      c = seeds[rng() % seeds.size()];
      const int mutations = 1 + static_cast<int>(rng() % 4);
      for (int k = 0; k < mutations; ++k) {
        const std::size_t pos = kV2vFixedBytes + rng() % (c.size() - kV2vFixedBytes);
        switch (rng() % 4) {
          case 0: c[pos] ^= static_cast<std::uint8_t>(1u << (rng() % 8)); break;
          case 1: c[pos] = static_cast<std::uint8_t>(rng()); break;
          case 2: if (c.size() > kV2vMinBytes) c.erase(c.begin() + static_cast<std::ptrdiff_t>(pos)); break;
          default: c.insert(c.begin() + static_cast<std::ptrdiff_t>(pos), static_cast<std::uint8_t>(rng())); break;
        }
      }
      if (kind == 3 && !c.empty()) c[0] = kV2vFormatByte;
      if (kind >= 2 && c.size() >= 2) fix_crc(c);
    }
    const V2vDecodeResult r = decode_v2v(c, out, h);
    ++reasons[static_cast<std::size_t>(r.error)];
    if (r.ok()) {
      ++accepted;
      ASSERT_TRUE(decoded_map_is_valid(out));
      if (accepted <= 500) expect_reencodes(out, h);
    } else {
      ASSERT_FALSE(r.message.empty());
      ASSERT_TRUE(out.empty());
      if (kind == 0) ++rejected_raw;
    }
  }
  EXPECT_EQ(rejected_raw, kIterations / 4);  // random bytes never pass magic + CRC
  EXPECT_GT(accepted, 0);  // the mutations reach deep into the body
  std::printf("[ v2v fuzz ] %d inputs, accepted %ld;", kIterations, accepted);
  for (std::size_t i = 1; i < reasons.size(); ++i)
    std::printf(" %s=%ld", std::string(to_string(static_cast<V2vDecodeError>(i))).c_str(), reasons[i]);
  std::printf("\n");
}

// Heap allocations of `rounds` encode + decode round trips of an already warmed-up map.
long allocations_of_round_trips(const PfsMap& map, int rounds, std::vector<std::uint8_t>& b,
                                PfsMap& out) {
  std::uint32_t id = 0;
  const long long before = pfs_test::allocation_count();
  for (int i = 0; i < rounds; ++i) {
    encode_v2v(map, 1, {}, b);
    (void)decode_v2v(b, out, id);
  }
  return static_cast<long>(pfs_test::allocation_count() - before);
}

TEST(V2vCodec, NoAllocationOnceWarmedUp) {
  std::mt19937_64 rng(8);
  const PfsMap map = road_map(rng, Spacing::kCurvature, 0.02);
  std::vector<std::uint8_t> b;
  PfsMap out;
  std::uint32_t id = 0;
  encode_v2v(map, 1, {}, b);
  ASSERT_TRUE(decode_v2v(b, out, id).ok());
  EXPECT_EQ(allocations_of_round_trips(map, 20, b, out), 0);

  // The coarsening search too (a jagged map that does not fit at the default step).
  std::normal_distribution<double> jitter(0.0, 1.0);
  PfsMap jagged = map;
  for (Vec2& p : jagged.control_points) p += Vec2(jitter(rng), jitter(rng));
  V2vEncodeReport report;
  encode_v2v(jagged, 1, {}, b, &report);
  ASSERT_TRUE(report.coarsened);
  EXPECT_EQ(allocations_of_round_trips(jagged, 5, b, out), 0);
}

}  // namespace
}  // namespace pfs
