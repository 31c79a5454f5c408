// `pfs sim`: runs a scenario (docs/scenarios.md) and publishes its sensor streams on the
// project's DDS topics in real time, or X times faster, with a progress line.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>

#include "pfs/sim/simulator.hpp"
#include "pfs_msgs/msg/DisparityImagePubSubTypes.h"
#include "pfs_msgs/msg/EgoMotionPubSubTypes.h"
#include "pfs_msgs/msg/RadarScanPubSubTypes.h"
#include "pfsd/cli/cli.hpp"
#include "pfsd/cli/cli_common.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/dds.hpp"
#include "pfsd/dds/msg_bounds.hpp"
#include "pfsd/formats/scenario_loader.hpp"
#include "pfsd/dds/topics.hpp"
#include "pfsd/config/yaml_reader.hpp"

namespace pfsd::cli {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct SimArgs {
  std::string scenario;
  double rate = 1.0;
  double duration_s = 0.0;  // 0: the scene's own
  std::uint64_t seed = 1;
  bool list = false;
  bool dry_run = false;
  DdsCliOptions dds;  // --domain, --transport, --qos: shared by every DDS sub-command
  double wait_s = 0.0;
};

constexpr const char* kEgoFrame = "base_link";

void print_list() {
  const auto list = list_scenarios();
  std::printf("%-20s %8s  %s\n", "scene", "length", "description");
  for (const auto& s : list) std::printf("%-20s %7.1fs  %s\n", s.name.c_str(), s.duration_s, s.description.c_str());
  std::printf("\nsearched:");
  for (const auto& d : scenario_search_dirs()) std::printf(" %s", d.c_str());
  std::printf("\nA path to any scene file works too: pfs sim path/to/scene.yaml\n");
}

// The DDS limits the scene must respect (checked before any entity is made).
void check_fits_messages(const pfs::sim::Scenario& sc, const std::string& file) {
  for (std::size_t i = 0; i < sc.radars.size(); ++i)
    if (static_cast<std::size_t>(sc.radars[i].max_detections) > bounds::kRadarDetections)
      throw ConfigError(file, 0, "sensors.radars[" + std::to_string(i) + "].max_detections",
                        "exceeds the RadarScan bound of " + std::to_string(bounds::kRadarDetections));
  for (std::size_t i = 0; i < sc.cameras.size(); ++i)
    if (std::size_t{sc.cameras[i].width_px} * sc.cameras[i].height_px > bounds::kDisparityPixels)
      throw ConfigError(file, 0, "sensors.stereo[" + std::to_string(i) + "]",
                        "image larger than the DisparityImage bound of " +
                            std::to_string(bounds::kDisparityPixels) + " pixels");
}

const char* topic_of(pfs::sim::SimEventKind k) {
  switch (k) {
    case pfs::sim::SimEventKind::kEgoMotion: return topics::kEgoMotion;
    case pfs::sim::SimEventKind::kRadarScan: return topics::kRadarScan;
    case pfs::sim::SimEventKind::kDisparityImage: return topics::kDisparity;
  }
  return "";
}

void print_event(const pfs::sim::Scenario& sc, const pfs::sim::SimEvent& e, pfs::StampNs start_ns) {
  const double t = static_cast<double>(e.stamp_ns - start_ns) * 1e-9;
  switch (e.kind) {
    case pfs::sim::SimEventKind::kEgoMotion:
      std::printf("%10.3f %-28s %-16s speed=%.3f m/s yaw_rate=%.4f rad/s\n", t, topic_of(e.kind), kEgoFrame,
                  e.ego_motion->speed_mps, e.ego_motion->yaw_rate_radps);
      break;
    case pfs::sim::SimEventKind::kRadarScan:
      std::printf("%10.3f %-28s %-16s detections=%zu\n", t, topic_of(e.kind), sc.radars[e.sensor_index].name.c_str(),
                  e.radar_scan->detections.size());
      break;
    case pfs::sim::SimEventKind::kDisparityImage: {
      std::size_t valid = 0;
      for (auto v : e.disparity->data) valid += v != e.disparity->invalid_value ? 1 : 0;
      std::printf("%10.3f %-28s %-16s %ux%u valid=%.1f%%\n", t, topic_of(e.kind),
                  sc.cameras[e.sensor_index].name.c_str(), e.disparity->width, e.disparity->height,
                  100.0 * static_cast<double>(valid) / static_cast<double>(e.disparity->data.size()));
      break;
    }
  }
}

struct Writers {
  explicit Writers(dds::Participant& p)
      : radar(p, topics::kRadarScan, profiles::kSensorRadarWriter),
        disparity(p, topics::kDisparity, profiles::kSensorDisparityWriter),
        ego(p, topics::kEgoMotion, profiles::kEgoMotionWriter) {}
  dds::Writer<pfs_msgs::msg::RadarScan, pfs_msgs::msg::RadarScanPubSubType> radar;
  dds::Writer<pfs_msgs::msg::DisparityImage, pfs_msgs::msg::DisparityImagePubSubType> disparity;
  dds::Writer<pfs_msgs::msg::EgoMotion, pfs_msgs::msg::EgoMotionPubSubType> ego;
  // Messages reused from sample to sample.
  pfs_msgs::msg::RadarScan radar_msg;
  pfs_msgs::msg::DisparityImage disparity_msg;
  pfs_msgs::msg::EgoMotion ego_msg;
};

int run(const SimArgs& a) {
  install_stop_handler();
  if (a.list) {
    print_list();
    return kExitOk;
  }
  if (a.scenario.empty()) {
    std::cerr << "pfs sim: give a SCENARIO (name or file), or --list\n";
    return kExitConfigError;
  }
  const std::string path = resolve_scenario(a.scenario);
  pfs::sim::Scenario sc = load_scenario(path);
  check_fits_messages(sc, path);
  if (a.duration_s > 0.0) sc.duration_s = a.duration_s;
  pfs::sim::SimulatorOptions opt;
  opt.seed = a.seed;
  opt.track_coverage = false;  // ground truth is for tests; publishing does not need it

  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<Writers> writers;
  if (!a.dry_run) {
    try {
      a.dds.load();
      participant = std::make_unique<dds::Participant>(a.dds.participant("pfs_sim"));
      writers = std::make_unique<Writers>(*participant);
    } catch (const dds::DdsError& e) {
      std::cerr << "pfs sim: DDS: " << e.what() << '\n';
      return kExitFailure;
    }
    if (a.wait_s > 0.0) {
      std::cerr << "pfs sim: waiting up to " << a.wait_s << " s for a subscriber...\n";
      const auto until = Clock::now() + std::chrono::duration<double>(a.wait_s);
      while (!stop_requested() && Clock::now() < until && writers->radar.matched() + writers->ego.matched() == 0)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  // Stamps: simulated time on top of the wall clock when publishing starts (after the DDS set-up
  // and --wait, which took tenths of a second under load: stamps that old read as latency), so
  // that a daemon sees current stamps (at --rate 1); a scene's own start_stamp_ns offsets them
  // further.
  const pfs::StampNs start_ns =
      sc.start_stamp_ns + std::chrono::duration_cast<std::chrono::nanoseconds>(
                              std::chrono::system_clock::now().time_since_epoch()).count();
  sc.start_stamp_ns = start_ns;
  pfs::sim::Simulator sim(sc, opt);

  const bool tty = ::isatty(STDERR_FILENO) != 0;
  std::uint64_t n_ego = 0, n_radar = 0, n_stereo = 0, n_refused = 0;
  const auto wall0 = Clock::now();
  auto next_progress = wall0;
  pfs::sim::SimEvent e;
  const auto progress = [&](bool final_line) {
    const double wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();
    std::fprintf(stderr, "%s[pfs sim] %s t=%6.2f/%.2f s (x%.2f) ego %llu radar %llu stereo %llu",
                 tty ? "\r" : "", sc.name.c_str(), sim.time_s(), sc.duration_s,
                 wall_s > 0.0 ? sim.time_s() / wall_s : 0.0, static_cast<unsigned long long>(n_ego),
                 static_cast<unsigned long long>(n_radar), static_cast<unsigned long long>(n_stereo));
    if (writers)
      std::fprintf(stderr, " readers %d/%d/%d", writers->radar.matched(), writers->disparity.matched(),
                   writers->ego.matched());
    if (n_refused > 0) std::fprintf(stderr, " refused %llu", static_cast<unsigned long long>(n_refused));
    std::fprintf(stderr, "%s", tty && !final_line ? "   " : "\n");
    std::fflush(stderr);
  };

  while (!stop_requested() && sim.next(e)) {
    // Pace by the stamp: at --rate X the event is due X times faster than simulated time.
    if (a.rate > 0.0 && !a.dry_run) {
      const auto due = wall0 + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(static_cast<double>(e.stamp_ns - start_ns) * 1e-9 / a.rate));
      while (!stop_requested() && Clock::now() < due)
        std::this_thread::sleep_until(std::min(due, Clock::now() + std::chrono::milliseconds(50)));
      if (stop_requested()) break;
    }
    bool ok = true;
    switch (e.kind) {
      case pfs::sim::SimEventKind::kEgoMotion:
        ++n_ego;
        if (writers) {
          to_msg(*e.ego_motion, kEgoFrame, writers->ego_msg);
          ok = writers->ego.write(writers->ego_msg);
        }
        break;
      case pfs::sim::SimEventKind::kRadarScan:
        ++n_radar;
        if (writers) {
          to_msg(*e.radar_scan, sc.radars[e.sensor_index].name, writers->radar_msg);
          ok = writers->radar.write(writers->radar_msg);
        }
        break;
      case pfs::sim::SimEventKind::kDisparityImage:
        ++n_stereo;
        if (writers) {
          to_msg(*e.disparity, sc.cameras[e.sensor_index].name, writers->disparity_msg);
          ok = writers->disparity.write(writers->disparity_msg);
        }
        break;
    }
    if (!ok) ++n_refused;
    if (a.dry_run) {
      print_event(sc, e, start_ns);
    } else if (Clock::now() >= next_progress) {
      progress(false);
      next_progress = Clock::now() + (tty ? std::chrono::milliseconds(250) : std::chrono::milliseconds(5000));
    }
  }
  if (!a.dry_run) progress(true);
  else
    std::printf("# %s: %llu ego-motion, %llu radar scans, %llu disparity images over %.2f s (seed %llu)\n",
                sc.name.c_str(), static_cast<unsigned long long>(n_ego), static_cast<unsigned long long>(n_radar),
                static_cast<unsigned long long>(n_stereo), sim.time_s(), static_cast<unsigned long long>(a.seed));
  return kExitOk;  // an interrupted run is a normal end
}

}  // namespace

void add_sim_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<SimArgs>();
  CLI::App* sub = app.add_subcommand(
      "sim", "Simulate a scenario and publish radar, stereo and ego-motion on the DDS topics");
  sub->add_option("scenario", args->scenario, "Shipped scene name (see --list) or a scene file");
  sub->add_option("--rate", args->rate, "Speed-up over real time; 0 = as fast as possible")
      ->check(CLI::Range(0.0, 1000.0));
  sub->add_option("--duration", args->duration_s, "Simulated seconds (default: the scene's)")
      ->check(CLI::Range(0.001, 3600.0));
  sub->add_option("--seed", args->seed, "Seed of every random draw (same seed, same streams)");
  sub->add_flag("--list", args->list, "List the shipped scenes");
  sub->add_flag("--dry-run", args->dry_run, "Print what would be published, one line per sample, without DDS");
  args->dds.add_to(*sub);
  sub->add_option("--wait", args->wait_s, "Seconds to wait for a subscriber before starting")
      ->check(CLI::Range(0.0, 3600.0));
  sub->callback([args, &exit_code] { exit_code = run(*args); });
}

}  // namespace pfsd::cli
