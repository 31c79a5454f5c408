// V2V codec speed on the worst case the format is sized for: 70 control points and 5 primitives
// (road junction maps with curvature-adaptive spacing, the largest samples of the test set), and
// on real extractor output (Willow windows, city grids: most of it needs the coarsening search).
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "../unit/v2v_real_maps.hpp"
#include "../unit/v2v_test_maps.hpp"
#include "pfs/v2v_codec.hpp"

namespace {

std::vector<pfs::PfsMap> worst_case_maps() {
  std::mt19937_64 rng(99);
  std::vector<pfs::PfsMap> maps;
  for (int i = 0; i < 64; ++i)
    maps.push_back(pfs::v2v_test::road_map(rng, pfs::v2v_test::Spacing::kCurvature, 0.02));
  return maps;
}

void BM_V2vEncode(benchmark::State& state) {
  const auto maps = worst_case_maps();
  std::vector<std::uint8_t> out;
  out.reserve(256);
  std::size_t i = 0, bytes = 0;
  for (auto _ : state) {
    bytes += pfs::encode_v2v(maps[i++ % maps.size()], 7, {}, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["bytes_per_sample"] =
      benchmark::Counter(static_cast<double>(bytes) / static_cast<double>(state.iterations()));
}
BENCHMARK(BM_V2vEncode);

// Decodes the samples of `maps` round robin.
void decode_loop(benchmark::State& state, const std::vector<const pfs::PfsMap*>& maps) {
  std::vector<std::vector<std::uint8_t>> samples;
  for (const pfs::PfsMap* m : maps) {
    samples.emplace_back();
    pfs::encode_v2v(*m, 7, {}, samples.back());
  }
  pfs::PfsMap out;
  std::uint32_t id = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto r = pfs::decode_v2v(samples[i++ % samples.size()], out, id);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(out.control_points.data());
  }
}

void BM_V2vDecode(benchmark::State& state) {
  const auto maps = worst_case_maps();
  std::vector<const pfs::PfsMap*> ptrs;
  for (const auto& m : maps) ptrs.push_back(&m);
  decode_loop(state, ptrs);
}
BENCHMARK(BM_V2vDecode);

const std::vector<pfs::v2v_test::RealMap>& real_maps() {
  static const std::vector<pfs::v2v_test::RealMap> maps = pfs::v2v_test::real_extractor_maps();
  return maps;
}

void BM_V2vEncodeRealMaps(benchmark::State& state) {
  const auto& maps = real_maps();
  std::vector<std::uint8_t> out;
  out.reserve(256);
  std::size_t i = 0, bytes = 0, coarsened = 0;
  for (auto _ : state) {
    pfs::V2vEncodeReport report;
    bytes += pfs::encode_v2v(maps[i++ % maps.size()].map, 7, {}, out, &report);
    coarsened += report.coarsened ? 1 : 0;
    benchmark::DoNotOptimize(out.data());
  }
  const auto n = static_cast<double>(state.iterations());
  state.counters["bytes_per_sample"] = benchmark::Counter(static_cast<double>(bytes) / n);
  state.counters["coarsened_share"] = benchmark::Counter(static_cast<double>(coarsened) / n);
}
BENCHMARK(BM_V2vEncodeRealMaps);

void BM_V2vDecodeRealMaps(benchmark::State& state) {
  std::vector<const pfs::PfsMap*> ptrs;
  for (const auto& m : real_maps()) ptrs.push_back(&m.map);
  decode_loop(state, ptrs);
}
BENCHMARK(BM_V2vDecodeRealMaps);

// Decoding garbage: what a flood of corrupted datagrams costs (rejected at the CRC).
void BM_V2vDecodeCorrupted(benchmark::State& state) {
  std::mt19937_64 rng(3);
  std::vector<std::uint8_t> sample;
  pfs::encode_v2v(pfs::v2v_test::road_map(rng, pfs::v2v_test::Spacing::kCurvature, 0.02), 7, {},
                  sample);
  sample[40] ^= 0x10;
  pfs::PfsMap out;
  std::uint32_t id = 0;
  for (auto _ : state) {
    const auto r = pfs::decode_v2v(sample, out, id);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_V2vDecodeCorrupted);

}  // namespace
