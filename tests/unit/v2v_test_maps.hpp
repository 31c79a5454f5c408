// Realistic random PFS maps for the V2V codec's tests and benchmark: star-shaped boundaries
// (random Fourier radius) and road junctions (long straight sides, sharp corners), 70 control
// points, 5 primitives, attributes in long runs, reference poses up to +-20 km.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "pfs/pfs_map.hpp"

namespace pfs::v2v_test {

// Attributes in a few long runs, as the extractor's attribution produces them.
inline void random_attributes(std::mt19937_64& rng, PfsMap& map) {
  const std::size_t n = map.control_points.size();
  map.attributes.assign(n, BoundaryAttribute::kObstacle);
  std::uniform_int_distribution<int> runs_dist(1, 8);
  std::uniform_int_distribution<std::size_t> pos_dist(0, n - 1);
  std::vector<bool> toggle(n, false);
  const int runs = runs_dist(rng);
  for (int r = 1; r < runs; ++r) toggle[pos_dist(rng)] = true;
  auto value = static_cast<std::uint8_t>(rng() & 1u);
  for (std::size_t i = 0; i < n; ++i) {
    if (toggle[i]) value ^= 1u;
    map.attributes[i] = static_cast<BoundaryAttribute>(value);
  }
}

inline void random_primitives(std::mt19937_64& rng, PfsMap& map, int count) {
  std::uniform_real_distribution<double> c(-40.0, 40.0), yaw(-M_PI, M_PI);
  std::uniform_real_distribution<double> radius(0.3, 3.0), length(1.0, 6.0), width(0.5, 3.0);
  map.primitives.clear();
  for (int j = 0; j < count; ++j) {
    const Vec2 center(c(rng), c(rng));
    if (rng() & 1u)
      map.primitives.push_back(Primitive::circle(center, radius(rng)));
    else
      map.primitives.push_back(Primitive::rectangle(center, length(rng), width(rng), yaw(rng)));
  }
}

inline void random_header(std::mt19937_64& rng, PfsMap& map) {
  std::uniform_real_distribution<double> world(-20000.0, 20000.0), yaw(-M_PI, M_PI);
  map.map_pose_in_world = Pose2{world(rng), world(rng), yaw(rng)};
  map.stamp_ns = static_cast<StampNs>(1'700'000'000'000'000'000LL + (rng() % 1'000'000'000'000LL));
  map.degree = 2;
}

/// How control points are spread along the boundary.
enum class Spacing {
  kParameter,  ///< uniform in the curve's own parameter (angle, for star shapes)
  kArcLength,  ///< uniform in arc length
  kVarying,    ///< arc length with a density varying 1:9 along the curve
  kCurvature,  ///< like the extractor: 40 % of the points by turning angle, 60 % by arc length
};

/// Resamples a dense closed polyline into `n` points spread as `spacing` says, plus noise.
inline void resample(const std::vector<Vec2>& dense, Spacing spacing, int n, double noise_m,
                     std::mt19937_64& rng, std::vector<Vec2>& out) {
  const std::size_t m = dense.size();
  std::uniform_real_distribution<double> phase(0, 2 * M_PI);
  std::normal_distribution<double> noise(0.0, noise_m);
  const double density_phase = phase(rng);
  std::vector<double> seg(m), turn(m);
  double total_len = 0, total_turn = 0;
  constexpr std::size_t kSmooth = 5;  // tangent over +-5 dense samples (~0.5 m), like the extractor's
  for (std::size_t i = 0; i < m; ++i) {
    seg[i] = (dense[(i + 1) % m] - dense[i]).norm();
    const Vec2 t0 = dense[i] - dense[(i + m - kSmooth) % m];
    const Vec2 t1 = dense[(i + kSmooth) % m] - dense[i];
    turn[i] = std::abs(std::atan2(t0.x() * t1.y() - t0.y() * t1.x(), t0.dot(t1)));
    total_len += seg[i];
    total_turn += turn[i];
  }
  std::vector<double> weight(m + 1, 0.0);
  for (std::size_t i = 0; i < m; ++i) {
    double w = 1.0;
    switch (spacing) {
      case Spacing::kParameter: w = 1.0; break;
      case Spacing::kArcLength: w = seg[i]; break;
      case Spacing::kVarying:
        w = seg[i] * (1.0 + 0.8 * std::sin(3.0 * 2 * M_PI * static_cast<double>(i) / static_cast<double>(m) + density_phase));
        break;
      case Spacing::kCurvature: w = 0.6 * seg[i] / total_len + 0.4 * turn[i] / std::max(total_turn, 1e-9); break;
    }
    weight[i + 1] = weight[i] + w;
  }
  out.clear();
  for (int j = 0; j < n; ++j) {
    const double target = weight[m] * j / n;
    const auto it = std::upper_bound(weight.begin(), weight.end(), target);
    const auto i = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, (it - weight.begin()) - 1));
    out.push_back(dense[i % m] + Vec2(noise(rng), noise(rng)));
  }
}

// Star-shaped boundary: radius r(theta) = r0 * (1 + sum a_k cos(k theta + phi_k)) in [5, 40] m
// around a centre offset from the map origin, with positional noise like a fitted grid boundary.
inline PfsMap star_map(std::mt19937_64& rng, Spacing spacing, double noise_m) {
  std::uniform_real_distribution<double> r0_dist(10.0, 30.0), amp(-0.3, 0.3), phase(0, 2 * M_PI);
  std::uniform_real_distribution<double> off(-10.0, 10.0);
  const double r0 = r0_dist(rng);
  std::array<double, 7> a{}, phi{};
  for (int k = 1; k < 7; ++k) a[k] = amp(rng) / k, phi[k] = phase(rng);
  const auto radius = [&](double t) {
    double r = 1.0;
    for (int k = 1; k < 7; ++k) r += a[k] * std::cos(k * t + phi[k]);
    return std::clamp(r0 * r, 5.0, 40.0);
  };
  const Vec2 centre(off(rng), off(rng));
  constexpr int kDense = 1000;
  std::vector<Vec2> dense(kDense);
  const double t0 = phase(rng);
  for (int i = 0; i < kDense; ++i) {
    const double t = t0 + 2 * M_PI * i / kDense;
    dense[i] = centre + radius(t) * Vec2(std::cos(t), std::sin(t));
  }
  PfsMap map;
  random_header(rng, map);
  resample(dense, spacing, 70, noise_m, rng, map.control_points);
  random_attributes(rng, map);
  random_primitives(rng, map, 5);
  return map;
}

// Road-like boundary: a junction polygon (cross, T, L, straight road: arms of random length,
// some absent) with long straight sides and sharp corners, rotated and offset, with noise.
inline PfsMap road_map(std::mt19937_64& rng, Spacing spacing, double noise_m) {
  std::uniform_real_distribution<double> arm(5.0, 40.0), width(6.0, 16.0), rot(-M_PI, M_PI);
  std::uniform_real_distribution<double> off(-5.0, 5.0), u01(0.0, 1.0);
  const double h = width(rng) / 2, v = width(rng) / 2;
  double e = arm(rng), nn = arm(rng), w = arm(rng), s = arm(rng);
  if (u01(rng) < 0.3) nn = h;  // T-junction / straight road: an arm missing
  if (u01(rng) < 0.3) s = h;
  e = std::max(e, v), w = std::max(w, v), nn = std::max(nn, h), s = std::max(s, h);
  const std::vector<Vec2> poly = {{e, -h}, {e, h},   {v, h},   {v, nn},  {-v, nn}, {-v, h},
                                  {-w, h}, {-w, -h}, {-v, -h}, {-v, -s}, {v, -s},  {v, -h}};
  const double yaw = rot(rng), c = std::cos(yaw), sn = std::sin(yaw);
  const Vec2 o(off(rng), off(rng));
  // Dense polyline every ~10 cm, starting at a random place on the perimeter.
  std::vector<Vec2> dense;
  const std::size_t start = static_cast<std::size_t>(rng() % poly.size());
  for (std::size_t k = 0; k < poly.size(); ++k) {
    const Vec2 a = poly[(start + k) % poly.size()], b = poly[(start + k + 1) % poly.size()];
    const int steps = std::max(1, static_cast<int>((b - a).norm() / 0.1));
    for (int i = 0; i < steps; ++i) {
      const Vec2 p = a + (b - a) * (static_cast<double>(i) / steps);
      dense.push_back(Vec2(c * p.x() - sn * p.y(), sn * p.x() + c * p.y()) + o);
    }
  }
  PfsMap map;
  random_header(rng, map);
  resample(dense, spacing, 70, noise_m, rng, map.control_points);
  random_attributes(rng, map);
  random_primitives(rng, map, 5);
  return map;
}

// Overwrites n bits at bit position pos (MSB first), as the codec's bit stream lays them out.
inline void set_bits(std::vector<std::uint8_t>& b, std::size_t pos, int n, std::uint64_t v) {
  for (int i = n - 1; i >= 0; --i, ++pos) {
    const auto mask = static_cast<std::uint8_t>(0x80u >> (pos & 7));
    if ((v >> i) & 1u)
      b[pos >> 3] = static_cast<std::uint8_t>(b[pos >> 3] | mask);
    else
      b[pos >> 3] = static_cast<std::uint8_t>(b[pos >> 3] & ~mask);
  }
}

// Rewrites a sample's CRC after a test changed its bytes.
inline void fix_crc(std::vector<std::uint8_t>& b) {
  if (b.size() < 2) return;
  // CRC-16/CCITT-FALSE, computed independently of the codec's table.
  unsigned crc = 0xFFFF;
  for (std::size_t i = 0; i + 2 < b.size(); ++i) {
    crc ^= static_cast<unsigned>(b[i]) << 8;
    for (int k = 0; k < 8; ++k) crc = (crc & 0x8000u) ? ((crc << 1) ^ 0x1021u) & 0xFFFFu : (crc << 1) & 0xFFFFu;
  }
  b[b.size() - 2] = static_cast<std::uint8_t>(crc >> 8);
  b[b.size() - 1] = static_cast<std::uint8_t>(crc & 0xFF);
}

}  // namespace pfs::v2v_test
