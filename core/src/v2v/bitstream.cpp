// The V2V bit stream's writers and the parameter search (bitstream.hpp).
#include "bitstream.hpp"

#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>

namespace pfs::v2v_detail {
namespace {

// The two code values of control point i >= 1 (first coded axis, then the other).
void residuals(const Quantised& q, int mode, bool couple, std::size_t i, std::uint64_t& u1,
               std::uint64_t& u2) {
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
  const int len = bit_len(u);
  s.put(static_cast<std::uint64_t>(len), field::kLength);
  s.put(u, len);
}

}  // namespace

template <class Sink>
void put_header(Sink& s, std::uint32_t vehicle_id, StampNs stamp_ns, const Pose2& pose,
                const V2vSharedPose& shared, std::int64_t step_code) {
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

template <class Sink>
void put_body(Sink& s, const Quantised& q, int degree, const Params& p) {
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

template void put_header(BitCounter&, std::uint32_t, StampNs, const Pose2&, const V2vSharedPose&,
                         std::int64_t);
template void put_header(BitWriter&, std::uint32_t, StampNs, const Pose2&, const V2vSharedPose&,
                         std::int64_t);
template void put_body(BitCounter&, const Quantised&, int, const Params&);
template void put_body(BitWriter&, const Quantised&, int, const Params&);

Params choose_params(const Quantised& q, bool quick) {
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
      sum += static_cast<std::size_t>(bit_len(u1) + bit_len(u2));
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
    const int k_est = head_count > 0 ? bit_len(head_sum / head_count) : 0;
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

}  // namespace pfs::v2v_detail
