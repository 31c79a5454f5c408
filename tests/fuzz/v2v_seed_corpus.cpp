// Writes the seed corpus of the V2V decoder's fuzz target (tests/fuzz/v2v_decode_fuzz.cpp):
// V2V samples as pfsd sends them, one file each, into the folder given. Generated at test time
// (no binary files in the repository): the empty map, extractor maps of the synthetic campus and
// city grids (sent at the default step, coarsened when they do not fit 188 B), the same maps at a
// coarse step and without primitives, and hand-made maps of every degree the format allows;
// every other one with a shared-frame pose.
//
//   v2v_seed_corpus OUT_DIR     (prints how many samples it wrote)
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "../unit/extract_test_grids.hpp"
#include "pfs/extract/extractor.hpp"
#include "pfs/v2v_codec.hpp"

namespace {

int written = 0;

void write_sample(const std::filesystem::path& dir, const pfs::PfsMap& map,
                  const pfs::V2vEncodeOptions& opt) {
  std::vector<std::uint8_t> bytes;
  try {
    // Every other sample with a shared-frame pose (format 5), the rest with the odometry pose.
    pfs::V2vSharedPose shared;
    shared.valid = written % 2 == 1;
    shared.latitude_deg = 49.01 + 1e-4 * written;
    shared.longitude_deg = 8.41;
    shared.heading_rad = 0.1 * written - 2.0;
    shared.sigma_position_m = 0.4;
    shared.sigma_heading_rad = 0.004;
    pfs::encode_v2v(map, 7u + static_cast<std::uint32_t>(written), shared, opt, bytes);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "v2v_seed_corpus: map %d not encodable (%s), skipped\n", written, e.what());
    return;
  }
  char name[32];
  std::snprintf(name, sizeof name, "seed_%03d", written++);
  std::ofstream(dir / name, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

pfs::PfsMap round_map(int points, int degree, double radius_m, int primitives) {
  pfs::PfsMap m;
  m.stamp_ns = 1'700'000'000'000'000'000 + points;
  m.map_pose_in_world = pfs::Pose2{12.5, -3.25, 0.4};
  m.degree = degree;
  for (int i = 0; i < points; ++i) {
    const double a = 2.0 * M_PI * i / points;
    const double r = radius_m * (1.0 + 0.2 * std::sin(5.0 * a));
    m.control_points.emplace_back(r * std::cos(a), r * std::sin(a));
    m.attributes.push_back(i % 7 < 4 ? pfs::BoundaryAttribute::kObstacle
                                     : pfs::BoundaryAttribute::kUnknown);
  }
  for (int k = 0; k < primitives; ++k) {
    pfs::Primitive p;
    p.kind = k % 2 == 0 ? pfs::Primitive::Kind::kCircle : pfs::Primitive::Kind::kRectangle;
    p.center_m = pfs::Vec2(0.2 * radius_m * std::cos(k), 0.2 * radius_m * std::sin(k));
    p.radius_m = 0.5 + 0.1 * k;
    p.length_m = 4.2;
    p.width_m = 1.8;
    p.yaw_rad = 0.3 * k;
    m.primitives.push_back(p);
  }
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: v2v_seed_corpus OUT_DIR\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  const pfs::V2vEncodeOptions defaults;
  pfs::V2vEncodeOptions coarse = defaults;
  coarse.position_step_m = 0.5;

  write_sample(dir, pfs::PfsMap{}, defaults);
  for (int degree = 1; degree <= 7; ++degree) write_sample(dir, round_map(20 + 5 * degree, degree, 15.0, degree % 6), defaults);
  write_sample(dir, round_map(70, 3, 38.0, 5), defaults);
  write_sample(dir, round_map(70, 3, 38.0, 5), coarse);

  using namespace pfs::testgrids;
  std::vector<TestGrid> grids;
  for (unsigned seed = 1; seed <= 3; ++seed) grids.push_back(campus_grid(6, seed));
  grids.push_back(scanned_campus_grid(8, 4));
  grids.push_back(city_grid());
  grids.push_back(city_grid(20.0, 8.0, 2.0));
  pfs::Extractor extractor{pfs::ExtractorOptions{}};
  for (const TestGrid& g : grids) {
    const pfs::Vec2 c = g.origin + pfs::Vec2(0.5 * g.width * g.res, 0.5 * g.height * g.res);
    const pfs::ExtractionResult& r = extractor.extract(g.view(), pfs::Pose2{c.x(), c.y(), 0.0});
    if (!r.segment_found) continue;
    write_sample(dir, r.map, defaults);
    write_sample(dir, r.map, coarse);
    pfs::PfsMap bare = r.map;
    bare.primitives.clear();
    write_sample(dir, bare, defaults);
  }
  std::printf("v2v_seed_corpus: %d samples in %s\n", written, dir.string().c_str());
  return written > 0 ? 0 : 1;
}
