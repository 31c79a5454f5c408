// SIGHUP under a hostile configuration file (issue #18, defect 10): pfsd reads and checks the
// file off the pipeline thread, so a read that takes long (here a FIFO whose writer holds it
// open, standing in for a 50 MB file that took 8 s) stops neither the maps nor the watchdog, and
// the ego-motion history does not restart. A file that is then rejected keeps the old options.
//
// Domain id of this file: 196.
#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "pfs/sim/simulator.hpp"
#include "pfs_msgs/msg/EgoMotionPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapPubSubTypes.h"
#include "pfs_msgs/msg/RadarScanPubSubTypes.h"
#include "pfs_msgs/msg/StatusPubSubTypes.h"
#include "pfsd/daemon/daemon.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/dds.hpp"
#include "pfsd/dds/topics.hpp"
#include "pfsd/formats/scenario_loader.hpp"
#include "support/dds_peer.hpp"

namespace pfsd {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr int kDomain = 196;
const std::string kQos = PFS_SOURCE_DIR "/config/qos/pfsd_qos.xml";

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

/// A unix datagram socket standing in for systemd's notify socket; counts WATCHDOG=1.
class NotifySocket {
 public:
  explicit NotifySocket(const fs::path& path) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    const std::string p = path.string();
    if (fd_ < 0 || p.size() >= sizeof(addr.sun_path)) throw std::runtime_error("notify socket");
    std::memcpy(addr.sun_path, p.c_str(), p.size() + 1);
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0)
      throw std::runtime_error("bind notify socket");
    thread_ = std::thread([this] {
      std::array<char, 4096> buf{};
      while (!stop_.load()) {
        pollfd pfd{fd_, POLLIN, 0};
        if (::poll(&pfd, 1, 50) <= 0) continue;
        const ssize_t n = ::recv(fd_, buf.data(), buf.size(), 0);
        if (n > 0 && std::string(buf.data(), static_cast<std::size_t>(n)).find("WATCHDOG=1") !=
                         std::string::npos) {
          ++watchdogs_;
        }
      }
    });
  }
  ~NotifySocket() {
    stop_.store(true);
    thread_.join();
    ::close(fd_);
  }
  int watchdogs() const { return watchdogs_.load(); }

 private:
  int fd_ = -1;
  std::atomic<bool> stop_{false};
  std::atomic<int> watchdogs_{0};
  std::thread thread_;
};

/// The test's side of DDS: the sensor writers, map and status readers.
class Peer {
 public:
  Peer()
      : participant_(options()),
        radar_(participant_, topics::kRadarScan, profiles::kSensorRadarWriter),
        ego_(participant_, topics::kEgoMotion, profiles::kEgoMotionWriter),
        maps_(participant_, topics::kPfsMap, profiles::kMapReader,
              [this](const pfs_msgs::msg::PfsMap&, const dds::fdds::SampleInfo&) { ++map_count_; }),
        status_(participant_, topics::kStatus, profiles::kStatusReader,
                [this](const pfs_msgs::msg::Status& s, const dds::fdds::SampleInfo&) {
                  std::lock_guard<std::mutex> lock(mutex_);
                  last_status_ = s;
                }) {}

  static dds::ParticipantOptions options() {
    return pfs_test::loopback_participant(kDomain, "reload.peer");
  }
  bool wait_matched() {
    return radar_.wait_for_readers(1, 10s) && ego_.wait_for_readers(1, 10s) &&
           maps_.wait_for_writers(1, 10s) && status_.wait_for_writers(1, 10s);
  }
  void publish(const pfs::sim::SimEvent& e) {
    if (e.kind == pfs::sim::SimEventKind::kEgoMotion) {
      to_msg(*e.ego_motion, "base_link", ego_msg_);
      ego_.write(ego_msg_);
    } else if (e.kind == pfs::sim::SimEventKind::kRadarScan) {
      to_msg(*e.radar_scan, "radar", radar_msg_);
      radar_.write(radar_msg_);
    }
  }
  /// Rejections of one topic in the latest Status, by reason.
  std::map<std::string, std::uint64_t> rejected(const std::string& topic) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::map<std::string, std::uint64_t> out;
    if (!last_status_) return out;
    for (const auto& in : last_status_->inputs()) {
      if (std::string(in.topic().c_str()) != topic) continue;
      for (const auto& rc : in.rejected()) out[rc.reason().c_str()] += rc.count();
    }
    return out;
  }
  bool has_status() {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_status_.has_value();
  }
  int maps() const { return map_count_.load(); }

 private:
  // What the readers' callbacks touch first: a reader may call back while it is being made.
  std::atomic<int> map_count_{0};
  std::mutex mutex_;
  std::optional<pfs_msgs::msg::Status> last_status_;
  dds::Participant participant_;
  dds::Writer<pfs_msgs::msg::RadarScan, pfs_msgs::msg::RadarScanPubSubType> radar_;
  dds::Writer<pfs_msgs::msg::EgoMotion, pfs_msgs::msg::EgoMotionPubSubType> ego_;
  dds::Reader<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType> maps_;
  dds::Reader<pfs_msgs::msg::Status, pfs_msgs::msg::StatusPubSubType> status_;
  pfs_msgs::msg::RadarScan radar_msg_;
  pfs_msgs::msg::EgoMotion ego_msg_;
};

/// Waits until `done` or `timeout`; true when done.
template <class F>
bool wait_until(F&& done, std::chrono::milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  while (!done()) {
    if (Clock::now() > until) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

TEST(Reload, ASlowFileStopsNeitherMapsNorWatchdogAndKeepsTheEgoHistory) {
  std::string t = (fs::temp_directory_path() / "pfsd-reload-XXXXXX").string();
  ASSERT_NE(::mkdtemp(t.data()), nullptr);
  const fs::path dir = t;
  struct Cleanup {
    fs::path dir;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  } cleanup{dir};

  const std::string base = "service:\n  domain_id: " + std::to_string(kDomain) +
                           "\n  transport: loopback\n  status_period_s: 0.2\n  qos_file: " + kQos +
                           "\npipeline:\n  check_future_stamps: false\n  cycle_budget_ms: 1000\n"
                           "v2v:\n  enabled: false\n";
  std::ofstream(dir / "pfsd.yaml") << base;
  DaemonConfig config = load_daemon_config((dir / "pfsd.yaml").string());
  // Reloads read a FIFO: its read lasts as long as the test holds the writer.
  const fs::path fifo = dir / "pfsd.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  config.path = fifo.string();

  // systemd's side: a notify socket and a watchdog of 200 ms (fed every 50 ms).
  const NotifySocket notify(dir / "notify.sock");
  // sd_notify() reads NOTIFY_SOCKET at every call: set for as long as the daemon runs.
  ::setenv("NOTIFY_SOCKET", (dir / "notify.sock").c_str(), 1);
  ::setenv("WATCHDOG_USEC", "200000", 1);
  struct Unset {
    ~Unset() {
      ::unsetenv("NOTIFY_SOCKET");
      ::unsetenv("WATCHDOG_USEC");
    }
  } unset_env;
  SignalFlags flags;
  Daemon daemon(std::move(config), flags);
  std::thread pipeline([&] { daemon.run(); });
  struct Stop {
    SignalFlags& flags;
    std::thread& t;
    fs::path fifo;
    ~Stop() {
      flags.stop.store(true);
      // Should a regression block a thread opening the FIFO, a writer that comes and goes
      // releases it (an EOF), so the test fails instead of hanging.
      const int w = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);
      if (w >= 0) ::close(w);
      if (t.joinable()) t.join();
    }
  } stop_daemon{flags, pipeline, fifo};

  Peer peer;
  ASSERT_TRUE(peer.wait_matched());
  pfs::sim::Scenario scenario = load_scenario(resolve_scenario("inner_city"));
  scenario.start_stamp_ns = wall_ns();
  pfs::sim::Simulator sim(scenario, pfs::sim::SimulatorOptions{});
  std::atomic<bool> stop_play{false};
  std::thread player([&] {  // real time: ego-motion at 100 Hz, two radars
    pfs::sim::SimEvent e;
    const auto start = Clock::now();
    while (!stop_play.load() && sim.next(e)) {
      std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>(sim.time_s())));
      peer.publish(e);
    }
  });
  struct Join {
    std::atomic<bool>& stop;
    std::thread& t;
    ~Join() {
      stop.store(true);
      if (t.joinable()) t.join();
    }
  } join_player{stop_play, player};

  const DaemonStats& stats = daemon.stats();
  ASSERT_TRUE(wait_until([&] { return stats.maps_published >= 10; }, 10s)) << "no maps";

  // SIGHUP while the file's writer has not finished: the read goes on and on.
  const int writer = ::open(fifo.c_str(), O_RDWR | O_CLOEXEC);
  ASSERT_GE(writer, 0);
  const std::uint64_t maps_at_signal = stats.maps_published;
  const std::uint64_t cycles_at_signal = stats.cycles;
  const int watchdogs_at_signal = notify.watchdogs();
  flags.reload.store(true);
  // Before: the pipeline thread read the file itself, and no map came until the read ended.
  const bool maps_flowed =
      wait_until([&] { return stats.maps_published >= maps_at_signal + 30; }, 5s);
  EXPECT_TRUE(maps_flowed) << "maps stopped during the reload: " << maps_at_signal << " -> "
                           << stats.maps_published;
  EXPECT_GE(stats.cycles, cycles_at_signal + 30);
  EXPECT_GE(notify.watchdogs(), watchdogs_at_signal + 10)
      << "the watchdog was not fed during the reload";
  EXPECT_EQ(stats.reloads, 0u) << "the reload cannot have finished: its file is not written yet";

  // The writer finishes: a valid file with a new extractor setting is swapped in.
  const std::string text = base + "extractor:\n  control_points: 60\n";
  ASSERT_EQ(::write(writer, text.data(), text.size()), static_cast<ssize_t>(text.size()));
  ::close(writer);
  ASSERT_TRUE(wait_until([&] { return stats.reloads >= 1; }, 5s));
  EXPECT_EQ(stats.reloads_rejected, 0u);
  EXPECT_EQ(stats.control_points, 60);

  // An empty file (the FIFO without a writer reads as one) is rejected; the options stay.
  flags.reload.store(true);
  ASSERT_TRUE(wait_until([&] { return stats.reloads >= 2; }, 5s));
  EXPECT_EQ(stats.reloads_rejected, 1u);
  EXPECT_EQ(stats.control_points, 60);

  // The ego-motion history never restarted: no sample was dropped for a full queue (refused or
  // evicting the oldest), none came after a gap. Before, the held read filled the queue within
  // a second and the history restarted after it.
  const std::uint64_t maps_before = stats.maps_published;
  ASSERT_TRUE(wait_until([&] { return stats.maps_published >= maps_before + 10; }, 5s));
  std::this_thread::sleep_for(500ms);  // a Status after the last reload
  ASSERT_TRUE(peer.has_status());
  const auto ego = peer.rejected(topics::kEgoMotion);
  for (const char* reason : {"queue_overflow", "queue_evicted", "stamp_gap"}) {
    EXPECT_EQ(ego.count(reason) ? ego.at(reason) : 0u, 0u) << reason;
  }
  std::printf("[ reload   ] %llu maps, %d watchdog kicks, %llu reloads (%llu rejected)\n",
              static_cast<unsigned long long>(stats.maps_published.load()), notify.watchdogs(),
              static_cast<unsigned long long>(stats.reloads.load()),
              static_cast<unsigned long long>(stats.reloads_rejected.load()));
}

}  // namespace
}  // namespace pfsd
