// Extraction speed on the real validation set (issue #19, tests/fixtures/real/split.yaml): every
// campus window (80 m x 80 m at 0.16 m, mapped by pfsd's laser model from ../shared's log) in
// turn, warm buffers, no tracking: the per-frame time of the target (<= 1.0 ms median).
// Skipped (an error row) without ../shared.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>
#include <vector>

#include "pfs/extract/extractor.hpp"
#include "pfsd/eval/real_set.hpp"

namespace {

namespace fs = std::filesystem;

const std::vector<pfsd::eval::Window>& campus_windows(const std::string& half) {
  static std::vector<pfsd::eval::Window> tuning, held;
  static bool loaded = false;
  if (!loaded) {
    loaded = true;
    const fs::path src = fs::path(PFS_FIXTURE_DIR).parent_path().parent_path();
    const pfsd::eval::DataDirs dirs{(src.parent_path() / "shared").string(), PFS_FIXTURE_DIR};
    const pfsd::eval::Split split =
        pfsd::eval::load_split(std::string(PFS_FIXTURE_DIR) + "/real/split.yaml");
    const pfsd::eval::SourceSpec& spec = split.source("campus");
    const auto world = pfsd::eval::build_world(spec, dirs);
    if (world) {
      for (const pfsd::eval::WindowSpec& w : split.windows) {
        if (w.source != "campus") continue;
        (w.half == "tuning" ? tuning : held)
            .push_back(
                pfsd::eval::cut_window(*world, w.ego_in_world, spec.cells(), spec.resolution_m));
      }
    }
  }
  return half == "tuning" ? tuning : held;
}

void run(benchmark::State& state, const std::string& half, bool keep_out_of_unknown = false) {
  const auto& windows = campus_windows(half);
  if (windows.empty()) {
    state.SkipWithError("no campus log in ../shared");
    return;
  }
  pfs::ExtractorOptions o;
  o.tracking = false;
  o.keep_out_of_unknown = keep_out_of_unknown;
  pfs::Extractor ex(o);
  for (const auto& w : windows) ex.extract(w.view, w.ego);  // warm-up: buffers sized once
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& w = windows[k++ % windows.size()];
    const pfs::ExtractionResult& r = ex.extract(w.view, w.ego);
    benchmark::DoNotOptimize(r.map.control_points.data());
  }
}

// The extractor's defaults, and with extractor.keep_out_of_unknown (issue #19 part 2), in the
// same run for the comparison.
void BM_ExtractRealCampusTuning(benchmark::State& state) { run(state, "tuning"); }
void BM_ExtractRealCampusHeldOut(benchmark::State& state) { run(state, "held_out"); }
void BM_ExtractRealCampusTuningKeptOutOfUnknown(benchmark::State& state) {
  run(state, "tuning", true);
}
void BM_ExtractRealCampusHeldOutKeptOutOfUnknown(benchmark::State& state) {
  run(state, "held_out", true);
}
BENCHMARK(BM_ExtractRealCampusTuning)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_ExtractRealCampusHeldOut)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_ExtractRealCampusTuningKeptOutOfUnknown)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_ExtractRealCampusHeldOutKeptOutOfUnknown)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

}  // namespace
