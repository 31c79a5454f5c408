// pfsd::mcap: writing and reading 10 000 messages of 200 B and of 5 kB, zstd (level 3) and plain,
// to a file in the temporary folder (page cache, so this measures the code, not the disk).
// Payloads are float32 samples of a slowly varying signal plus noise, roughly as compressible as
// a map or a detection list, every message a different one. Numbers are quoted in docs/mcap.md.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "pfsd/formats/mcap.hpp"

namespace {

constexpr int kMessages = 10'000;

std::vector<std::vector<std::uint8_t>> payloads(std::size_t size) {
  std::mt19937 rng(1);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  std::vector<std::vector<std::uint8_t>> out(kMessages);  // no payload repeats
  for (std::size_t k = 0; k < out.size(); ++k) {
    out[k].resize(size);
    for (std::size_t i = 0; i + 4 <= size; i += 4) {
      const float v =
          std::round((std::sin(0.01f * static_cast<float>(i + k)) + noise(rng)) * 256) / 256;
      std::memcpy(out[k].data() + i, &v, 4);
    }
  }
  return out;
}

std::string bench_path() {
  return (std::filesystem::temp_directory_path() / "pfsd_mcap_bench.mcap").string();
}

void write_file(const std::string& path, std::size_t size, bool compress) {
  static const auto p200 = payloads(200), p5k = payloads(5000);
  const auto& p = size == 200 ? p200 : p5k;
  pfsd::mcap::WriterOptions opt;
  opt.compress = compress;
  pfsd::mcap::Writer w(path, opt);
  const std::uint16_t s = w.add_schema("pfs_msgs/msg/PfsMap", "ros2idl", {});
  const std::uint16_t c = w.add_channel(s, "/pfs/map", "cdr");
  for (int i = 0; i < kMessages; ++i) {
    const auto& d = p[static_cast<std::size_t>(i) % p.size()];
    const std::uint64_t t = 1'000'000'000ull * 1000 + 50'000'000ull * static_cast<std::uint64_t>(i);
    w.write(c, static_cast<std::uint32_t>(i), t, t, d.data(), d.size());
  }
  w.close();
}

void BM_McapWrite(benchmark::State& state) {
  const auto size = static_cast<std::size_t>(state.range(0));
  const bool compress = state.range(1) != 0;
  const std::string path = bench_path();
  for (auto _ : state) write_file(path, size, compress);
  state.SetItemsProcessed(state.iterations() * kMessages);
  state.SetBytesProcessed(state.iterations() * kMessages * static_cast<std::int64_t>(size));
  state.counters["file_MB"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  std::filesystem::remove(path);
}

void BM_McapRead(benchmark::State& state) {
  const auto size = static_cast<std::size_t>(state.range(0));
  const bool compress = state.range(1) != 0;
  const bool log_time_order = state.range(2) != 0;
  const std::string path = bench_path();
  write_file(path, size, compress);
  for (auto _ : state) {
    pfsd::mcap::Reader r(path);
    std::size_t n = 0;
    r.for_each_message(
        [&](const pfsd::mcap::MessageView& m) {
          benchmark::DoNotOptimize(m.data.data());
          n += m.data.size();
          return true;
        },
        log_time_order ? pfsd::mcap::Order::kLogTime : pfsd::mcap::Order::kFile);
    if (n != size * kMessages) state.SkipWithError("wrong byte count");
  }
  state.SetItemsProcessed(state.iterations() * kMessages);
  state.SetBytesProcessed(state.iterations() * kMessages * static_cast<std::int64_t>(size));
  std::filesystem::remove(path);
}

}  // namespace

// Args: payload bytes, zstd (1) or plain (0).
BENCHMARK(BM_McapWrite)
    ->ArgNames({"bytes", "zstd"})
    ->Args({200, 1})
    ->Args({200, 0})
    ->Args({5000, 1})
    ->Args({5000, 0})
    ->Unit(benchmark::kMillisecond);
// Args: payload bytes, zstd, log-time order (1) or file order (0).
BENCHMARK(BM_McapRead)
    ->ArgNames({"bytes", "zstd", "by_time"})
    ->Args({200, 1, 0})
    ->Args({200, 0, 0})
    ->Args({5000, 1, 0})
    ->Args({5000, 0, 0})
    ->Args({5000, 1, 1})
    ->Unit(benchmark::kMillisecond);
