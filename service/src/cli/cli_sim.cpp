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

#include "geometry_msgs/msg/PoseWithCovarianceStampedPubSubTypes.h"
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
  std::string vehicle = "0";  // index, name or "all"
};

constexpr const char* kEgoFrame = "base_link";
constexpr const char* kSharedFrame = "enu";  // the global pose's frame: the scene's world frame

void print_list() {
  const auto list = list_scenarios();
  std::printf("%-22s %8s %8s  %s\n", "scene", "length", "vehicles", "description");
  for (const auto& s : list)
    std::printf("%-22s %7.1fs %8zu  %s\n", s.name.c_str(), s.duration_s, s.vehicles.size(), s.description.c_str());
  std::printf("\nA scene of several vehicles publishes one with --vehicle K (index or name, default 0)\n"
              "on --domain D, or every vehicle with --vehicle all, vehicle k on domain D + k.\n");
  std::printf("\nsearched:");
  for (const auto& d : scenario_search_dirs()) std::printf(" %s", d.c_str());
  std::printf("\nA path to any scene file works too: pfs sim path/to/scene.yaml\n");
}

// The DDS limits the scene must respect (checked before any entity is made).
// `prefix`: "" for a single-vehicle scene, "vehicles[k]." else.
void check_fits_messages(const pfs::sim::Scenario& sc, const std::string& file, const std::string& prefix) {
  for (std::size_t i = 0; i < sc.radars.size(); ++i)
    if (static_cast<std::size_t>(sc.radars[i].max_detections) > bounds::kRadarDetections)
      throw ConfigError(file, 0, prefix + "sensors.radars[" + std::to_string(i) + "].max_detections",
                        "exceeds the RadarScan bound of " + std::to_string(bounds::kRadarDetections));
  for (std::size_t i = 0; i < sc.cameras.size(); ++i)
    if (std::size_t{sc.cameras[i].width_px} * sc.cameras[i].height_px > bounds::kDisparityPixels)
      throw ConfigError(file, 0, prefix + "sensors.stereo[" + std::to_string(i) + "]",
                        "image larger than the DisparityImage bound of " +
                            std::to_string(bounds::kDisparityPixels) + " pixels");
}

const char* topic_of(pfs::sim::SimEventKind k) {
  switch (k) {
    case pfs::sim::SimEventKind::kEgoMotion: return topics::kEgoMotion;
    case pfs::sim::SimEventKind::kRadarScan: return topics::kRadarScan;
    case pfs::sim::SimEventKind::kDisparityImage: return topics::kDisparity;
    case pfs::sim::SimEventKind::kGlobalPose: return topics::kGlobalPose;
  }
  return "";
}

void print_event(const pfs::sim::Scenario& sc, const pfs::sim::SimEvent& e, pfs::StampNs start_ns,
                 bool several) {
  const double t = static_cast<double>(e.stamp_ns - start_ns) * 1e-9;
  if (several) std::printf("[%s] ", sc.vehicle_name.c_str());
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
    case pfs::sim::SimEventKind::kGlobalPose:
      std::printf("%10.3f %-28s %-16s x=%.2f y=%.2f yaw=%.2f deg sigma_xy=%.2f m\n", t, topic_of(e.kind),
                  kSharedFrame, e.global_pose->pose_in_shared.x_m, e.global_pose->pose_in_shared.y_m,
                  e.global_pose->pose_in_shared.yaw_rad * 180.0 / M_PI, std::sqrt(e.global_pose->var_x_m2));
      break;
  }
}

struct Writers {
  explicit Writers(dds::Participant& p)
      : radar(p, topics::kRadarScan, profiles::kSensorRadarWriter),
        disparity(p, topics::kDisparity, profiles::kSensorDisparityWriter),
        ego(p, topics::kEgoMotion, profiles::kEgoMotionWriter),
        global_pose(p, topics::kGlobalPose, profiles::kGlobalPoseWriter) {}
  dds::Writer<pfs_msgs::msg::RadarScan, pfs_msgs::msg::RadarScanPubSubType> radar;
  dds::Writer<pfs_msgs::msg::DisparityImage, pfs_msgs::msg::DisparityImagePubSubType> disparity;
  dds::Writer<pfs_msgs::msg::EgoMotion, pfs_msgs::msg::EgoMotionPubSubType> ego;
  dds::Writer<geometry_msgs::msg::PoseWithCovarianceStamped, geometry_msgs::msg::PoseWithCovarianceStampedPubSubType>
      global_pose;
  // Messages reused from sample to sample.
  pfs_msgs::msg::RadarScan radar_msg;
  pfs_msgs::msg::DisparityImage disparity_msg;
  pfs_msgs::msg::EgoMotion ego_msg;
  geometry_msgs::msg::PoseWithCovarianceStamped global_pose_msg;
};

// One simulated vehicle and what publishes its streams: its own participant (on domain D + k
// under --vehicle all), so each vehicle's pfsd listens on the usual topics.
struct Lane {
  std::unique_ptr<pfs::sim::Simulator> sim;
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<Writers> writers;
  int domain_id = 0;
  pfs::sim::SimEvent event;  // the next event, not yet published
  bool has_event = false;
};

// --vehicle: the indices to run. Throws ConfigError naming the scene's vehicles otherwise.
std::vector<std::size_t> select_vehicles(const pfs::sim::Scenario& sc, const std::string& arg,
                                         const std::string& file) {
  const std::size_t n = pfs::sim::vehicle_count(sc);
  std::vector<std::size_t> out;
  if (arg == "all") {
    for (std::size_t k = 0; k < n; ++k) out.push_back(k);
    return out;
  }
  if (const auto k = pfs::sim::find_vehicle(sc, arg)) return {*k};
  std::string names;
  for (std::size_t k = 0; k < n; ++k)
    names += (k == 0 ? "" : ", ") + std::to_string(k) + " = " + pfs::sim::vehicle_spec(sc, k).name;
  throw ConfigError(file, 0, "--vehicle",
                    "no vehicle '" + arg + "' in scene '" + sc.name + "' (it has " + names + ", or 'all')");
}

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
  const std::vector<std::size_t> selected = select_vehicles(sc, a.vehicle, path);
  const bool several = pfs::sim::vehicle_count(sc) > 1;
  for (const std::size_t k : selected)
    check_fits_messages(pfs::sim::as_seen_by(sc, k), path, sc.vehicles.empty() ? "" : "vehicles[" + std::to_string(k) + "].");
  if (a.duration_s > 0.0) sc.duration_s = a.duration_s;
  if (selected.size() > 1 && a.dds.domain_id + static_cast<int>(selected.size()) - 1 > 232) {
    std::cerr << "pfs sim: --vehicle all needs domains " << a.dds.domain_id << ".."
              << a.dds.domain_id + static_cast<int>(selected.size()) - 1 << " (max 232)\n";
    return kExitConfigError;
  }
  pfs::sim::SimulatorOptions opt;
  opt.seed = a.seed;
  opt.track_coverage = false;  // ground truth is for tests; publishing does not need it

  std::vector<Lane> lanes(selected.size());
  for (std::size_t i = 0; i < selected.size(); ++i) {
    lanes[i].sim = std::make_unique<pfs::sim::Simulator>(sc, opt, selected[i]);
    lanes[i].domain_id = a.dds.domain_id + (selected.size() > 1 ? static_cast<int>(selected[i]) : 0);
  }
  if (several)
    for (const Lane& l : lanes) {
      const auto& v = l.sim->scenario();
      std::cerr << "pfs sim: vehicle " << l.sim->vehicle_index() << " '" << v.vehicle_name << "' (vehicle_id "
                << v.vehicle_id << ")" << (a.dry_run ? "" : " on domain " + std::to_string(l.domain_id)) << '\n';
    }

  if (!a.dry_run) {
    try {
      a.dds.load();
      for (Lane& l : lanes) {
        DdsCliOptions d = a.dds;
        d.domain_id = l.domain_id;
        l.participant = std::make_unique<dds::Participant>(
            d.participant(several ? "pfs_sim_" + l.sim->scenario().vehicle_name : std::string("pfs_sim")));
        l.writers = std::make_unique<Writers>(*l.participant);
      }
    } catch (const dds::DdsError& e) {
      std::cerr << "pfs sim: DDS: " << e.what() << '\n';
      return kExitFailure;
    }
    if (a.wait_s > 0.0) {
      std::cerr << "pfs sim: waiting up to " << a.wait_s << " s for a subscriber...\n";
      const auto until = Clock::now() + std::chrono::duration<double>(a.wait_s);
      const auto matched = [&] {
        int n = 0;
        for (const Lane& l : lanes) n += l.writers->radar.matched() + l.writers->ego.matched();
        return n;
      };
      while (!stop_requested() && Clock::now() < until && matched() == 0)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  // Stamps: simulated time on top of the wall clock when publishing starts (after the DDS set-up
  // and --wait, which took tenths of a second under load: stamps that old read as latency), so
  // that a daemon sees current stamps (at --rate 1); a scene's own start_stamp_ns offsets them
  // further. The simulators are made anew with that start.
  const pfs::StampNs start_ns =
      sc.start_stamp_ns + std::chrono::duration_cast<std::chrono::nanoseconds>(
                              std::chrono::system_clock::now().time_since_epoch()).count();
  sc.start_stamp_ns = start_ns;
  for (std::size_t i = 0; i < selected.size(); ++i)
    lanes[i].sim = std::make_unique<pfs::sim::Simulator>(sc, opt, selected[i]);

  const bool tty = ::isatty(STDERR_FILENO) != 0;
  std::uint64_t n_ego = 0, n_radar = 0, n_stereo = 0, n_gnss = 0, n_refused = 0;
  const auto wall0 = Clock::now();
  auto next_progress = wall0;
  double sim_time_s = 0.0;
  const auto progress = [&](bool final_line) {
    const double wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();
    std::fprintf(stderr, "%s[pfs sim] %s t=%6.2f/%.2f s (x%.2f) ego %llu radar %llu stereo %llu",
                 tty ? "\r" : "", sc.name.c_str(), sim_time_s, sc.duration_s,
                 wall_s > 0.0 ? sim_time_s / wall_s : 0.0, static_cast<unsigned long long>(n_ego),
                 static_cast<unsigned long long>(n_radar), static_cast<unsigned long long>(n_stereo));
    if (n_gnss > 0) std::fprintf(stderr, " gnss %llu", static_cast<unsigned long long>(n_gnss));
    if (lanes.size() == 1 && lanes[0].writers) {
      const Writers& w = *lanes[0].writers;
      std::fprintf(stderr, " readers %d/%d/%d", w.radar.matched(), w.disparity.matched(), w.ego.matched());
    }
    if (n_refused > 0) std::fprintf(stderr, " refused %llu", static_cast<unsigned long long>(n_refused));
    std::fprintf(stderr, "%s", tty && !final_line ? "   " : "\n");
    std::fflush(stderr);
  };

  for (Lane& l : lanes) l.has_event = l.sim->next(l.event);
  while (!stop_requested()) {
    // The vehicles' streams merged in stamp order (ties: the lower vehicle first).
    Lane* lane = nullptr;
    for (Lane& l : lanes)
      if (l.has_event && (lane == nullptr || l.event.stamp_ns < lane->event.stamp_ns)) lane = &l;
    if (lane == nullptr) break;
    const pfs::sim::SimEvent& e = lane->event;
    const pfs::sim::Scenario& vsc = lane->sim->scenario();
    sim_time_s = std::max(sim_time_s, lane->sim->time_s());
    // Pace by the stamp: at --rate X the event is due X times faster than simulated time.
    if (a.rate > 0.0 && !a.dry_run) {
      const auto due = wall0 + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(static_cast<double>(e.stamp_ns - start_ns) * 1e-9 / a.rate));
      while (!stop_requested() && Clock::now() < due)
        std::this_thread::sleep_until(std::min(due, Clock::now() + std::chrono::milliseconds(50)));
      if (stop_requested()) break;
    }
    Writers* w = lane->writers.get();
    bool ok = true;
    switch (e.kind) {
      case pfs::sim::SimEventKind::kEgoMotion:
        ++n_ego;
        if (w) {
          to_msg(*e.ego_motion, kEgoFrame, w->ego_msg);
          ok = w->ego.write(w->ego_msg);
        }
        break;
      case pfs::sim::SimEventKind::kRadarScan:
        ++n_radar;
        if (w) {
          to_msg(*e.radar_scan, vsc.radars[e.sensor_index].name, w->radar_msg);
          ok = w->radar.write(w->radar_msg);
        }
        break;
      case pfs::sim::SimEventKind::kDisparityImage:
        ++n_stereo;
        if (w) {
          to_msg(*e.disparity, vsc.cameras[e.sensor_index].name, w->disparity_msg);
          ok = w->disparity.write(w->disparity_msg);
        }
        break;
      case pfs::sim::SimEventKind::kGlobalPose:
        ++n_gnss;
        if (w) {
          to_msg(*e.global_pose, kSharedFrame, w->global_pose_msg);
          ok = w->global_pose.write(w->global_pose_msg);
        }
        break;
    }
    if (!ok) ++n_refused;
    if (a.dry_run) {
      print_event(vsc, e, start_ns, several);
    } else if (Clock::now() >= next_progress) {
      progress(false);
      next_progress = Clock::now() + (tty ? std::chrono::milliseconds(250) : std::chrono::milliseconds(5000));
    }
    lane->has_event = lane->sim->next(lane->event);
  }
  if (!a.dry_run) progress(true);
  else
    std::printf("# %s: %llu ego-motion, %llu radar scans, %llu disparity images, %llu global poses over %.2f s"
                " (seed %llu, %zu vehicle(s))\n",
                sc.name.c_str(), static_cast<unsigned long long>(n_ego), static_cast<unsigned long long>(n_radar),
                static_cast<unsigned long long>(n_stereo), static_cast<unsigned long long>(n_gnss), sim_time_s,
                static_cast<unsigned long long>(a.seed), lanes.size());
  return kExitOk;  // an interrupted run is a normal end
}

}  // namespace

void add_sim_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<SimArgs>();
  CLI::App* sub = app.add_subcommand(
      "sim", "Simulate a scenario and publish radar, stereo, ego-motion (and global pose) on the DDS topics");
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
  sub->add_option("--vehicle", args->vehicle,
                  "Which vehicle of a multi-vehicle scene to publish: index or name (on --domain), or 'all' "
                  "(vehicle k on domain D + k); --list shows each scene's vehicle count")
      ->capture_default_str();
  sub->footer(
      "Shipped scenes with several vehicles (V2V): left_turn_v2v (2), country_road_platoon (3),\n"
      "four_way_intersection (4); --list gives every scene's vehicle count. Each vehicle of --vehicle all\n"
      "publishes on its own domain (D + k), with its global pose on rt/vehicle/global_pose (frame \"enu\").");
  sub->callback([args, &exit_code] { exit_code = run(*args); });
}

}  // namespace pfsd::cli
