// End-to-end latency over DDS: the inner-city scene with a stereo camera is published in real
// time (two radars at 15.4 Hz each, the stereo camera at 30 Hz, 100 Hz ego-motion), pfsd runs
// in this process on its own thread (intra-process delivery off, UDP loopback), and a
// subscriber measures, for every PfsMap, the time from the publication of the radar scan it
// comes from (its stamp is the wall clock at publication) to the map's reception. Counters also
// split that time (DDS in, queue wait, processing, map write: pfsd's DaemonStats; DDS out: the
// map's source timestamp to its reception), give the load average (the machine is shared), and
// resident memory sampled every 10 s after a 5 s warm-up (start, end, max; the series on stdout).
//
//   build/tests/e2e_latency_bench                      # 20 s
//   PFS_BENCH_SECONDS=600 build/tests/e2e_latency_bench   # the 10-minute memory check
//   PFS_BENCH_EXTRAPOLATION_S=0 build/tests/e2e_latency_bench  # before: scans wait for
//       the ego-motion sample after them (ego_motion.max_extrapolation_s = 0)
//   PFS_BENCH_FIFO=10 build/tests/e2e_latency_bench       # real time, as deployed: pfsd with
//       realtime.fifo_priority 10 (its DDS threads at 9), and the sensor side and the subscriber
//       (this thread and the bench's participant) on SCHED_FIFO 9 too, as sensor drivers and an
//       ADAS consumer in a vehicle would be; the machine's other load stays at normal priority.
//
// Domain id 170.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>
#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include "pfs/sim/simulator.hpp"
#include "pfs_msgs/msg/DisparityImagePubSubTypes.h"
#include "pfs_msgs/msg/EgoMotionPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapPubSubTypes.h"
#include "pfs_msgs/msg/RadarScanPubSubTypes.h"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/daemon/daemon.hpp"
#include "pfsd/dds/dds.hpp"
#include "pfsd/formats/scenario_loader.hpp"
#include "pfsd/dds/topics.hpp"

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

/// SCHED_FIFO for the calling thread (and the threads it creates from now on); false when the
/// process may not.
bool set_fifo(int priority) {
  sched_param param{};
  param.sched_priority = priority;
  return pthread_setschedparam(pthread_self(), SCHED_FIFO, &param) == 0;
}

void BM_EndToEndLatency(benchmark::State& state) {
  const char* env = std::getenv("PFS_BENCH_SECONDS");
  const double seconds = env ? std::atof(env) : 20.0;
  const char* fifo_env = std::getenv("PFS_BENCH_FIFO");
  const int fifo_priority = fifo_env ? std::atoi(fifo_env) : 0;
  const char* extrapolation_env = std::getenv("PFS_BENCH_EXTRAPOLATION_S");
  const double extrapolation_s = extrapolation_env ? std::atof(extrapolation_env) : 0.05;
  const int domain = 170;
  pfsd::dds::load_profiles(PFS_FIXTURE_DIR "/../../config/qos/pfsd_qos.xml");
  const auto cfg = std::filesystem::temp_directory_path() / "pfsd_latency_bench.yaml";
  std::ofstream(cfg) << "service:\n  domain_id: " << domain
                     << "\n  transport: loopback\n  qos_file: " PFS_FIXTURE_DIR
                        "/../../config/qos/pfsd_qos.xml\nv2v:\n  domain_id: "
                     << domain << "\nrealtime:\n  fifo_priority: " << fifo_priority
                     << "\nego_motion:\n  max_extrapolation_s: " << extrapolation_s << "\n";

  for (auto _ : state) {
    pfs::sim::Scenario scenario =
        pfsd::load_scenario(pfsd::resolve_scenario("inner_city_stereo"));
    for (auto& cam : scenario.cameras) cam.period_ns = 33'333'333;  // 30 Hz (the scene has 20)
    pfs::sim::SimulatorOptions so;
    so.track_coverage = false;
    pfsd::SignalFlags flags;
    pfsd::Daemon daemon(pfsd::load_daemon_config(cfg.string()), flags);
    std::thread pipeline([&] { daemon.run(); });

    if (fifo_priority > 1 && !set_fifo(fifo_priority - 1)) {
      state.SkipWithError("PFS_BENCH_FIFO: SCHED_FIFO not allowed");
      flags.stop.store(true);
      pipeline.join();
      return;
    }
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
    // Storage for every map of the run, touched now: vectors that grew during the run would
    // add their pages to the resident memory being measured.
    const auto max_maps = static_cast<std::size_t>(std::max(60.0, seconds) * 40.0);
    std::vector<double> latency_ms(max_maps, 0.0), dds_out_ms(max_maps, 0.0),
        window_ms(max_maps, 0.0);
    std::size_t maps_received = 0, window_start = 0;
    pfsd::dds::Reader<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType> maps(
        participant, pfsd::topics::kPfsMap, pfsd::profiles::kMapReader,
        [&](const pfs_msgs::msg::PfsMap& msg, const pfsd::dds::fdds::SampleInfo& info) {
          const std::int64_t now = wall_ns();
          pfs::StampNs stamp = 0;
          pfsd::from_msg_time(msg.header().stamp(), stamp);
          const auto written = static_cast<std::int64_t>(info.source_timestamp.seconds()) *
                                   1'000'000'000 +
                               info.source_timestamp.nanosec();
          std::lock_guard<std::mutex> lock(m);
          if (maps_received == latency_ms.size()) return;
          latency_ms[maps_received] = static_cast<double>(now - stamp) * 1e-6;
          dds_out_ms[maps_received] = static_cast<double>(now - written) * 1e-6;
          ++maps_received;
        });
    radar.wait_for_readers(1, std::chrono::seconds(10));
    maps.wait_for_writers(1, std::chrono::seconds(10));

    // Scenes are 20-60 s long: loop the scene, each lap stamped on the wall clock.
    double load_start[3] = {0, 0, 0}, load_end[3] = {0, 0, 0};
    getloadavg(load_start, 3);
    double rss_start = 0.0, rss_max = 0.0;
    auto next_rss = Clock::now() + std::chrono::seconds(5);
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
            // By the radar's name, as pfs sim: pfsd checks its geometry by frame_id.
            pfsd::to_msg(scan, sim.scenario().radars[e.sensor_index].name, rmsg);
            radar.write(rmsg);
            break;
          }
          case pfs::sim::SimEventKind::kDisparityImage:
            pfsd::to_msg(*e.disparity, "stereo", dmsg);
            disparity.write(dmsg);
            break;
          case pfs::sim::SimEventKind::kGlobalPose:  // the bench scene has no GNSS
            break;
        }
        if (Clock::now() >= next_rss) {  // after the warm-up, then every 10 s
          const double rss = rss_mb();
          if (rss_start == 0.0) rss_start = rss;
          rss_max = std::max(rss_max, rss);
          // Latency of the maps since the last sample, so a disturbance can be placed in time.
          double p50 = 0.0, p99 = 0.0, worst = 0.0;
          std::size_t n = 0;
          {
            std::lock_guard<std::mutex> lock(m);
            n = maps_received - window_start;
            std::copy(latency_ms.begin() + static_cast<std::ptrdiff_t>(window_start),
                      latency_ms.begin() + static_cast<std::ptrdiff_t>(maps_received),
                      window_ms.begin());
            window_start = maps_received;
          }
          if (n > 0) {
            const auto end = window_ms.begin() + static_cast<std::ptrdiff_t>(n);
            std::sort(window_ms.begin(), end);
            p50 = window_ms[(n - 1) / 2];
            p99 = window_ms[static_cast<std::size_t>(0.99 * static_cast<double>(n - 1) + 0.5)];
            worst = window_ms[n - 1];
          }
          double load[3] = {0, 0, 0};
          getloadavg(load, 3);
          std::printf("t=%.0f s rss %.2f MB, %zu maps, latency p50 %.2f p99 %.2f max %.2f ms, "
                      "load %.2f\n",
                      std::chrono::duration<double>(Clock::now() - start).count(), rss, n, p50,
                      p99, worst, load[0]);
          std::fflush(stdout);
          next_rss += std::chrono::seconds(10);
        }
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const double rss_end = rss_mb();
    getloadavg(load_end, 3);
    flags.stop.store(true);
    pipeline.join();
    if (fifo_priority > 1) {
      sched_param normal{};
      pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
    }
    std::lock_guard<std::mutex> lock(m);
    const pfsd::DaemonStats& st = daemon.stats();
    const double parts = std::max<double>(1.0, static_cast<double>(st.latency_samples.load()));
    auto mean_ms = [&](const std::atomic<std::int64_t>& sum_ns) {
      return static_cast<double>(sum_ns.load()) * 1e-6 / parts;
    };
    latency_ms.resize(maps_received);
    dds_out_ms.resize(maps_received);
    state.counters["maps"] = static_cast<double>(maps_received);
    state.counters["latency_p50_ms"] = percentile(latency_ms, 0.5);
    state.counters["latency_p99_ms"] = percentile(latency_ms, 0.99);
    state.counters["mean_dds_in_ms"] = mean_ms(st.dds_in_ns_sum);
    state.counters["mean_queue_wait_ms"] = mean_ms(st.queue_wait_ns_sum);
    state.counters["mean_processing_ms"] = mean_ms(st.processing_ns_sum);
    state.counters["mean_map_write_ms"] = mean_ms(st.map_write_ns_sum);
    state.counters["dds_out_p50_ms"] = percentile(dds_out_ms, 0.5);
    state.counters["dds_out_p99_ms"] = percentile(dds_out_ms, 0.99);
    state.counters["load1_start"] = load_start[0];
    state.counters["load1_end"] = load_end[0];
    state.counters["rss_after_warmup_MB"] = rss_start;
    state.counters["rss_end_MB"] = rss_end;
    state.counters["rss_max_MB"] = std::max(rss_max, rss_end);
    state.counters["overruns"] = static_cast<double>(st.overruns);
    state.counters["fifo_priority"] = fifo_priority;
    state.counters["max_extrapolation_s"] = extrapolation_s;
  }
}
BENCHMARK(BM_EndToEndLatency)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace
