// A corpus of REAL extractor output for the V2V codec's tests and benchmark: pfs::Extractor run on
// windows of the Willow Garage SLAM map (office rooms and corridors, a robot-sized disc) and on
// synthetic-city grids (blocks, parked cars, posts; clean and with sensor noise), each map moved
// into the ego (map) frame as pfsd publishes it. Unlike the random test maps
// (v2v_test_maps.hpp) these carry the extractor's own jaggedness: control points that follow
// cell staircases, close pairs at corners, keyhole cuts around absorbed objects.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "extract_test_grids.hpp"
#include "pfs/extract/extractor.hpp"
#include "pfs/pfs_map.hpp"

namespace pfs::v2v_test {

struct RealMap {
  std::string name;
  PfsMap map;  ///< in the ego frame; map_pose_in_world = the ego pose in the grid's frame
};

namespace detail {

inline void add_extracted(Extractor& ex, const testgrids::TestGrid& g, const Pose2& ego,
                          const std::string& name, std::vector<RealMap>& out) {
  int c = 0, r = 0;
  if (!g.cell_of(ego.position(), c, r) || g.p[static_cast<std::size_t>(r) * g.width + c] < 0.9f)
    return;  // the vehicle must stand on a free cell
  const ExtractionResult& res = ex.extract(g.view(), ego);
  if (!res.segment_found || res.map.control_points.empty()) return;
  RealMap m;
  m.name = name;
  m.map = transformed(res.map, ego.inverse());
  m.map.map_pose_in_world = ego;
  m.map.stamp_ns = 1'700'000'000'000'000'000LL + static_cast<StampNs>(out.size()) * 66'666'667LL;
  out.push_back(std::move(m));
}

}  // namespace detail

/// Willow windows (24 m x 24 m around poses on a 4 m lattice over the office) and city grids
/// (4 layouts x 3 poses, clean and with 5 % noisy cells). Deterministic; about 1 s to build.
/// `willow_stride` > 1 keeps every n-th Willow window only (sanitizer builds run ~10x slower).
inline std::vector<RealMap> real_extractor_maps(int willow_stride = 1) {
  std::vector<RealMap> out;
  {
    const testgrids::TestGrid willow = testgrids::load_trinary_pgm(
        std::string(PFS_FIXTURE_DIR) + "/willow/willow-2010-02-18-0.10.pgm", 0.10, Vec2(0, 0),
        0.65, 0.196);
    ExtractorOptions o;
    o.tracking = false;
    o.vehicle_radius_m = 0.3;  // a robot in an office, not a car
    Extractor ex(o);
    int k = 0;
    for (double y = 6.0; y <= 56.0; y += 4.0) {
      for (double x = 6.0; x <= 52.0; x += 4.0) {
        const double yaw = 0.7 * (k % 9);
        if (k++ % willow_stride != 0) continue;
        const int c0 = std::max(0, static_cast<int>((x - 12) / 0.1));
        const int r0 = std::max(0, static_cast<int>((y - 12) / 0.1));
        const int c1 = std::min(willow.width, static_cast<int>((x + 12) / 0.1));
        const int r1 = std::min(willow.height, static_cast<int>((y + 12) / 0.1));
        testgrids::TestGrid g(c1 - c0, r1 - r0, 0.1, Vec2(c0 * 0.1, r0 * 0.1));
        for (int r = r0; r < r1; ++r)
          for (int c = c0; c < c1; ++c)
            g.at(c - c0, r - r0) = willow.p[static_cast<std::size_t>(r) * willow.width + c];
        char name[64];
        std::snprintf(name, sizeof name, "willow (%.0f, %.0f)", x, y);
        detail::add_extracted(ex, g, Pose2{x, y, yaw}, name, out);
      }
    }
  }
  {
    ExtractorOptions o;
    o.tracking = false;
    Extractor ex(o);
    unsigned seed = 1;
    for (double block : {20.0, 28.0}) {
      for (double street : {8.0, 12.0}) {
        for (const bool noisy : {false, true}) {
          testgrids::TestGrid g = testgrids::city_grid(block, street, 0.0, seed++);
          if (noisy) g.noise(0.05, seed);
          const double pitch = block + street;
          const Pose2 poses[] = {{0.0, -10.0, M_PI / 2}, {0.5 * pitch - 10.0, 0.0, 0.0},
                                 {0.0, 0.5 * pitch, 2.5}};
          int j = 0;
          for (const Pose2& ego : poses) {
            char name[80];
            std::snprintf(name, sizeof name, "city block %.0f street %.0f%s pose %d", block,
                          street, noisy ? " noisy" : "", j++);
            detail::add_extracted(ex, g, ego, name, out);
          }
        }
      }
    }
  }
  return out;
}

}  // namespace pfs::v2v_test
