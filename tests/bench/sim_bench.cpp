// Cost of simulating the inner-city street: one simulated second per iteration, all sensors
// (far + near radar at 65 ms, stereo 320x240 at 20 Hz, odometry at 100 Hz). The wall time per
// iteration is the fraction of one core the simulator needs to run in real time.
#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "pfs/sim/simulator.hpp"

#if __has_include("pfsd/formats/scenario_loader.hpp")
#include "pfsd/formats/scenario_loader.hpp"
#define PFS_SIM_BENCH_HAVE_LOADER 1
#endif

namespace {

#ifdef PFS_SIM_BENCH_HAVE_LOADER

void simulate_seconds(benchmark::State& state, const char* scene, bool track_coverage) {
  const pfs::sim::Scenario sc = pfsd::load_scenario(pfsd::resolve_scenario(scene));
  pfs::sim::SimulatorOptions opt;
  opt.track_coverage = track_coverage;
  auto sim = std::make_unique<pfs::sim::Simulator>(sc, opt);
  pfs::sim::SimEvent e;
  std::int64_t events = 0;
  double t_end = 1.0;
  for (auto _ : state) {
    if (t_end > sc.duration_s) {
      state.PauseTiming();
      sim = std::make_unique<pfs::sim::Simulator>(sc, opt);
      t_end = 1.0;
      state.ResumeTiming();
    }
    while (sim->time_s() < t_end - 1e-9 && sim->next(e)) {
      ++events;
      benchmark::DoNotOptimize(e.stamp_ns);
    }
    t_end += 1.0;
  }
  state.counters["events_per_sim_s"] =
      benchmark::Counter(static_cast<double>(events) / static_cast<double>(state.iterations()));
}

void BM_InnerCityStereoAllSensorsOneSecond(benchmark::State& state) {
  simulate_seconds(state, "inner_city_stereo", true);
}
BENCHMARK(BM_InnerCityStereoAllSensorsOneSecond)->Unit(benchmark::kMillisecond);

void BM_InnerCityStereoNoCoverageOneSecond(benchmark::State& state) {
  simulate_seconds(state, "inner_city_stereo", false);
}
BENCHMARK(BM_InnerCityStereoNoCoverageOneSecond)->Unit(benchmark::kMillisecond);

void BM_InnerCityRadarOnlyOneSecond(benchmark::State& state) { simulate_seconds(state, "inner_city", true); }
BENCHMARK(BM_InnerCityRadarOnlyOneSecond)->Unit(benchmark::kMillisecond);

void BM_CountryRoadOneSecond(benchmark::State& state) { simulate_seconds(state, "country_road", true); }
BENCHMARK(BM_CountryRoadOneSecond)->Unit(benchmark::kMillisecond);

// Every vehicle of a multi-vehicle scene, one simulated second per iteration, without coverage:
// what `pfs sim SCENE --vehicle all` computes (before the DDS conversion and writes).
void simulate_all_vehicles(benchmark::State& state, const char* scene) {
  const pfs::sim::Scenario sc = pfsd::load_scenario(pfsd::resolve_scenario(scene));
  pfs::sim::SimulatorOptions opt;
  opt.track_coverage = false;
  const auto make = [&] {
    std::vector<std::unique_ptr<pfs::sim::Simulator>> sims;
    for (std::size_t k = 0; k < pfs::sim::vehicle_count(sc); ++k)
      sims.push_back(std::make_unique<pfs::sim::Simulator>(sc, opt, k));
    return sims;
  };
  auto sims = make();
  pfs::sim::SimEvent e;
  double t_end = 1.0;
  for (auto _ : state) {
    if (t_end > sc.duration_s) {
      state.PauseTiming();
      sims = make();
      t_end = 1.0;
      state.ResumeTiming();
    }
    for (auto& sim : sims)
      while (sim->time_s() < t_end - 1e-9 && sim->next(e)) benchmark::DoNotOptimize(e.stamp_ns);
    t_end += 1.0;
  }
  state.counters["vehicles"] = static_cast<double>(sims.size());
}

void BM_LeftTurnV2vAllVehiclesOneSecond(benchmark::State& state) { simulate_all_vehicles(state, "left_turn_v2v"); }
BENCHMARK(BM_LeftTurnV2vAllVehiclesOneSecond)->Unit(benchmark::kMillisecond);

void BM_PlatoonAllVehiclesOneSecond(benchmark::State& state) { simulate_all_vehicles(state, "country_road_platoon"); }
BENCHMARK(BM_PlatoonAllVehiclesOneSecond)->Unit(benchmark::kMillisecond);

void BM_FourWayAllVehiclesOneSecond(benchmark::State& state) { simulate_all_vehicles(state, "four_way_intersection"); }
BENCHMARK(BM_FourWayAllVehiclesOneSecond)->Unit(benchmark::kMillisecond);

#else

// Core-only build: no scene files; measure one stereo frame on a synthetic street instead.
void BM_StereoFrameSyntheticStreet(benchmark::State& state) {
  pfs::sim::World w;
  w.polylines.push_back({{pfs::Vec2(-20, 9), pfs::Vec2(300, 9)}, false, 12.0, 0.3, 20.0});
  w.polylines.push_back({{pfs::Vec2(-20, -9), pfs::Vec2(300, -9)}, false, 12.0, 0.3, 20.0});
  for (int i = 0; i < 30; ++i) w.boxes.push_back({pfs::Vec2(10.0 + 6.0 * i, -4.5), 4.5, 1.8, 0.0, 1.5, 10.0});
  pfs::sim::SceneGeometry g(w);
  pfs::sim::StereoModel cam(pfs::sim::StereoSimOptions{}, 1);
  pfs::DisparityImage im;
  for (auto _ : state) {
    cam.simulate(g, pfs::sim::EgoState{}, 0, im, nullptr);
    benchmark::DoNotOptimize(im.data.data());
  }
}
BENCHMARK(BM_StereoFrameSyntheticStreet)->Unit(benchmark::kMillisecond);

#endif

}  // namespace
