// Real recordings through pfsd: the comma2k19 highway minute (CAN radar tracks, CAN speed, IMU)
// and the fr079 laser log excerpt, converted with pfs convert, replayed offline (a map at every
// scan, the numbers in docs/recording.md) and over DDS into a running pfsd, whose maps must be
// the offline ones (mean IoU >= 0.99). The Freiburg campus log runs offline when ../shared has it.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <thread>

#include "pfs/grid_view.hpp"
#include "pfs/metrics.hpp"
#include "pfs_msgs/msg/PfsMapPubSubTypes.h"
#include "pfsd/config/daemon_config.hpp"
#include "pfsd/dds/cdr.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/topics.hpp"
#include "pfsd/formats/mcap.hpp"
#include "pfsd/replay/offline_replay.hpp"

extern char** environ;

namespace pfsd {
namespace {

namespace fs = std::filesystem;
const fs::path kBin = fs::path(PFS_BINARY_DIR) / "service";
const fs::path kSource = PFS_SOURCE_DIR;

int run(const std::vector<std::string>& args, const fs::path& log, bool wait = true,
        pid_t* pid_out = nullptr) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return -1;
  if (!wait) {
    *pid_out = pid;
    return 0;
  }
  int st = 0;
  ::waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

int stop(pid_t pid, int sig) {
  ::kill(pid, sig);
  int st = 0;
  ::waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pfsd-real-drives-" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d / name;
}

std::map<pfs::StampNs, pfs::PfsMap> maps_of(const fs::path& file) {
  std::map<pfs::StampNs, pfs::PfsMap> out;
  mcap::Reader reader(file.string());
  std::uint16_t map_channel = 0;
  for (const auto& [id, ch] : reader.channels())
    if (ch.topic == topics::kPfsMap) map_channel = id;
  pfs_msgs::msg::PfsMap msg;
  reader.for_each_message([&](const mcap::MessageView& m) {
    if (m.channel_id != map_channel) return true;
    pfs::PfsMap map;
    EXPECT_TRUE(dds::deserialize<pfs_msgs::msg::PfsMapPubSubType>(m.data, msg));
    EXPECT_FALSE(from_msg(msg, map).has_value());
    out[map.stamp_ns] = map;
    return true;
  });
  return out;
}

double iou(const pfs::PfsMap& a, const pfs::PfsMap& b) {
  static const float kUnknown = 0.5f;
  pfs::GridView view;
  view.free_probability = &kUnknown;  // geometry only
  view.width = view.height = 400;
  view.stride = 400;
  view.resolution_m = 0.2;
  view.origin_m = pfs::Vec2(-40.0, -40.0);
  cv::Mat ra, rb;
  pfs::rasterize_pfs_free(a, view, ra);
  pfs::rasterize_pfs_free(b, view, rb);
  const double inter = cv::countNonZero(ra & rb), uni = cv::countNonZero(ra | rb);
  return uni > 0 ? inter / uni : 1.0;
}

struct Drive {
  const char* name;
  std::vector<std::string> convert;  // pfs convert arguments before OUT
  const char* config;                // config/replay/...
  int domain;
  double rate;                       // replay speed over DDS
  std::uint64_t min_maps;            // offline
};

class RealDrives : public ::testing::TestWithParam<Drive> {};

TEST_P(RealDrives, MapsFlowOfflineAndPfsdOverDdsMakesTheSameMaps) {
  const Drive d = GetParam();
  const fs::path rec = scratch(std::string(d.name) + ".mcap");
  std::vector<std::string> conv = {(kBin / "pfs").string(), "convert"};
  conv.insert(conv.end(), d.convert.begin(), d.convert.end());
  conv.push_back(rec.string());
  ASSERT_EQ(run(conv, scratch(std::string(d.name) + "-convert.log")), 0) << "pfs convert failed";

  // Offline: a map at every scan.
  const DaemonConfig config = load_daemon_config((kSource / "config/replay" / d.config).string());
  const fs::path offline_file = scratch(std::string(d.name) + "-offline.mcap");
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
  const fs::path cfg = scratch(std::string(d.name) + "-pfsd.yaml");
  {
    std::string text;
    std::FILE* f = std::fopen((kSource / "config/replay" / d.config).c_str(), "r");
    ASSERT_NE(f, nullptr);
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
    std::fclose(f);
    text += "service:\n  domain_id: " + std::to_string(d.domain) +
            "\n  transport: loopback\nv2v:\n  enabled: false\n";
    std::FILE* o = std::fopen(cfg.c_str(), "w");
    std::fwrite(text.data(), 1, text.size(), o);
    std::fclose(o);
  }
  const std::string domain = std::to_string(d.domain);
  pid_t pfsd = -1, recorder = -1;
  ASSERT_EQ(run({(kBin / "pfsd").string(), "--config", cfg.string()},
                scratch(std::string(d.name) + "-pfsd.log"), false, &pfsd), 0);
  const fs::path live_file = scratch(std::string(d.name) + "-live.mcap");
  ASSERT_EQ(run({(kBin / "pfs").string(), "record", live_file.string(), "--domain", domain,
                 "--transport", "loopback", "--topics", topics::kPfsMap},
                scratch(std::string(d.name) + "-record.log"), false, &recorder), 0);
  std::this_thread::sleep_for(std::chrono::seconds(2));
  EXPECT_EQ(run({(kBin / "pfs").string(), "replay", rec.string(), "--domain", domain,
                 "--transport", "loopback", "--rate", std::to_string(d.rate)},
                scratch(std::string(d.name) + "-replay.log")),
            0);
  std::this_thread::sleep_for(std::chrono::seconds(1));
  EXPECT_EQ(stop(recorder, SIGINT), 0);
  EXPECT_EQ(stop(pfsd, SIGTERM), 0);

  const auto offline = maps_of(offline_file), live = maps_of(live_file);
  int matched = 0;
  double sum = 0.0, worst = 1.0;
  for (const auto& [stamp, map] : live) {
    const auto it = offline.find(stamp);
    if (it == offline.end()) continue;
    const double v = iou(map, it->second);
    ++matched;
    sum += v;
    worst = std::min(worst, v);
  }
  const double mean = matched > 0 ? sum / matched : 0.0;
  std::printf("[ %-8s ] over DDS at x%.0f: %zu maps from pfsd, %zu offline, %d matched by stamp, "
              "mean IoU %.4f, worst %.4f\n",
              d.name, d.rate, live.size(), offline.size(), matched, mean, worst);
  EXPECT_GE(static_cast<double>(live.size()), 0.9 * static_cast<double>(offline.size()));
  EXPECT_GE(static_cast<double>(matched), 0.9 * static_cast<double>(offline.size()));
  EXPECT_GE(mean, 0.99);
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
  const fs::path log = kSource.parent_path() / "shared/data/real/freiburg-campus-corrected.log.gz";
  if (!fs::exists(log)) GTEST_SKIP() << log << " is absent (it stays in ../shared: no licence)";
  const fs::path rec = scratch("campus.mcap");
  ASSERT_EQ(run({(kBin / "pfs").string(), "convert", "carmen", log.string(), rec.string()},
                scratch("campus-convert.log")),
            0);
  const DaemonConfig config = load_daemon_config((kSource / "config/replay/fr079.yaml").string());
  DaemonConfig campus = config;
  campus.laser.mounting = {};  // the corrected log's laser pose is the robot pose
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
