// pfs record, pfs replay and pfs replay --offline, run as a user runs them (the binaries, DDS on
// loopback, each test its own domain ids): a record then replay round trip keeps every sample
// byte for byte; offline replay is deterministic; and pfsd fed the recording over DDS makes the
// maps offline replay makes (IoU >= 0.99 per map).
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "pfsd/config/daemon_config.hpp"
#include "pfsd/replay/offline_replay.hpp"
#include "replay_test_support.hpp"

namespace pfsd {
namespace {

using test::kBin;
using test::Proc;

struct Recorded {
  std::map<std::string, std::vector<std::vector<std::uint8_t>>> payloads;  // by topic, log order
  std::map<std::string, std::vector<std::uint64_t>> log_times;
};

Recorded read_all(const test::fs::path& file) {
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

test::fs::path scratch(const std::string& name) { return test::scratch("pfsd-record-replay", name); }

std::string pfs() { return (kBin / "pfs").string(); }

/// Records the simulated inner-city inputs for `seconds` on `domain` (once per test binary).
const test::fs::path& simulated_recording() {
  static const test::fs::path file = [] {
    const test::fs::path out = scratch("sim.mcap");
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

  // Best effort on a loaded machine loses a sample now and then (the input QoS is best effort,
  // as on the vehicle): what arrives must always be the recorded bytes in order, and within three
  // attempts one replay must deliver every sample.
  bool complete = false;
  for (int attempt = 1; attempt <= 3 && !complete; ++attempt) {
    const test::fs::path b_file = scratch("replayed-" + std::to_string(attempt) + ".mcap");
    Proc rec({pfs(), "record", b_file.string(), "--domain", "172", "--transport", "loopback",
              "--topics", std::string(topics::kRadarScan) + "," + topics::kEgoMotion},
             scratch("record-replayed.log"));
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    Proc replay({pfs(), "replay", simulated_recording().string(), "--domain", "172",
                 "--transport", "loopback"},
                scratch("replay.log"));
    EXPECT_EQ(replay.wait(), 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    rec.signal(SIGTERM);
    ASSERT_EQ(rec.wait(), 0);
    const Recorded b = read_all(b_file);
    complete = true;
    for (const char* topic : {topics::kRadarScan, topics::kEgoMotion}) {
      ASSERT_EQ(b.payloads.count(topic), 1u) << topic;
      const auto& got = b.payloads.at(topic);
      const auto& want = a.payloads.at(topic);
      // Every sample that arrived is a recorded one, byte for byte, in the recorded order.
      std::size_t j = 0;
      for (const auto& p : got) {
        while (j < want.size() && want[j] != p) ++j;
        ASSERT_LT(j, want.size()) << topic << ": a replayed sample is not a recorded one";
        ++j;
      }
      if (got.size() != want.size()) {
        std::printf("[ replay   ] attempt %d: %s %zu of %zu samples arrived\n", attempt, topic,
                    got.size(), want.size());
        complete = false;
        continue;
      }
      EXPECT_TRUE(got == want) << topic << ": bytes differ";
      // The spacing is kept: the replay took as long as the recording, within 10 %.
      const auto span = [](const std::vector<std::uint64_t>& t) {
        return static_cast<double>(t.back() - t.front()) * 1e-9;
      };
      EXPECT_NEAR(span(b.log_times.at(topic)), span(a.log_times.at(topic)),
                  0.1 * span(a.log_times.at(topic)))
          << topic;
    }
  }
  EXPECT_TRUE(complete) << "no replay of three delivered every sample";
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
  // At most the first scans, when the recording starts with a scan older than its first
  // ego-motion sample (stamp_before_history).
  EXPECT_LE(s1.rejected_total(), 2u);
  EXPECT_EQ(s1.rejected, s2.rejected);
  const Recorded a = read_all(scratch("offline1.mcap")), b = read_all(scratch("offline2.mcap"));
  EXPECT_EQ(a.payloads.at(topics::kPfsMap).size(), s1.maps);
  EXPECT_TRUE(a.payloads == b.payloads) << "two offline replays gave different bytes";
  EXPECT_TRUE(a.log_times == b.log_times);
}

TEST(RecordReplay, PfsdFedTheRecordingOverDdsMakesTheMapsOfflineReplayMakes) {
  const test::fs::path cfg = scratch("pfsd.yaml");
  std::ofstream(cfg) << "service:\n  domain_id: 173\n  transport: loopback\nv2v:\n  enabled: false\n";
  Proc pfsd({(kBin / "pfsd").string(), "--config", cfg.string()}, scratch("pfsd.log"));
  const test::fs::path maps_file = scratch("pfsd-maps.mcap");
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
  const auto live = test::maps_of(maps_file);
  const auto offline = test::maps_of(scratch("offline-maps.mcap"));
  const test::MapAgreement a = test::agreement(live, offline);
  std::printf("[ replay   ] %zu offline maps, %zu from pfsd over DDS, %d matched by stamp, worst "
              "IoU %.4f, %d below 0.99\n",
              offline.size(), live.size(), a.matched, a.worst_iou, a.below_99);
  EXPECT_GT(offline.size(), 60u);
  EXPECT_GE(a.matched, static_cast<int>(offline.size() * 9 / 10));
  EXPECT_EQ(a.below_99, 0);
}

}  // namespace
}  // namespace pfsd
