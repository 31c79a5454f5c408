// V2V codec: a compact, self-contained byte string for one PFS map, small enough for CAN and
// vehicle-to-vehicle links (at most 188 bytes, so the DDS sample around it stays within 200).
// What is bounded is what a reader takes from the map: the decoded boundary CURVE and the
// primitives' outlines stay within max_error_m (1.9 cm) of the original whenever the report says
// error_within_target; control points are a means to that, and when a jagged map needs a coarser
// lattice they are chosen so that their errors cancel along the curve. The exact layout, the
// quantisation, the search and the measured sizes are in docs/v2v-format.md.
//
// A sample needs no earlier sample to be decoded (no temporal prediction), so a lost or
// reordered datagram costs one map, never a chain of them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "pfs/geo.hpp"
#include "pfs/pfs_map.hpp"
#include "pfs/types.hpp"

namespace pfs {

/// First byte of every sample: magic in the high nibble, format version in the low one.
inline constexpr std::uint8_t kV2vMagic = 0xB;
/// The only version this decoder knows. 5: the reference pose is the map frame's pose in the
/// shared frame (WGS84 and a heading, with confidence classes) or, flagged, the sender's
/// odometry pose; 4 carried the odometry pose only.
inline constexpr std::uint8_t kV2vVersion = 5;
inline constexpr std::uint8_t kV2vFormatByte = (kV2vMagic << 4) | kV2vVersion;  ///< 0xB5
inline constexpr std::size_t kV2vMaxControlPoints = 255;  ///< 8-bit count field
inline constexpr std::size_t kV2vMaxPrimitives = 255;     ///< 8-bit count field
inline constexpr int kV2vMinDegree = 1;
inline constexpr int kV2vMaxDegree = 7;  ///< 3-bit field
/// Lattice steps (control points' and primitives') are carried as an 8-bit code, monotone and
/// non-linear (docs/v2v-format.md, step codes): codes 1..192 are 1..192 mm exactly (every fine
/// step, the default 33 mm included, stays exact); codes 193..255 grow in groups of 12 with
/// increments of 8, 16, 32, 64, 128 and 256 mm (2.8-8 % per code) up to 3936 mm, so that even a
/// map of 70 random control points in an 80 m x 80 m box, with 5 primitives and the largest
/// header, fits 188 bytes (measured: docs/v2v-format.md, pathological maps). Code 0 is invalid.
inline constexpr double kV2vStepUnit_m = 1e-3;
inline constexpr int kV2vMaxStepCode = 255;
inline constexpr int kV2vExactStepCodes = 192;  ///< codes 1..192 = 1..192 mm
inline constexpr int kV2vStepGroupCodes = 12;  ///< codes per increment above 192 mm

/// Step of a code in whole millimetres: 1..192 -> 1..192 mm; above, with g = (code - 193) / 12
/// and k = (code - 193) % 12 + 1: 192 + 96 (2^g - 1) + 8 k 2^g mm (200, 208, .. 288, 304, ..
/// 480, 512, .. 864, 928, .. 1632, 1760, .. 3168, 3424, 3680, 3936). 0 outside 1..255.
constexpr int v2v_step_mm_of_code(int code) {
  if (code < 1 || code > kV2vMaxStepCode) return 0;
  if (code <= kV2vExactStepCodes) return code;
  const int g = (code - kV2vExactStepCodes - 1) / kV2vStepGroupCodes;
  const int k = (code - kV2vExactStepCodes - 1) % kV2vStepGroupCodes + 1;
  return kV2vExactStepCodes + 8 * kV2vStepGroupCodes * ((1 << g) - 1) + 8 * k * (1 << g);
}
/// The code's step in metres (0 for an invalid code).
constexpr double v2v_step_of_code(int code) {
  return static_cast<double>(v2v_step_mm_of_code(code)) * kV2vStepUnit_m;
}
/// The code whose step is nearest to `step_m` (ties: the finer one), clamped to 1..255; a
/// non-finite value gives 1. v2v_step_code_of(v2v_step_of_code(c)) == c for every code.
int v2v_step_code_of(double step_m);

inline constexpr double kV2vMinStep_m = v2v_step_of_code(1);                ///< 1 mm
inline constexpr double kV2vMaxStep_m = v2v_step_of_code(kV2vMaxStepCode);  ///< 3.936 m
/// Largest map-frame coordinate or primitive size (after quantisation) a sample can carry.
inline constexpr double kV2vMaxLocalCoordinate_m = 100000.0;
/// The reference pose position is carried in millimetres (within the int32 range).
inline constexpr double kV2vPoseUnit_m = 1e-3;
/// Byte-aligned part: the format byte; everything else (header included) is one bit stream,
/// followed by a CRC-16.
inline constexpr std::size_t kV2vFixedBytes = 1;
inline constexpr std::size_t kV2vCrcBytes = 2;
/// Smallest valid sample: an empty map with vehicle id 0 at the odometry origin (113 header bits
/// + 19 bits of counts -> 17 bytes): 20 bytes.
inline constexpr std::size_t kV2vMinBytes = kV2vFixedBytes + 17 + kV2vCrcBytes;
/// Rectangle yaw is carried in kV2vMinYawBits..kV2vMaxYawBits bits over [-pi, pi) (chosen per
/// sample so that long rectangles keep their corners): |error| <= pi / 2^bits. The reference
/// pose's yaw in 22 bits: |error| <= pi / 2^22.
inline constexpr int kV2vMinYawBits = 8;
inline constexpr int kV2vMaxYawBits = 23;  ///< 4-bit field: bits - 8
/// Default target of the decoded curve and primitive error in the map frame (at least the
/// 3.3 cm step's nearest-point bound, 1.905 cm, so a map that fits there is within it): with the reference
/// pose's own quantisation (0.71 mm + r * 7.5e-7) within 2 cm in the world frame for r <= 100 m.
inline constexpr double kV2vDefaultMaxError_m = 0.0191;
/// Unit of the achieved-error field of a sample (8 bits: up to 255 mm).
inline constexpr double kV2vErrorUnit_m = 1e-3;
/// The payload budget of one rt/pfs/v2v sample: 200 bytes of serialised CDR minus the envelope's
/// 12 (encapsulation, key, sequence length; docs/topics.md).
inline constexpr std::size_t kV2vDefaultMaxBytes = 188;

struct V2vEncodeOptions {
  /// Finest lattice constant of the hexagonal lattice that control points are rounded to
  /// (distance between neighbouring lattice points), in the map frame. A map that fits
  /// max_bytes at this step is sent with every control point at its nearest lattice point
  /// (error <= step / sqrt(3), 1.91 cm at the default, so the curve, a convex combination of
  /// control points, is within that too). A map that does not fit is sent at the finest step
  /// that fits (coarsening) with the control points chosen by a search among their nearest
  /// lattice points that minimises the curve's deviation (docs/v2v-format.md). Rounded to the
  /// nearest step code (1 mm up to 192 mm); within [kV2vMinStep_m, kV2vMaxStep_m].
  double position_step_m = 0.033;
  /// Target of the decoded curve's and the primitives' outline error (map frame). Primitives get
  /// their own, finer lattice step and yaw precision, the coarsest that keeps every primitive
  /// within this; the report says whether the curve is within it too. In (0, 0.1] m.
  double max_error_m = kV2vDefaultMaxError_m;
  /// Upper bound on the whole byte string. The encoder never writes more.
  std::size_t max_bytes = kV2vDefaultMaxBytes;
  /// When the map does not fit into max_bytes at position_step_m: true = coarsen the control
  /// points' step (up to max_position_step_m; the step used is in the sample), false = throw.
  bool allow_coarsening = true;
  /// Coarsest step of the coarsening (rounded to the nearest step code). At the default, the
  /// format's limit of 3.936 m, 70 control points and 5 primitives anywhere in an 80 m x 80 m box
  /// fit 188 bytes, random and adversarial ones too (measured: docs/v2v-format.md, pathological
  /// maps), so every extractor map at the default grid is sendable.
  double max_position_step_m = kV2vMaxStep_m;
  /// When the control points are chosen by the curve search instead of rounded to the nearest
  /// lattice point: only when the step had to be coarsened (default; a map that fits keeps every
  /// control point within step / sqrt(3)), always, or never (nearest points at any step).
  enum class CurveSearch : std::uint8_t { kWhenCoarsened, kAlways, kNever };
  CurveSearch curve_search = CurveSearch::kWhenCoarsened;
  /// Fixed primitive step and rectangle yaw bits instead of the automatic choice (0 = automatic;
  /// e.g. to re-encode a decoded sample exactly with the header's values). The step is rounded
  /// to the nearest step code.
  double primitive_step_m = 0.0;
  int yaw_bits = 0;
};

/// What one encode did (optional output of encode_v2v).
struct V2vEncodeReport {
  std::size_t bytes = 0;
  double position_step_m = 0.0;       ///< control points' step actually used (>= the requested one)
  double max_position_error_m = 0.0;  ///< step / sqrt(3): control points' bound when not searched
  bool coarsened = false;             ///< true when the requested step did not fit
  bool curve_searched = false;        ///< control points chosen by the curve search (coarsened)
  int prediction_mode = 0;            ///< control-point predictor chosen (docs/v2v-format.md)
  /// Achieved errors of the decoded map against the input, map frame (exact, not bounds):
  /// the boundary curve's largest parametric deviation max_t |C_decoded(t) - C(t)| (degree 2:
  /// exact per segment; other degrees: the largest control-point error, an upper bound), ...
  double max_curve_error_m = 0.0;
  /// ... the largest control-point error (may exceed step / sqrt(3) when searched), ...
  double max_control_point_error_m = 0.0;
  /// ... and the largest primitive outline error: circles |dc| + |dr|, rectangles the largest
  /// corner displacement (the outline's, since sides are blends of corners).
  double max_primitive_error_m = 0.0;
  double primitive_step_m = 0.0;  ///< primitives' lattice step (0 without primitives)
  int yaw_bits = 0;               ///< bits of a rectangle's yaw (0 without primitives)
  /// max_curve_error_m and max_primitive_error_m both <= options.max_error_m.
  bool error_within_target = false;
};

/// Shared-frame reference: latitude and longitude in 1e-7 degree (ETSI's unit; |error| <= 5.6 mm
/// north, <= 5.6 mm * cos(latitude) east), the heading in 22 bits (|error| <= pi / 2^22 rad),
/// each uncertainty as a 3-bit confidence class whose upper bound the decoder returns.
inline constexpr double kV2vLatLonUnit_deg = 1e-7;
/// Upper bounds of the position classes 0..6 (1-sigma, larger semi-axis) in metres; class 7 is
/// "more, or unknown" (decoded as +infinity).
inline constexpr double kV2vPositionClass_m[7] = {0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0};
/// Upper bounds of the heading classes 0..6 in degrees; class 7 likewise.
inline constexpr double kV2vHeadingClass_deg[7] = {0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0};

/// The map frame's pose in the shared frame (docs/v2v.md, frames).
struct V2vSharedPose {
  /// false: the sender has no shared frame; the sample's reference pose is then the map frame's
  /// pose in the sender's own odometry frame, which no other vehicle can place.
  bool valid = false;
  double latitude_deg = 0.0;
  double longitude_deg = 0.0;
  double heading_rad = 0.0;  ///< of the map frame's x axis, ccw from the local east at that point
  double sigma_position_m = 0.0;   ///< decoded: its class's upper bound (inf = unknown)
  double sigma_heading_rad = 0.0;  ///< decoded: its class's upper bound (inf = unknown)
};

/// The class (0..7) of a position or heading uncertainty: the first whose bound is >= sigma; 7
/// ("unknown") for larger, infinite or NaN values and for 0 or less (an uncertainty not set).
int v2v_position_class(double sigma_m);
int v2v_heading_class(double sigma_rad);
/// A class's upper bound (+inf for class 7).
double v2v_position_of_class(int c);
double v2v_heading_of_class(int c);

/// The shared pose of a map frame at `map_pose_in_enu` in `frame` (heading converted to the local
/// east at that point), with its uncertainties.
V2vSharedPose shared_pose_of(const geo::EnuFrame& frame, const Pose2& map_pose_in_enu,
                             double sigma_position_m, double sigma_heading_rad);
/// The map frame's pose in `frame` (a receiver's own ENU plane). `shared` must be valid.
Pose2 pose_in_enu(const geo::EnuFrame& frame, const V2vSharedPose& shared);

/// The self-contained header of a sample.
struct V2vHeader {
  std::uint8_t version = kV2vVersion;
  std::uint32_t vehicle_id = 0;
  StampNs stamp_ns = 0;
  /// The map frame's pose in the sender's odometry frame; only carried when shared.valid is
  /// false, otherwise zero.
  Pose2 reference_pose_in_world;
  V2vSharedPose shared;           ///< the map frame's pose in the shared frame, when valid
  double position_step_m = 0.0;   ///< control points' lattice step
  double primitive_step_m = 0.0;  ///< primitives' lattice step (0 when there are none)
  int yaw_bits = 0;               ///< rectangle yaw bits (0 when there are no primitives)
  /// The sender's achieved error of this sample: max(curve, primitive outline) in the map frame,
  /// rounded up to 1 mm; 0.255 means 255 mm or more; 0 for an empty map.
  double max_error_m = 0.0;
};

/// Encodes `map` for `vehicle_id` into `out` (resized to the sample; its capacity is reused, so
/// once warmed up nothing is allocated). Returns the number of bytes (= out.size()).
/// Throws std::invalid_argument for a map the format cannot represent (more than 255 control
/// points or primitives, degree outside 1..7, attributes not one per control point, non-finite
/// or negative sizes, |coordinate| > 100 km, |pose position| > 2147 km) or bad options, and
/// std::length_error when the sample cannot be made to fit into options.max_bytes (coarsening
/// off, or still too large at max_position_step_m). `out` is empty after a throw.
std::size_t encode_v2v(const PfsMap& map, std::uint32_t vehicle_id,
                       const V2vEncodeOptions& options, std::vector<std::uint8_t>& out,
                       V2vEncodeReport* report = nullptr);
/// The same with the map frame's pose in the shared frame: when `shared.valid`, the sample
/// carries it instead of map.map_pose_in_world (std::invalid_argument for a latitude outside
/// [-90, 90], a longitude outside [-180, 180] or a non-finite heading).
std::size_t encode_v2v(const PfsMap& map, std::uint32_t vehicle_id, const V2vSharedPose& shared,
                       const V2vEncodeOptions& options, std::vector<std::uint8_t>& out,
                       V2vEncodeReport* report = nullptr);

enum class V2vDecodeError : std::uint8_t {
  kOk = 0,
  kTooShort,            ///< fewer bytes than the smallest sample
  kBadMagic,            ///< high nibble of the first byte is not kV2vMagic
  kUnsupportedVersion,  ///< a version this decoder does not know
  kCrcMismatch,         ///< CRC-16 over the sample does not match: corrupted bytes
  kTruncated,           ///< the bit stream ends before the fields it announces
  kInvalidField,        ///< a field holds a value no encoder writes (degree 0, step 0, ...)
  kOutOfRange,          ///< a decoded coordinate or size beyond the representable range
  kTrailingData,        ///< bytes or non-zero padding bits after the last field
};

std::string_view to_string(V2vDecodeError e);

struct V2vDecodeResult {
  V2vDecodeError error = V2vDecodeError::kOk;
  std::string_view message = "ok";  ///< static text naming the failed check
  bool ok() const { return error == V2vDecodeError::kOk; }
  explicit operator bool() const { return ok(); }
};

/// Decodes any byte string. On success `out` holds the map (map frame coordinates, stamp,
/// map_pose_in_world = the odometry reference pose, zero for a shared-frame sample: place it with
/// pose_in_enu(frame, header.shared)) and `header` the header; on failure `out` is an empty
/// map and the result names the reason. Never reads outside `bytes`; vectors of `out` reuse
/// their capacity (at most 255 elements each).
V2vDecodeResult decode_v2v(std::span<const std::uint8_t> bytes, PfsMap& out, V2vHeader& header);
V2vDecodeResult decode_v2v(std::span<const std::uint8_t> bytes, PfsMap& out,
                           std::uint32_t& vehicle_id);

/// step / sqrt(3): the largest map-frame position error of a point rounded to its nearest
/// lattice point (the covering radius of the hexagonal lattice).
inline double v2v_max_position_error_m(double position_step_m) {
  return 0.57735026918962576 * position_step_m;
}

/// Candidates per control point of the curve search: its nearest lattice points.
inline constexpr int kV2vSearchCandidates = 4;

/// 2 step / sqrt(3): the largest map-frame error of a control point chosen by the curve search
/// (one of its kV2vSearchCandidates nearest lattice points), and of a primitive centre.
inline double v2v_max_searched_error_m(double position_step_m) {
  return 1.1547005383792515 * position_step_m;
}

}  // namespace pfs
