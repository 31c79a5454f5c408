// Cost of the cooperative map on the pipeline thread (issue #20 part 6): fusing N received maps
// (70-point star maps of 10-40 m, the V2V codec's test maps, placed around the ego) into a copy
// of the default 80 m x 80 m grid at 0.2 m, with and without the second extraction.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "../unit/v2v_test_maps.hpp"
#include "pfs/cooperative.hpp"

namespace pfs {
namespace {

constexpr int kCells = 400;
constexpr double kRes = 0.2;

struct Scene {
  std::vector<float> grid = std::vector<float>(kCells * kCells, 0.5f);
  std::vector<PfsMap> maps;
  std::vector<CooperativeInput> inputs;
  PfsMap ego;
  explicit Scene(int n) {
    // The ego's free street along +x, |y| < 4 m, walls beside it.
    for (int r = 0; r < kCells; ++r)
      for (int c = 0; c < kCells; ++c) {
        const double y = -40.0 + (r + 0.5) * kRes;
        float& v = grid[static_cast<std::size_t>(r * kCells + c)];
        v = std::abs(y) < 4.0 ? 0.9f : (std::abs(y) < 4.4 ? 0.1f : 0.5f);
      }
    ego.map_pose_in_world = Pose2{0.0, 0.0, 0.0};
    std::mt19937_64 rng(20);
    for (int i = 0; i < n; ++i) {
      PfsMap m = v2v_test::star_map(rng, v2v_test::Spacing::kCurvature, 0.05);
      const double a = 2.0 * M_PI * i / std::max(1, n);
      m.map_pose_in_world = Pose2{15.0 * std::cos(a), 15.0 * std::sin(a), a};
      maps.push_back(std::move(m));
    }
    for (std::size_t i = 0; i < maps.size(); ++i)
      inputs.push_back({static_cast<std::uint32_t>(i + 1), &maps[i], 0.1, 0.4, 0.005});
  }
  GridView view() const { return {grid.data(), kCells, kCells, kCells, kRes, Vec2(-40.0, -40.0)}; }
};

void BM_CooperativeUpdate(benchmark::State& state) {
  const Scene s(static_cast<int>(state.range(0)));
  CooperativeMapper mapper({}, {});
  CooperativeReport rep;
  double fuse_ms = 0.0, extract_ms = 0.0;
  for (auto _ : state) {
    const PfsMap& out = mapper.update(s.view(), s.ego, s.inputs, &rep);
    benchmark::DoNotOptimize(out.control_points.data());
    fuse_ms += rep.fuse_ms;
    extract_ms += rep.extract_ms;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["fuse_ms"] = fuse_ms / n;
  state.counters["extract_ms"] = extract_ms / n;
  state.counters["cells_free"] = static_cast<double>(rep.cells_free_evidence);
}
BENCHMARK(BM_CooperativeUpdate)->Arg(0)->Arg(1)->Arg(4)->Arg(16)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace pfs
