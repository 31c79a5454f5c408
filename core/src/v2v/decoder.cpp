// V2V decoder (docs/v2v-format.md): checks the frame (size, magic, version, CRC), then reads the
// header and the body with the field widths of format.hpp's table, the readers mirroring the
// writers of bitstream.cpp. Every value read is range-checked before it is used, so no input
// makes it overflow, read out of bounds or return a map the encoder could not have written.
#include "pfs/v2v_codec.hpp"

#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string_view>

#include "bits.hpp"
#include "format.hpp"

namespace pfs::v2v_detail {
namespace {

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
}  // namespace pfs::v2v_detail

namespace pfs {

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

V2vDecodeResult decode_v2v(std::span<const std::uint8_t> bytes, PfsMap& out, V2vHeader& header) {
  v2v_detail::clear_map(out);
  header = V2vHeader{};
  using v2v_detail::fail;
  if (bytes.size() < kV2vMinBytes) return fail(V2vDecodeError::kTooShort, "shorter than 20 bytes");
  if ((bytes[0] >> 4) != kV2vMagic) return fail(V2vDecodeError::kBadMagic, "first byte is not 0xB_");
  if ((bytes[0] & 0x0Fu) != kV2vVersion)
    return fail(V2vDecodeError::kUnsupportedVersion, v2v_detail::kOtherVersion[bytes[0] & 0x0Fu]);
  const std::size_t size = bytes.size();
  const std::uint16_t crc = v2v_detail::crc16(bytes.first(size - kV2vCrcBytes));
  const auto stored = static_cast<std::uint16_t>((bytes[size - 2] << 8) | bytes[size - 1]);
  if (crc != stored) return fail(V2vDecodeError::kCrcMismatch, "CRC-16 mismatch");

  v2v_detail::BitReader reader(
      bytes.subspan(kV2vFixedBytes, size - kV2vFixedBytes - kV2vCrcBytes));
  V2vHeader h;
  const V2vDecodeResult head = v2v_detail::decode_header(reader, h);
  if (!head.ok()) return head;
  const V2vDecodeResult body = v2v_detail::decode_body(reader, h, out);
  if (!body.ok()) {
    v2v_detail::clear_map(out);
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
