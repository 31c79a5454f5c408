// Synthetic occupancy grids with known answers for the extraction tests and benchmark.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "pfs/grid_view.hpp"

namespace pfs::testgrids {

inline constexpr float kFree = 1.0f, kOcc = 0.0f, kUnknown = 0.5f;

struct TestGrid {
  int width = 0, height = 0;
  double res = 0.16;
  Vec2 origin = Vec2::Zero();
  std::vector<float> p;

  TestGrid(int w, int h, double resolution, Vec2 o, float fill = kUnknown)
      : width(w), height(h), res(resolution), origin(o),
        p(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), fill) {}

  GridView view() const {
    GridView g;
    g.free_probability = p.data();
    g.width = width;
    g.height = height;
    g.stride = width;
    g.resolution_m = res;
    g.origin_m = origin;
    return g;
  }
  float& at(int c, int r) { return p[static_cast<std::size_t>(r) * width + c]; }
  Vec2 center(int c, int r) const { return origin + Vec2((c + 0.5) * res, (r + 0.5) * res); }
  bool cell_of(const Vec2& q, int& c, int& r) const {
    c = static_cast<int>(std::floor((q.x() - origin.x()) / res));
    r = static_cast<int>(std::floor((q.y() - origin.y()) / res));
    return c >= 0 && r >= 0 && c < width && r < height;
  }
  template <class Pred>
  void paint(float v, Pred&& inside) {
    for (int r = 0; r < height; ++r)
      for (int c = 0; c < width; ++c)
        if (inside(center(c, r))) at(c, r) = v;
  }
  void rect(double x0, double y0, double x1, double y1, float v) {
    paint(v, [&](const Vec2& q) { return q.x() >= x0 && q.x() < x1 && q.y() >= y0 && q.y() < y1; });
  }
  void disc(double cx, double cy, double radius, float v) {
    paint(v, [&](const Vec2& q) { return std::hypot(q.x() - cx, q.y() - cy) <= radius; });
  }
  void rotated_rect(double cx, double cy, double length, double width_m, double yaw, float v) {
    const double c = std::cos(yaw), s = std::sin(yaw);
    paint(v, [&](const Vec2& q) {
      const double dx = q.x() - cx, dy = q.y() - cy;
      return std::abs(c * dx + s * dy) <= 0.5 * length && std::abs(-s * dx + c * dy) <= 0.5 * width_m;
    });
  }
  /// Flips a fraction of cells to random probabilities (sensor noise), seeded.
  void noise(double fraction, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (float& v : p)
      if (u(rng) < fraction) v = static_cast<float>(u(rng));
  }
};

/// A city: an 80 m x 80 m grid (0.16 m) of rectangular blocks (occupied, with a rim of unknown
/// cells as building interiors are never observed) separated by free streets, some blocks
/// slightly rotated, plus parked cars along the kerbs and a few posts, all seen from the street.
/// Blocks of `block_m` with streets of `street_m`; `shift_m` moves the block pattern.
/// `car_gap_m` is the free space between a block and its parked cars (a sidewalk): below the
/// vehicle width the cars merge with the block into one object, above they are objects of
/// their own.
/// `grid_yaw_rad` rotates the whole street pattern about the grid centre; `cars` = false leaves
/// the kerbs empty.
/// Open ground with buildings standing in it (a campus, a business park): 80 m x 80 m at
/// 0.16 m, free everywhere up to the grid edge but for `buildings` oriented blocks of 8-26 m x
/// 6-18 m (0.5 m occupied walls, unknown inside; some with a wing, so L-shaped; they may
/// overlap into one complex) kept 4 m clear of the ego pose (0, -10), and six posts / trees.
/// The reference (a least-squares fit with five circles) scores about 0.89 on these,
/// close to the 0.88 the issue quotes for its real outdoor grids (docs/extraction.md).
inline TestGrid campus_grid(int buildings, unsigned seed) {
  TestGrid g(500, 500, 0.16, Vec2(-40, -40), kFree);
  std::mt19937 rng(seed * 17u + static_cast<unsigned>(buildings));
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int placed = 0;
  for (int tries = 0; placed < buildings && tries < 200; ++tries) {
    const double cx = -34 + 68 * u(rng), cy = -34 + 68 * u(rng);
    const double length = 8 + 18 * u(rng), width = 6 + 12 * u(rng), yaw = u(rng) * M_PI;
    if (std::hypot(cx, cy + 10) < std::max(length, width) / 2 + 4) continue;
    g.rotated_rect(cx, cy, length, width, yaw, kOcc);
    g.rotated_rect(cx, cy, length - 1.0, width - 1.0, yaw, kUnknown);
    if (u(rng) < 0.4) {  // a wing across one end
      const double ex = cx + std::cos(yaw) * length / 2, ey = cy + std::sin(yaw) * length / 2;
      g.rotated_rect(ex, ey, width, width * 0.8, yaw + M_PI / 2, kOcc);
      g.rotated_rect(ex, ey, width - 1.0, width * 0.8 - 1.0, yaw + M_PI / 2, kUnknown);
    }
    ++placed;
  }
  for (int k = 0; k < 6; ++k) g.disc(-36 + 72 * u(rng), -36 + 72 * u(rng), 0.3 + 0.4 * u(rng), kOcc);
  return g;
}

/// Open ground with buildings as a laser SLAM map shows it: the campus_grid world (solid
/// buildings, some L-shaped, `trees` trees of 0.3-0.9 m radius, eight parked cars) scanned by a
/// 360-degree laser of `range_m` from poses every 1.5 m along a driven path (a loop 28 m from
/// the grid centre, a spine through the ego pose (0, -10) and a cross street), 720 beams. A cell
/// is occupied when beams ended in it at least a quarter as often as they passed through it,
/// free when only passed, unknown when never reached: building interiors, shadows behind
/// buildings and trees, the ground beyond the range and between far beams stay unknown, walls
/// are ragged where beams graze them. The closest test set to a real outdoor grid that the repo
/// can make (docs/extraction.md, "Scanned open ground").
inline TestGrid scanned_campus_grid(int buildings, unsigned seed, int trees = 25,
                                    double range_m = 30.0) {
  constexpr int n = 500;
  constexpr double res = 0.16;
  const Vec2 origin(-40, -40);
  TestGrid world(n, n, res, origin, kFree);  // the true world: buildings, trees, cars occupied
  std::mt19937 rng(seed * 31u + static_cast<unsigned>(buildings));
  std::uniform_real_distribution<double> u(0.0, 1.0);
  struct Seg {
    Vec2 a, b;
  };
  const double cross_a = 4 + 8 * u(rng), cross_b = 4 + 8 * u(rng);
  const std::vector<Seg> path = {{{-28, -28}, {28, -28}},    {{28, -28}, {28, 28}},
                                 {{28, 28}, {-28, 28}},      {{-28, 28}, {-28, -28}},
                                 {{0, -28}, {0, 28}},        {{-28, cross_a}, {28, cross_b}}};
  auto near_path = [&](const Vec2& q, double margin_m) {
    for (const Seg& sg : path) {
      const Vec2 d = sg.b - sg.a;
      const double t = std::clamp((q - sg.a).dot(d) / d.squaredNorm(), 0.0, 1.0);
      if ((q - sg.a - t * d).norm() < margin_m) return true;
    }
    return false;
  };
  auto box_clear = [&](double cx, double cy, double length, double width, double yaw) {
    const double cs = std::cos(yaw), sn = std::sin(yaw);
    for (int i = 0; i <= 20; ++i)
      for (int j = 0; j <= 20; ++j) {
        const double a = (i / 20.0 - 0.5) * length, b = (j / 20.0 - 0.5) * width;
        if (near_path(Vec2(cx + cs * a - sn * b, cy + sn * a + cs * b), 4.0)) return false;
      }
    return true;
  };
  int placed = 0;
  for (int tries = 0; placed < buildings && tries < 400; ++tries) {
    const double cx = -36 + 72 * u(rng), cy = -36 + 72 * u(rng);
    const double length = 8 + 18 * u(rng), width = 6 + 12 * u(rng), yaw = u(rng) * M_PI;
    if (!box_clear(cx, cy, length, width, yaw)) continue;
    bool wing = u(rng) < 0.4;
    const double ex = cx + std::cos(yaw) * length / 2, ey = cy + std::sin(yaw) * length / 2;
    if (wing && !box_clear(ex, ey, width, width * 0.8, yaw + M_PI / 2)) wing = false;
    world.rotated_rect(cx, cy, length, width, yaw, kOcc);
    if (wing) world.rotated_rect(ex, ey, width, width * 0.8, yaw + M_PI / 2, kOcc);
    ++placed;
  }
  for (int k = 0, tries = 0; k < trees && tries < 1000; ++tries) {
    const Vec2 p(-38 + 76 * u(rng), -38 + 76 * u(rng));
    if (near_path(p, 2.5)) continue;
    world.disc(p.x(), p.y(), 0.3 + 0.6 * u(rng), kOcc);
    ++k;
  }
  for (int k = 0; k < 8; ++k) {  // parked cars beside the path
    const Seg& sg = path[rng() % path.size()];
    const double f = u(rng), side = u(rng) < 0.5 ? -1.0 : 1.0;
    const Vec2 d = (sg.b - sg.a).normalized();
    const Vec2 p = sg.a + f * (sg.b - sg.a) + Vec2(-d.y(), d.x()) * (side * 3.2);
    if (near_path(p, 2.4)) continue;
    world.rotated_rect(p.x(), p.y(), 4.2, 1.8, std::atan2(d.y(), d.x()), kOcc);
  }
  std::vector<int> passed(world.p.size(), 0), ended(world.p.size(), 0);
  for (const Seg& sg : path) {
    const double len = (sg.b - sg.a).norm();
    for (double a = 0; a <= len; a += 1.5) {
      const Vec2 p = sg.a + (sg.b - sg.a) * (a / len);
      for (int beam = 0; beam < 720; ++beam) {
        const double th = beam * M_PI / 360, cs = std::cos(th), sn = std::sin(th);
        for (double rr = 0; rr < range_m; rr += 0.08) {
          const int c = static_cast<int>(std::floor((p.x() + cs * rr - origin.x()) / res));
          const int r = static_cast<int>(std::floor((p.y() + sn * rr - origin.y()) / res));
          if (c < 0 || r < 0 || c >= n || r >= n) break;
          const std::size_t i = static_cast<std::size_t>(r) * n + static_cast<std::size_t>(c);
          if (world.p[i] == kOcc) {
            ++ended[i];
            break;
          }
          ++passed[i];
        }
      }
    }
  }
  TestGrid g(n, n, res, origin, kUnknown);
  for (std::size_t i = 0; i < world.p.size(); ++i) {
    if (ended[i] > 0 && ended[i] * 4 >= passed[i]) g.p[i] = kOcc;
    else if (passed[i] > 0) g.p[i] = kFree;
  }
  return g;
}

inline TestGrid city_grid(double block_m = 24.0, double street_m = 10.0, double shift_m = 0.0,
                          unsigned seed = 1, double res = 0.16, int cells = 500,
                          double car_gap_m = 0.3, double grid_yaw_rad = 0.0, bool cars = true) {
  TestGrid g(cells, cells, res, Vec2(-0.5 * cells * res, -0.5 * cells * res), kFree);
  const double pitch = block_m + street_m;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double half = 0.5 * cells * res;
  const double gc = std::cos(grid_yaw_rad), gs = std::sin(grid_yaw_rad);
  for (int i = -4; i <= 4; ++i) {
    for (int j = -4; j <= 4; ++j) {
      const double px = i * pitch + 0.5 * pitch + shift_m, py = j * pitch + 0.5 * pitch;
      const double cx = gc * px - gs * py, cy = gs * px + gc * py;
      if (std::abs(cx) > half + pitch || std::abs(cy) > half + pitch) continue;
      const double yaw = grid_yaw_rad + 0.06 * u(rng);
      const double bl = block_m * (1.0 + 0.08 * u(rng)), bw = block_m * (1.0 + 0.08 * u(rng));
      g.rotated_rect(cx, cy, bl, bw, yaw, kOcc);
      g.rotated_rect(cx, cy, bl - 2.0, bw - 2.0, yaw, kUnknown);
      // parked cars along one side of the block
      const double c = std::cos(yaw), s = std::sin(yaw);
      for (int k = -2; k <= 2 && cars; k += 2) {
        if (u(rng) < -0.3) continue;
        const double along = k * 0.2 * bl, off = 0.5 * bw + car_gap_m + 0.9;
        g.rotated_rect(cx + c * along - s * off, cy + s * along + c * off, 4.2, 1.8, yaw, kOcc);
      }
    }
  }
  // a few posts in the streets (objects surrounded by free space)
  for (int k = 0; k < 4; ++k) {
    const double px = (k - 1.5) * pitch + shift_m, py = 0.5 * street_m * u(rng) * 0.3;
    g.disc(gc * px - gs * py, gs * px + gc * py, 0.35, kOcc);
  }
  return g;
}

/// Reads a binary PGM (P5, 8 bit) and converts it as ROS map_server's trinary mode does, with
/// the image's top row becoming the grid's last row.
inline TestGrid load_trinary_pgm(const std::string& path, double res, Vec2 origin,
                                 double occupied_thresh, double free_thresh) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::string magic;
  in >> magic;
  if (magic != "P5") throw std::runtime_error("not a binary PGM: " + path);
  auto next_int = [&]() {
    int v = 0;
    while (true) {
      in >> std::ws;
      if (in.peek() == '#') {
        std::string line;
        std::getline(in, line);
        continue;
      }
      in >> v;
      return v;
    }
  };
  const int w = next_int(), h = next_int(), maxv = next_int();
  in.get();
  if (w <= 0 || h <= 0 || maxv != 255) throw std::runtime_error("unsupported PGM: " + path);
  std::vector<unsigned char> px(static_cast<std::size_t>(w) * h);
  in.read(reinterpret_cast<char*>(px.data()), static_cast<std::streamsize>(px.size()));
  TestGrid g(w, h, res, origin);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      const double occ = (255.0 - px[static_cast<std::size_t>(h - 1 - r) * w + c]) / 255.0;
      g.at(c, r) = occ > occupied_thresh ? kOcc : (occ < free_thresh ? kFree : kUnknown);
    }
  }
  return g;
}

}  // namespace pfs::testgrids
