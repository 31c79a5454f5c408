// V2V encoder (docs/v2v-format.md). It places every position on an absolute hexagonal lattice
// of the map frame (so errors never accumulate along the curve): control points on one of step
// a (their nearest points, or, when a had to be coarsened, the choice among the 4 nearest that
// keeps the decoded curve closest: curve_search.cpp), primitives on their own finer one
// (primitives.cpp); then it codes the integer control points predictively with adaptive Rice
// codes; the predictor and code parameters are chosen per sample by exact bit counting
// (bitstream.cpp), so the smallest candidate is written. This file checks the input, drives the
// coarsening of the step until the sample fits, and holds the public encoder-side functions.
#include "pfs/v2v_codec.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "bits.hpp"
#include "bitstream.hpp"
#include "curve_search.hpp"
#include "format.hpp"
#include "lattice.hpp"
#include "primitives.hpp"

namespace pfs::v2v_detail {
namespace {

constexpr double kMaxPoseAbs_m = 2.2e6;  // coarse pre-check before the int32 millimetre check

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
      crc16(std::span<const std::uint8_t>(b, total - kV2vCrcBytes));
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

}  // namespace
}  // namespace pfs::v2v_detail

namespace pfs {

int v2v_step_code_of(double step_m) {
  if (!std::isfinite(step_m)) return 1;
  const double mm = step_m / kV2vStepUnit_m;
  const auto c = static_cast<int>(v2v_detail::code_at_least_mm(mm));
  if (c > 1 && mm - static_cast<double>(v2v_step_mm_of_code(c - 1)) <=
                   static_cast<double>(v2v_step_mm_of_code(c)) - mm)
    return c - 1;
  return c;
}

std::size_t encode_v2v(const PfsMap& map, std::uint32_t vehicle_id, const V2vSharedPose& shared,
                       const V2vEncodeOptions& options, std::vector<std::uint8_t>& out,
                       V2vEncodeReport* report) {
  try {
    return v2v_detail::encode_impl(map, vehicle_id, shared, options, out, report);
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

}  // namespace pfs
