// pfs record, pfs replay and pfs replay --offline, run as a user runs them (the binaries, DDS on
// loopback, each test its own domain ids): a record then replay round trip keeps every sample
// byte for byte; offline replay is deterministic; and pfsd fed the recording over DDS makes the
// maps offline replay makes (IoU >= 0.99 per map).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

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

/// A child process (the project's binaries), stopped and reaped when it goes out of scope.
class Proc {
 public:
  Proc(const std::vector<std::string>& args, const fs::path& log) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    if (posix_spawn(&pid_, argv[0], &fa, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
  }
  ~Proc() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      wait();
    }
  }
  Proc(const Proc&) = delete;
  Proc& operator=(const Proc&) = delete;
  bool started() const { return pid_ > 0; }
  void signal(int sig) const {
    if (pid_ > 0) ::kill(pid_, sig);
  }
  /// Exit status, or -1 when it did not exit normally.
  int wait() {
    if (pid_ <= 0) return -1;
    int st = 0;
    ::waitpid(pid_, &st, 0);
    pid_ = -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }

 private:
  pid_t pid_ = -1;
};

struct Recorded {
  std::map<std::string, std::vector<std::vector<std::uint8_t>>> payloads;  // by topic, log order
  std::map<std::string, std::vector<std::uint64_t>> log_times;
};

Recorded read_all(const fs::path& file) {
  Recorded r;
  mcap::Reader reader(file.string());
  std::map<std::uint16_t, std::string> topic;
  for (const auto& [id, ch] : reader.channels()) topic[id] = ch.topic;
  reader.for_each_message(
      [&](const mcap::MessageView& m) {
        r.payloads[topic[m.channel_id]].emplace_back(m.data.begin(), m.data.end());
        r.log_times[topic[m.channel_id]].push_back(m.log_time_ns);
        return true;
      },
      mcap::Order::kLogTime);
  return r;
}

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pfsd-record-replay-" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d / name;
}

std::string pfs() { return (kBin / "pfs").string(); }

/// Records the simulated inner-city inputs for `seconds` on `domain` (once per test binary).
const fs::path& simulated_recording() {
  static const fs::path file = [] {
    const fs::path out = scratch("sim.mcap");
    Proc rec({pfs(), "record", out.string(), "--domain", "171", "--transport", "loopback",
              "--topics", std::string(topics::kRadarScan) + "," + topics::kEgoMotion},
             scratch("record-sim.log"));
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    Proc sim({pfs(), "sim", "inner_city", "--duration", "3", "--domain", "171", "--transport",
              "loopback", "--wait", "10"},
             scratch("sim.log"));
    EXPECT_EQ(sim.wait(), 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    rec.signal(SIGINT);
    EXPECT_EQ(rec.wait(), 0) << "pfs record did not finish on SIGINT";
    return out;
  }();
  return file;
}

TEST(RecordReplay, ARecordThenReplayRoundTripKeepsEverySampleByteForByte) {
  const Recorded a = read_all(simulated_recording());
  ASSERT_GT(a.payloads.count(topics::kRadarScan), 0u);
  ASSERT_GT(a.payloads.at(topics::kRadarScan).size(), 60u);  // 3 s of two ~15 Hz radars
  ASSERT_GT(a.payloads.at(topics::kEgoMotion).size(), 250u);  // 3 s at 100 Hz

  const fs::path b_file = scratch("replayed.mcap");
  Proc rec({pfs(), "record", b_file.string(), "--domain", "172", "--transport", "loopback",
            "--topics", std::string(topics::kRadarScan) + "," + topics::kEgoMotion},
           scratch("record-replayed.log"));
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  Proc replay({pfs(), "replay", simulated_recording().string(), "--domain", "172", "--transport",
               "loopback"},
              scratch("replay.log"));
  EXPECT_EQ(replay.wait(), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  rec.signal(SIGTERM);
  ASSERT_EQ(rec.wait(), 0);
  const Recorded b = read_all(b_file);
  for (const char* topic : {topics::kRadarScan, topics::kEgoMotion}) {
    ASSERT_EQ(b.payloads.count(topic), 1u) << topic;
    EXPECT_EQ(b.payloads.at(topic).size(), a.payloads.at(topic).size()) << topic;
    EXPECT_TRUE(b.payloads.at(topic) == a.payloads.at(topic)) << topic << ": bytes differ";
    // The spacing is kept: the replay took as long as the recording, within 10 %.
    const auto span = [](const std::vector<std::uint64_t>& t) {
      return static_cast<double>(t.back() - t.front()) * 1e-9;
    };
    EXPECT_NEAR(span(b.log_times.at(topic)), span(a.log_times.at(topic)),
                0.1 * span(a.log_times.at(topic)))
        << topic;
  }
}

TEST(RecordReplay, OfflineReplayIsDeterministic) {
  DaemonConfig config;
  config.v2v.enabled = true;
  const OfflineReplayStats s1 =
      replay_offline(simulated_recording().string(), scratch("offline1.mcap").string(), config);
  const OfflineReplayStats s2 =
      replay_offline(simulated_recording().string(), scratch("offline2.mcap").string(), config);
  EXPECT_GT(s1.maps, 60u);
  EXPECT_EQ(s1.maps, s2.maps);
  EXPECT_GT(s1.v2v, 20u);
  EXPECT_EQ(s1.rejected_total(), 0u);
  const Recorded a = read_all(scratch("offline1.mcap")), b = read_all(scratch("offline2.mcap"));
  EXPECT_EQ(a.payloads.at(topics::kPfsMap).size(), s1.maps);
  EXPECT_TRUE(a.payloads == b.payloads) << "two offline replays gave different bytes";
  EXPECT_TRUE(a.log_times == b.log_times);
}

pfs::PfsMap decode_map(const std::vector<std::uint8_t>& bytes) {
  pfs_msgs::msg::PfsMap msg;
  pfs::PfsMap map;
  EXPECT_TRUE(dds::deserialize<pfs_msgs::msg::PfsMapPubSubType>(bytes, msg));
  EXPECT_FALSE(from_msg(msg, map).has_value());
  return map;
}

double iou(const pfs::PfsMap& a, const pfs::PfsMap& b) {
  static const float kUnknown = 0.5f;
  pfs::GridView view;
  view.free_probability = &kUnknown;  // geometry only
  view.width = view.height = 400;
  view.stride = 400;
  view.resolution_m = 0.2;
  view.origin_m = pfs::Vec2(-40.0, -40.0);  // the map frame: the ego vehicle at the centre
  cv::Mat ra, rb;
  pfs::rasterize_pfs_free(a, view, ra);
  pfs::rasterize_pfs_free(b, view, rb);
  const double inter = cv::countNonZero(ra & rb), uni = cv::countNonZero(ra | rb);
  return uni > 0 ? inter / uni : 1.0;
}

TEST(RecordReplay, PfsdFedTheRecordingOverDdsMakesTheMapsOfflineReplayMakes) {
  const fs::path cfg = scratch("pfsd.yaml");
  std::ofstream(cfg) << "service:\n  domain_id: 173\n  transport: loopback\nv2v:\n  enabled: false\n";
  Proc pfsd({(kBin / "pfsd").string(), "--config", cfg.string()}, scratch("pfsd.log"));
  const fs::path maps_file = scratch("pfsd-maps.mcap");
  Proc rec({pfs(), "record", maps_file.string(), "--domain", "173", "--transport", "loopback",
            "--topics", topics::kPfsMap},
           scratch("record-maps.log"));
  std::this_thread::sleep_for(std::chrono::milliseconds(2000));
  Proc replay({pfs(), "replay", simulated_recording().string(), "--domain", "173", "--transport",
               "loopback"},
              scratch("replay-pfsd.log"));
  EXPECT_EQ(replay.wait(), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  rec.signal(SIGINT);
  ASSERT_EQ(rec.wait(), 0);
  pfsd.signal(SIGTERM);
  EXPECT_EQ(pfsd.wait(), 0);

  DaemonConfig config;
  config.v2v.enabled = false;
  replay_offline(simulated_recording().string(), scratch("offline-maps.mcap").string(), config);
  const Recorded live = read_all(maps_file), offline = read_all(scratch("offline-maps.mcap"));
  ASSERT_EQ(live.payloads.count(topics::kPfsMap), 1u);
  std::map<pfs::StampNs, pfs::PfsMap> by_stamp;
  for (const auto& bytes : offline.payloads.at(topics::kPfsMap)) {
    pfs::PfsMap m = decode_map(bytes);
    by_stamp[m.stamp_ns] = m;
  }
  int matched = 0, below = 0;
  double worst = 1.0;
  for (const auto& bytes : live.payloads.at(topics::kPfsMap)) {
    const pfs::PfsMap m = decode_map(bytes);
    const auto it = by_stamp.find(m.stamp_ns);
    if (it == by_stamp.end()) continue;
    ++matched;
    const double v = iou(m, it->second);
    worst = std::min(worst, v);
    if (v < 0.99) ++below;
  }
  std::printf("[ replay   ] %zu offline maps, %zu from pfsd over DDS, %d matched by stamp, worst "
              "IoU %.4f, %d below 0.99\n",
              by_stamp.size(), live.payloads.at(topics::kPfsMap).size(), matched, worst, below);
  EXPECT_GE(matched, static_cast<int>(by_stamp.size() * 9 / 10));
  EXPECT_EQ(below, 0);
}

}  // namespace
}  // namespace pfsd
