// MapQuery speed on the reference case: a 70-point map with 5 primitives (the V2V
// codec's random star maps, 10-40 m radius). Points and rays are drawn before the timed loop.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "../unit/v2v_test_maps.hpp"
#include "pfs/map_query.hpp"

namespace pfs {
namespace {

PfsMap bench_map() {
  std::mt19937_64 rng(70);
  return v2v_test::star_map(rng, v2v_test::Spacing::kCurvature, 0.05);
}

void box(const PfsMap& m, Vec2& lo, Vec2& hi) {
  lo = hi = m.control_points[0];
  for (const Vec2& p : m.control_points) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
}

void BM_MapQueryConstruct(benchmark::State& state) {
  const PfsMap m = bench_map();
  for (auto _ : state) {
    MapQuery q(m);
    benchmark::DoNotOptimize(q.boundary().data());
  }
}
BENCHMARK(BM_MapQueryConstruct)->Unit(benchmark::kMicrosecond);

void BM_MapQueryIsFree(benchmark::State& state) {
  const PfsMap m = bench_map();
  const MapQuery q(m);
  Vec2 lo, hi;
  box(m, lo, hi);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> ux(lo.x(), hi.x()), uy(lo.y(), hi.y());
  std::vector<Vec2> pts(4096);
  for (Vec2& p : pts) p = Vec2(ux(rng), uy(rng));
  std::size_t i = 0, free = 0;
  for (auto _ : state) {
    free += q.is_free(pts[i++ & 4095]);
  }
  benchmark::DoNotOptimize(free);
  state.SetItemsProcessed(state.iterations());
  state.counters["free_fraction"] = static_cast<double>(free) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_MapQueryIsFree);

// Rays from free points in random directions, up to 60 m (beyond the map: every ray ends on
// the boundary).
template <bool kArc>
void BM_MapQueryClearance(benchmark::State& state) {
  const PfsMap m = bench_map();
  const MapQuery q(m);
  Vec2 lo, hi;
  box(m, lo, hi);
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> ux(lo.x(), hi.x()), uy(lo.y(), hi.y()), yaw(-M_PI, M_PI),
      curv(-0.1, 0.1);
  std::vector<Pose2> starts;
  std::vector<double> kappa;
  while (starts.size() < 4096) {
    const Vec2 p(ux(rng), uy(rng));
    if (!q.is_free(p)) continue;
    starts.push_back({p.x(), p.y(), yaw(rng)});
    kappa.push_back(curv(rng));
  }
  std::size_t i = 0;
  double total = 0.0;
  for (auto _ : state) {
    const std::size_t k = i++ & 4095;
    const Clearance c = kArc ? q.arc_clearance(starts[k], kappa[k], 60.0)
                             : q.ray_clearance(starts[k].position(), starts[k].yaw_rad, 60.0);
    total += c.distance_m;
  }
  benchmark::DoNotOptimize(total);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_MapQueryClearance<false>)->Name("BM_MapQueryRayClearance");
BENCHMARK(BM_MapQueryClearance<true>)->Name("BM_MapQueryArcClearance");

void BM_MapQuerySignedDistance(benchmark::State& state) {
  const PfsMap m = bench_map();
  const MapQuery q(m);
  Vec2 lo, hi;
  box(m, lo, hi);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ux(lo.x(), hi.x()), uy(lo.y(), hi.y());
  std::vector<Vec2> pts(4096);
  for (Vec2& p : pts) p = Vec2(ux(rng), uy(rng));
  std::size_t i = 0;
  double total = 0.0;
  for (auto _ : state) total += q.signed_distance(pts[i++ & 4095]);
  benchmark::DoNotOptimize(total);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_MapQuerySignedDistance);

void BM_MapQueryPolygon16(benchmark::State& state) {
  const MapQuery q(bench_map());
  for (auto _ : state) {
    auto p = q.polygon_with_at_most(16, 50.0, false);
    benchmark::DoNotOptimize(p);
  }
}
BENCHMARK(BM_MapQueryPolygon16)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace pfs
