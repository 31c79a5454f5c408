// End-to-end latency over DDS: the inner-city scene with a stereo camera is published in real
// time (radar, stereo, 100 Hz ego-motion), pfsd runs in this process on its own thread (intra-
// process delivery off, UDP loopback), and a subscriber measures, for every PfsMap, the time from
// the publication of the radar scan it comes from (its stamp is the wall clock at publication)
// to the map's reception. Also reports resident memory at the start and the end of the run.
//
//   build/tests/e2e_latency_bench                      # 20 s
//   PFS_BENCH_SECONDS=600 build/tests/e2e_latency_bench   # the 10-minute memory check
//
// Domain id 170.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>
#include <unistd.h>

#include "pfs/sim/simulator.hpp"
#include "pfs_msgs/msg/DisparityImagePubSubTypes.h"
#include "pfs_msgs/msg/EgoMotionPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapPubSubTypes.h"
#include "pfs_msgs/msg/RadarScanPubSubTypes.h"
#include "pfsd/conversions.hpp"
#include "pfsd/daemon.hpp"
#include "pfsd/dds.hpp"
#include "pfsd/scenario_loader.hpp"
#include "pfsd/topics.hpp"

namespace {

using Clock = std::chrono::steady_clock;

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

double rss_mb() {
  std::ifstream in("/proc/self/statm");
  long pages_total = 0, pages_resident = 0;
  in >> pages_total >> pages_resident;
  return static_cast<double>(pages_resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / 1e6;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

void BM_EndToEndLatency(benchmark::State& state) {
  const char* env = std::getenv("PFS_BENCH_SECONDS");
  const double seconds = env ? std::atof(env) : 20.0;
  const int domain = 170;
  pfsd::dds::load_profiles(PFS_FIXTURE_DIR "/../../config/qos/pfsd_qos.xml");
  const auto cfg = std::filesystem::temp_directory_path() / "pfsd_latency_bench.yaml";
  std::ofstream(cfg) << "service:\n  domain_id: " << domain
                     << "\n  transport: loopback\n  qos_file: " PFS_FIXTURE_DIR
                        "/../../config/qos/pfsd_qos.xml\nv2v:\n  domain_id: "
                     << domain << "\n";

  for (auto _ : state) {
    pfs::sim::Scenario scenario =
        pfsd::load_scenario(pfsd::resolve_scenario("inner_city_stereo"));
    pfs::sim::SimulatorOptions so;
    so.track_coverage = false;
    pfsd::SignalFlags flags;
    pfsd::Daemon daemon(pfsd::load_daemon_config(cfg.string()), flags);
    std::thread pipeline([&] { daemon.run(); });

    pfsd::dds::ParticipantOptions po;
    po.domain_id = domain;
    po.name = "latency.bench";
    po.transport = pfsd::dds::Transport::kLoopbackOnly;
    pfsd::dds::Participant participant(po);
    pfsd::dds::Writer<pfs_msgs::msg::RadarScan, pfs_msgs::msg::RadarScanPubSubType> radar(
        participant, pfsd::topics::kRadarScan, pfsd::profiles::kSensorRadarWriter);
    pfsd::dds::Writer<pfs_msgs::msg::DisparityImage, pfs_msgs::msg::DisparityImagePubSubType>
        disparity(participant, pfsd::topics::kDisparity, pfsd::profiles::kSensorDisparityWriter);
    pfsd::dds::Writer<pfs_msgs::msg::EgoMotion, pfs_msgs::msg::EgoMotionPubSubType> ego(
        participant, pfsd::topics::kEgoMotion, pfsd::profiles::kEgoMotionWriter);
    std::mutex m;
    std::vector<double> latency_ms;
    latency_ms.reserve(100000);
    pfsd::dds::Reader<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType> maps(
        participant, pfsd::topics::kPfsMap, pfsd::profiles::kMapReader,
        [&](const pfs_msgs::msg::PfsMap& msg, const pfsd::dds::fdds::SampleInfo&) {
          pfs::StampNs stamp = 0;
          pfsd::from_msg_time(msg.header().stamp(), stamp);
          std::lock_guard<std::mutex> lock(m);
          latency_ms.push_back(static_cast<double>(wall_ns() - stamp) * 1e-6);
        });
    radar.wait_for_readers(1, std::chrono::seconds(10));
    maps.wait_for_writers(1, std::chrono::seconds(10));

    // Scenes are 20-60 s long: loop the scene, each lap stamped on the wall clock.
    double rss_start = 0.0;
    const auto start = Clock::now();
    pfs_msgs::msg::RadarScan rmsg;
    pfs_msgs::msg::DisparityImage dmsg;
    pfs_msgs::msg::EgoMotion emsg;
    while (std::chrono::duration<double>(Clock::now() - start).count() < seconds) {
      scenario.start_stamp_ns = wall_ns();
      pfs::sim::Simulator sim(scenario, so);
      const auto lap = Clock::now();
      pfs::sim::SimEvent e;
      while (sim.next(e) &&
             std::chrono::duration<double>(Clock::now() - start).count() < seconds) {
        std::this_thread::sleep_until(lap + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>(sim.time_s())));
        switch (e.kind) {
          case pfs::sim::SimEventKind::kEgoMotion:
            pfsd::to_msg(*e.ego_motion, "base_link", emsg);
            ego.write(emsg);
            break;
          case pfs::sim::SimEventKind::kRadarScan: {
            pfs::RadarScan scan = *e.radar_scan;
            scan.stamp_ns = wall_ns();  // stamped at publication: latency = reception - stamp
            pfsd::to_msg(scan, "radar", rmsg);
            radar.write(rmsg);
            break;
          }
          case pfs::sim::SimEventKind::kDisparityImage:
            pfsd::to_msg(*e.disparity, "stereo", dmsg);
            disparity.write(dmsg);
            break;
        }
        if (rss_start == 0.0 && std::chrono::duration<double>(Clock::now() - start).count() > 5) {
          rss_start = rss_mb();  // after warm-up
        }
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const double rss_end = rss_mb();
    flags.stop.store(true);
    pipeline.join();
    std::lock_guard<std::mutex> lock(m);
    state.counters["maps"] = static_cast<double>(latency_ms.size());
    state.counters["latency_p50_ms"] = percentile(latency_ms, 0.5);
    state.counters["latency_p99_ms"] = percentile(latency_ms, 0.99);
    state.counters["rss_after_warmup_MB"] = rss_start;
    state.counters["rss_end_MB"] = rss_end;
    state.counters["overruns"] = static_cast<double>(daemon.stats().overruns);
  }
}
BENCHMARK(BM_EndToEndLatency)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace
