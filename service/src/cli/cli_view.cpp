// `pfs view`: subscribes to rt/pfs/map and rt/pfs/grid and writes PNG frames of the live map over
// the debug grid, the way the paper's Fig. 4 shows it (needs pfsd with service.debug_grid: true;
// without a grid the map is drawn over an unknown background).
#include <atomic>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <optional>
#include <thread>

#include "nav_msgs/msg/OccupancyGridPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapPubSubTypes.h"
#include "pfsd/cli/cli.hpp"
#include "pfsd/cli/cli_common.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/formats/map_render.hpp"
#include "pfsd/dds/topics.hpp"

namespace pfsd::cli {
namespace {

struct ViewArgs {
  DdsCliOptions dds;
  std::string out_dir = "pfs-view";
  double period_s = 1.0;
  int frames = 0;
  double timeout_s = 0.0;
};

/// The grid as free probabilities (the renderer's input), from nav_msgs occupancy.
void to_free(const OccupancyGridData& g, std::vector<float>& free) {
  free.resize(g.data.size());
  for (std::size_t i = 0; i < g.data.size(); ++i) {
    free[i] = g.data[i] < 0 ? 0.5f : 1.0f - static_cast<float>(g.data[i]) / 100.0f;
  }
}

int run_view(const ViewArgs& a) {
  a.dds.load();
  std::filesystem::create_directories(a.out_dir);
  dds::Participant participant(a.dds.participant("pfs.view"));
  std::mutex m;
  std::optional<pfs::PfsMap> map;
  std::optional<OccupancyGridData> grid;
  dds::Reader<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType> map_reader(
      participant, topics::kPfsMap, profiles::kMapReader,
      [&](const pfs_msgs::msg::PfsMap& msg, const dds::fdds::SampleInfo&) {
        pfs::PfsMap decoded;
        if (from_msg(msg, decoded).has_value()) return;
        std::lock_guard<std::mutex> lock(m);
        map = std::move(decoded);
      });
  dds::Reader<nav_msgs::msg::OccupancyGrid, nav_msgs::msg::OccupancyGridPubSubType> grid_reader(
      participant, topics::kGrid, profiles::kGridReader,
      [&](const nav_msgs::msg::OccupancyGrid& msg, const dds::fdds::SampleInfo&) {
        OccupancyGridData decoded;
        if (from_msg(msg, decoded).has_value()) return;
        std::lock_guard<std::mutex> lock(m);
        grid = std::move(decoded);
      });

  int written = 0;
  std::vector<float> free;
  const auto start = std::chrono::steady_clock::now();
  auto next = start;
  while (!stop_requested() && (a.frames <= 0 || written < a.frames)) {
    if (a.timeout_s > 0 && std::chrono::steady_clock::now() - start >
                               std::chrono::duration<double>(a.timeout_s)) {
      break;
    }
    std::this_thread::sleep_until(next);
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(a.period_s));
    std::optional<pfs::PfsMap> map_copy;
    std::optional<OccupancyGridData> grid_copy;
    {
      std::lock_guard<std::mutex> lock(m);
      map_copy = map;
      grid_copy = grid;
    }
    if (!map_copy) continue;
    // Draw in the world frame: the map's geometry moved by its pose, over the grid (which is
    // world-aligned), or over an unknown 80 m square around the vehicle when there is no grid.
    const pfs::Pose2& pose = map_copy->map_pose_in_world;
    const pfs::PfsMap world = pfs::transformed(*map_copy, pose);
    pfs::GridView view;
    if (grid_copy) {
      to_free(*grid_copy, free);
      view = {free.data(), static_cast<int>(grid_copy->width), static_cast<int>(grid_copy->height),
              static_cast<std::ptrdiff_t>(grid_copy->width), grid_copy->resolution_m,
              pfs::Vec2(grid_copy->origin.x_m, grid_copy->origin.y_m)};
    } else {
      free.assign(500 * 500, 0.5f);
      view = {free.data(), 500, 500, 500, 0.16, pose.position() - pfs::Vec2(40, 40)};
    }
    char name[64];
    std::snprintf(name, sizeof name, "frame_%04d.png", written);
    const std::string path = (std::filesystem::path(a.out_dir) / name).string();
    write_png(path, render_map(view, world, pose));
    std::cout << "pfs view: " << path << " (" << map_copy->control_points.size()
              << " control points, " << map_copy->primitives.size() << " primitives"
              << (grid_copy ? "" : ", no debug grid") << ")" << std::endl;
    ++written;
  }
  if (written == 0) {
    std::cerr << "pfs view: no map received on " << topics::kPfsMap << '\n';
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace

void add_view_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<ViewArgs>();
  CLI::App* sub = app.add_subcommand(
      "view", "Write PNG frames of the live PFS map over the debug grid (rt/pfs/map, rt/pfs/grid)");
  sub->add_option("-o,--out", args->out_dir, "folder for the frames")->capture_default_str();
  sub->add_option("--period", args->period_s, "seconds between frames")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 3600.0));
  sub->add_option("-n,--frames", args->frames, "stop after this many frames (0 = until Ctrl-C)");
  sub->add_option("-t,--timeout", args->timeout_s, "stop after this many seconds (0 = never)");
  args->dds.add_to(*sub);
  sub->callback([args, &exit_code] {
    install_stop_handler();
    exit_code = run_view(*args);
  });
}

}  // namespace pfsd::cli
