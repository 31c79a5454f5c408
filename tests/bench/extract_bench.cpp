// Extraction speed on 500 x 500 grids (80 m at 0.16 m): total per frame (with tracking) and the
// per-stage times reported by the extractor, as counters (microseconds, mean over iterations).
#include <benchmark/benchmark.h>

#include <cmath>

#include "../unit/extract_test_grids.hpp"
#include "pfs/extract/extractor.hpp"

namespace {

using pfs::ExtractionTiming;
using pfs::testgrids::TestGrid;

TestGrid road_grid() {
  using namespace pfs::testgrids;
  TestGrid g(500, 500, 0.16, pfs::Vec2(-40, -40), kUnknown);
  g.rect(-40, -5, 40, 5, kFree);
  g.rect(-5, 5, 5, 40, kFree);  // junction
  g.rect(-40, 5, -5, 5.4, kOcc);
  g.rect(5, 5, 40, 5.4, kOcc);
  g.disc(12, 1, 0.8, kOcc);
  g.noise(0.01, 7);
  return g;
}

void run(benchmark::State& state, const TestGrid& g, const pfs::Pose2& ego, bool tracking) {
  pfs::ExtractorOptions o;
  o.tracking = tracking;
  pfs::Extractor ex(o);
  ex.extract(g.view(), ego);  // warm-up: buffers are sized on the first frame
  std::array<double, ExtractionTiming::kStageCount> sum{};
  double total = 0.0;
  long long n = 0;
  for (auto _ : state) {
    const pfs::ExtractionResult& r = ex.extract(g.view(), ego);
    benchmark::DoNotOptimize(r.map.control_points.data());
    for (int s = 0; s < ExtractionTiming::kStageCount; ++s) sum[static_cast<std::size_t>(s)] += r.timing.stage_us[static_cast<std::size_t>(s)];
    total += r.timing.total_us;
    ++n;
  }
  for (int s = 0; s < ExtractionTiming::kStageCount; ++s) {
    state.counters[std::string(ExtractionTiming::stage_name(s)) + "_us"] =
        sum[static_cast<std::size_t>(s)] / static_cast<double>(std::max(1LL, n));
  }
  state.counters["total_us"] = total / static_cast<double>(std::max(1LL, n));
}

void BM_ExtractCity(benchmark::State& state) {
  static const TestGrid g = pfs::testgrids::city_grid();
  run(state, g, pfs::Pose2{0.0, -10.0, M_PI / 2}, true);
}
BENCHMARK(BM_ExtractCity)->Unit(benchmark::kMicrosecond);

void BM_ExtractCityNoTracking(benchmark::State& state) {
  static const TestGrid g = pfs::testgrids::city_grid();
  run(state, g, pfs::Pose2{0.0, -10.0, M_PI / 2}, false);
}
BENCHMARK(BM_ExtractCityNoTracking)->Unit(benchmark::kMicrosecond);

void BM_ExtractRoad(benchmark::State& state) {
  static const TestGrid g = road_grid();
  run(state, g, pfs::Pose2{-30.0, 0.0, 0.0}, true);
}
BENCHMARK(BM_ExtractRoad)->Unit(benchmark::kMicrosecond);

}  // namespace

namespace {

// Open ground scanned by a laser (25 trees, 8 buildings, ragged walls, unknown shadows): many
// small objects, most of them absorbed or folded, the rest of the frame as in the city.
void BM_ExtractScannedOpenGround(benchmark::State& state) {
  static const TestGrid g = pfs::testgrids::scanned_campus_grid(8, 4);
  run(state, g, pfs::Pose2{0.0, -10.0, M_PI / 2}, true);
}
BENCHMARK(BM_ExtractScannedOpenGround)->Unit(benchmark::kMicrosecond);

}  // namespace
