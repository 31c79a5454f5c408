// Real recordings through pfsd: the comma2k19 highway minute (CAN radar tracks, CAN speed, IMU)
// and the fr079 laser log excerpt, converted with pfs convert, replayed offline (a map at every
// scan, the numbers in docs/recording.md) and over DDS into a running pfsd, whose maps must be
// the offline ones (mean and per-map IoU >= 0.99). The Freiburg campus log runs offline when ../shared has it.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

#include "pfsd/config/daemon_config.hpp"
#include "pfsd/replay/offline_replay.hpp"
#include "replay_test_support.hpp"

namespace pfsd {
namespace {

using test::fs::path;
using test::kBin;
using test::kSource;
using test::Proc;

path scratch(const std::string& name) { return test::scratch("pfsd-real-drives", name); }

struct Drive {
  const char* name;
  std::vector<std::string> convert;  // pfs convert arguments before OUT
  const char* config;                // config/replay/...
  int domain;
  double rate;                       // replay speed over DDS
  std::uint64_t min_maps;            // offline
};
// gtest prints the parameter in the test's name line: the drive's name, not its bytes.
void PrintTo(const Drive& d, std::ostream* os) { *os << d.name; }

class RealDrives : public ::testing::TestWithParam<Drive> {};

TEST_P(RealDrives, MapsFlowOfflineAndPfsdOverDdsMakesTheSameMaps) {
  const Drive d = GetParam();
  const path rec = scratch(std::string(d.name) + ".mcap");
  std::vector<std::string> conv = {(kBin / "pfs").string(), "convert"};
  conv.insert(conv.end(), d.convert.begin(), d.convert.end());
  conv.push_back(rec.string());
  ASSERT_EQ(test::run(conv, scratch(std::string(d.name) + "-convert.log")), 0)
      << "pfs convert failed";

  const path cfg = scratch(std::string(d.name) + "-pfsd.yaml");
  {
    std::ifstream in(kSource / "config/replay" / d.config);
    std::ostringstream text;
    text << in.rdbuf() << "service:\n  domain_id: " << d.domain
         << "\n  transport: loopback\nv2v:\n  enabled: false\n";
    std::ofstream(cfg) << text.str();
  }
  // Offline: a map at every scan, with the very configuration pfsd gets below (the V2V rate
  // control changes the maps' control points, so it must be off in both or on in both).
  const DaemonConfig config = load_daemon_config(cfg.string());
  const path offline_file = scratch(std::string(d.name) + "-offline.mcap");
  const OfflineReplayStats s = replay_offline(rec.string(), offline_file.string(), config);
  std::printf("[ %-8s ] offline: %.1f s of drive, %llu inputs, %llu maps, %llu rejected, "
              "extraction mean %.2f ms max %.2f ms\n",
              d.name, s.recording_s, static_cast<unsigned long long>(s.inputs),
              static_cast<unsigned long long>(s.maps),
              static_cast<unsigned long long>(s.rejected_total()),
              s.maps ? s.extraction_ms_sum / static_cast<double>(s.maps) : 0.0,
              s.extraction_ms_max);
  for (const auto& [reason, n] : s.rejected) std::printf("    rejected %s: %llu\n", reason.c_str(), static_cast<unsigned long long>(n));
  EXPECT_GE(s.maps, d.min_maps);
  EXPECT_LE(s.rejected_total(), s.inputs / 100);  // at most 1 % of the inputs

  // Over DDS: pfsd on the recording, its maps recorded.
  const std::string domain = std::to_string(d.domain);
  Proc pfsd({(kBin / "pfsd").string(), "--config", cfg.string()},
            scratch(std::string(d.name) + "-pfsd.log"));
  const path live_file = scratch(std::string(d.name) + "-live.mcap");
  Proc recorder({(kBin / "pfs").string(), "record", live_file.string(), "--domain", domain,
                 "--transport", "loopback", "--topics", topics::kPfsMap},
                scratch(std::string(d.name) + "-record.log"));
  std::this_thread::sleep_for(std::chrono::seconds(2));
  EXPECT_EQ(test::run({(kBin / "pfs").string(), "replay", rec.string(), "--domain", domain,
                       "--transport", "loopback", "--rate", std::to_string(d.rate)},
                      scratch(std::string(d.name) + "-replay.log")),
            0);
  std::this_thread::sleep_for(std::chrono::seconds(1));
  recorder.signal(SIGINT);
  EXPECT_EQ(recorder.wait(), 0);
  pfsd.signal(SIGTERM);
  EXPECT_EQ(pfsd.wait(), 0);

  const auto offline = test::maps_of(offline_file), live = test::maps_of(live_file);
  const test::MapAgreement a = test::agreement(live, offline);
  std::printf("[ %-8s ] over DDS at x%.0f: %zu maps from pfsd, %zu offline, %d matched by stamp, "
              "mean IoU %.4f, worst %.4f\n",
              d.name, d.rate, live.size(), offline.size(), a.matched, a.mean_iou, a.worst_iou);
  EXPECT_GE(static_cast<double>(live.size()), 0.9 * static_cast<double>(offline.size()));
  EXPECT_GE(static_cast<double>(a.matched), 0.9 * static_cast<double>(offline.size()));
  EXPECT_GE(a.mean_iou, 0.99);
  EXPECT_GE(a.worst_iou, 0.99);  // per map: the replay configurations wait for ego-motion
}

INSTANTIATE_TEST_SUITE_P(
    Real, RealDrives,
    ::testing::Values(
        Drive{"comma2k19", {"comma2k19", (kSource / "tests/fixtures/comma2k19").string()},
              "comma2k19.yaml", 174, 4.0, 1150},
        Drive{"fr079", {"carmen", (kSource / "tests/fixtures/fr079/fr079_excerpt.clf.bz2").string()},
              "fr079.yaml", 175, 8.0, 490}),
    [](const auto& p) { return std::string(p.param.name); });

TEST(RealDrivesShared, TheFreiburgCampusMapsAtEveryScanOffline) {
  const path log = kSource.parent_path() / "shared/data/real/freiburg-campus-corrected.log.gz";
  if (!test::fs::exists(log)) GTEST_SKIP() << log << " is absent (it stays in ../shared: no licence)";
  const path rec = scratch("campus.mcap");
  ASSERT_EQ(test::run({(kBin / "pfs").string(), "convert", "carmen", log.string(), rec.string()},
                      scratch("campus-convert.log")),
            0);
  const DaemonConfig campus = load_daemon_config((kSource / "config/replay/campus.yaml").string());
  ASSERT_TRUE(campus.laser.enabled);
  const OfflineReplayStats s = replay_offline(rec.string(), scratch("campus-maps.mcap").string(), campus);
  std::printf("[ campus   ] offline: %.0f s of drive, %llu inputs, %llu maps, %llu rejected, "
              "extraction mean %.2f ms max %.2f ms\n",
              s.recording_s, static_cast<unsigned long long>(s.inputs),
              static_cast<unsigned long long>(s.maps),
              static_cast<unsigned long long>(s.rejected_total()),
              s.maps ? s.extraction_ms_sum / static_cast<double>(s.maps) : 0.0,
              s.extraction_ms_max);
  EXPECT_GE(s.maps, 2000u);  // 2008 scans
  EXPECT_LE(s.rejected_total(), s.inputs / 100);
}

}  // namespace
}  // namespace pfsd
