#include "pfsd/eval/real_set.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "pfs/mapping/laser_model.hpp"
#include "pfs/mapping/occupancy_grid.hpp"
#include "pfsd/config/daemon_config.hpp"
#include "pfsd/config/yaml_reader.hpp"
#include "pfsd/formats/carmen.hpp"
#include "pfsd/formats/grid_file.hpp"

namespace pfsd::eval {

namespace fs = std::filesystem;

pfs::GridView WorldGrid::view() const {
  pfs::GridView v;
  v.free_probability = free_probability.ptr<float>(0);
  v.width = free_probability.cols;
  v.height = free_probability.rows;
  v.stride = static_cast<std::ptrdiff_t>(free_probability.step1());
  v.resolution_m = resolution_m;
  v.origin_m = origin_m;
  return v;
}

int SourceSpec::cells() const { return static_cast<int>(std::lround(window_m / resolution_m)); }

const SourceSpec& Split::source(const std::string& name) const {
  for (const SourceSpec& s : sources)
    if (s.name == name) return s;
  throw std::out_of_range("real split: no source '" + name + "'");
}

Split load_split(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path, e.mark.line + 1, "", e.what());
  }
  Split split;
  auto fail = [&](const YAML::Node& n, const std::string& key, const std::string& what) {
    throw ConfigError(path, n.Mark().line + 1, key, what);
  };
  for (const auto& kv : root["sources"]) {
    SourceSpec s;
    s.name = kv.first.as<std::string>();
    if (s.name != "campus" && s.name != "fr079" && s.name != "willow")
      fail(kv.first, "sources", "unknown source '" + s.name + "' (campus, fr079, willow)");
    s.vehicle_radius_m = kv.second["vehicle_radius_m"].as<double>();
    if (!(s.vehicle_radius_m > 0.0)) fail(kv.second, "vehicle_radius_m", "must be > 0");
    s.window_m = kv.second["window_m"].as<double>();
    s.resolution_m = kv.second["resolution_m"].as<double>();
    if (!(s.resolution_m > 0.0) || s.cells() < 16) fail(kv.second, "window_m", "window too small");
    split.sources.push_back(s);
  }
  for (const YAML::Node& w : root["windows"]) {
    if (!w.IsSequence() || w.size() != 5)
      fail(w, "windows", "a window is [source, x_m, y_m, yaw_rad, half]");
    WindowSpec s;
    s.source = w[0].as<std::string>();
    s.ego_in_world = pfs::Pose2{w[1].as<double>(), w[2].as<double>(), w[3].as<double>()};
    s.half = w[4].as<std::string>();
    if (s.half != "tuning" && s.half != "held_out")
      fail(w, "windows", "half is tuning or held_out");
    try {
      (void)split.source(s.source);
    } catch (const std::out_of_range& e) {
      fail(w, "windows", e.what());
    }
    split.windows.push_back(s);
  }
  if (split.windows.empty()) throw ConfigError(path, 0, "windows", "no windows");
  return split;
}

namespace {

std::string campus_log(const DataDirs& d) {
  return (fs::path(d.shared_dir) / "data/real/freiburg-campus-corrected.log.gz").string();
}
std::string fr079_log(const DataDirs& d) {
  return (fs::path(d.fixture_dir) / "fr079/fr079_excerpt.clf.bz2").string();
}
std::string willow_yaml(const DataDirs& d) {
  return (fs::path(d.fixture_dir) / "willow/willow-2010-02-18-0.10.yaml").string();
}

// Every scan of the log at its logged laser pose (corrected for the campus, odometry for the
// fr079 excerpt, whose 500 scans drift little), through pfsd's laser inverse model with the
// options of config/replay/campus.yaml, into one world-fixed grid.
WorldGrid map_log(const std::string& path, double resolution_m) {
  const carmen::Log log = carmen::read_log(path);
  if (log.scans.empty()) throw std::runtime_error(path + ": no scans");
  double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
  for (const carmen::LaserLine& l : log.scans) {
    x0 = std::min(x0, l.laser_pose.x_m), x1 = std::max(x1, l.laser_pose.x_m);
    y0 = std::min(y0, l.laser_pose.y_m), y1 = std::max(y1, l.laser_pose.y_m);
  }
  const std::string campus_yaml = std::string(PFS_SOURCE_CONFIG_DIR) + "/replay/campus.yaml";
  const DaemonConfig cfg = load_daemon_config(campus_yaml);
  pfs::OccupancyGridOptions go = cfg.mapping.grid;
  go.resolution_m = resolution_m;
  go.decay_time_constant_s = 0.0;
  constexpr double kMarginM = 50.0;  // a window's half size and some more
  go.size_x_m = std::ceil((x1 - x0 + 2 * kMarginM) / resolution_m) * resolution_m;
  go.size_y_m = std::ceil((y1 - y0 + 2 * kMarginM) / resolution_m) * resolution_m;
  pfs::OccupancyGrid grid(go);
  grid.recenter(pfs::Vec2(0.5 * (x0 + x1), 0.5 * (y0 + y1)));
  const pfs::LaserInverseModel model(cfg.mapping.laser);
  const double no_return = log.param_front_laser_max_m.value_or(80.0) - 0.5;
  pfs::LaserScan s;
  for (const carmen::LaserLine& l : log.scans) {
    const std::size_t n = l.ranges_m.size();
    if (n < 2) continue;
    s.angle_min_rad = -0.5 * M_PI;
    s.angle_increment_rad = M_PI / static_cast<double>(n - 1);
    s.range_min_m = 0.0;
    s.range_max_m = no_return;
    s.ranges_m.assign(l.ranges_m.begin(), l.ranges_m.end());
    model.insert(s, l.laser_pose, grid);
  }
  WorldGrid w;
  const pfs::GridView v = grid.to_free_probability(w.free_probability);
  w.free_probability = w.free_probability.clone();  // own the data whatever to_free_probability did
  w.resolution_m = v.resolution_m;
  w.origin_m = v.origin_m;
  return w;
}

}  // namespace

std::optional<WorldGrid> build_world(const SourceSpec& spec, const DataDirs& dirs) {
  const std::string& source = spec.name;
  if (source == "campus") {
    if (!fs::exists(campus_log(dirs))) return std::nullopt;
    return map_log(campus_log(dirs), spec.resolution_m);
  }
  if (source == "fr079") {
    if (!fs::exists(fr079_log(dirs))) return std::nullopt;
    return map_log(fr079_log(dirs), spec.resolution_m);
  }
  if (source == "willow") {
    if (!fs::exists(willow_yaml(dirs))) return std::nullopt;
    const GridFile g = load_grid_file(willow_yaml(dirs));
    WorldGrid w;
    w.free_probability = cv::Mat(g.height, g.width, CV_32F);
    for (int r = 0; r < g.height; ++r)
      for (int c = 0; c < g.width; ++c)
        w.free_probability.at<float>(r, c) =
            g.free_probability[static_cast<std::size_t>(r) * g.width + c];
    w.resolution_m = g.resolution_m;
    w.origin_m = g.origin_m;
    return w;
  }
  throw std::invalid_argument("real set: unknown source '" + source + "'");
}

Window cut_window(const WorldGrid& world, const pfs::Pose2& ego, int cells, double res) {
  Window w;
  w.free_probability = cv::Mat(cells, cells, CV_32F, cv::Scalar(0.5f));
  // Snap the window onto the world's cells when they have its size: an exact copy, no resampling.
  pfs::Vec2 origin = ego.position() - pfs::Vec2(0.5 * cells * res, 0.5 * cells * res);
  if (std::abs(world.resolution_m - res) < 1e-9) {
    origin = world.origin_m + ((origin - world.origin_m) / res).array().round().matrix() * res;
  }
  const pfs::GridView wv = world.view();
  for (int r = 0; r < cells; ++r) {
    float* out = w.free_probability.ptr<float>(r);
    const double y = origin.y() + (r + 0.5) * res;
    const int wr = static_cast<int>(std::floor((y - world.origin_m.y()) / world.resolution_m));
    if (wr < 0 || wr >= wv.height) continue;
    for (int c = 0; c < cells; ++c) {
      const double x = origin.x() + (c + 0.5) * res;
      const int wc = static_cast<int>(std::floor((x - world.origin_m.x()) / world.resolution_m));
      if (wc >= 0 && wc < wv.width) out[c] = wv.at(wc, wr);
    }
  }
  w.view.free_probability = w.free_probability.ptr<float>(0);
  w.view.width = w.view.height = cells;
  w.view.stride = cells;
  w.view.resolution_m = res;
  w.view.origin_m = origin;
  w.ego = ego;
  return w;
}

std::vector<WindowResult> run_split(const Split& split, const DataDirs& dirs,
                                    const pfs::ExtractorOptions& extractor_options, int repeats) {
  std::vector<WindowResult> out;
  for (const SourceSpec& src : split.sources) {
    std::optional<WorldGrid> world;
    bool tried = false;
    pfs::ExtractorOptions eo = extractor_options;
    eo.vehicle_radius_m = src.vehicle_radius_m;
    eo.tracking = false;
    pfs::Extractor extractor(eo);
    pfs::eval::RelevantFreeSpaceOptions ro;
    ro.vehicle_radius_m = src.vehicle_radius_m;
    for (const WindowSpec& spec : split.windows) {
      if (spec.source != src.name) continue;
      if (!tried) world = build_world(src, dirs), tried = true;
      if (!world) break;
      const Window win = cut_window(*world, spec.ego_in_world, src.cells(), src.resolution_m);
      WindowResult row;
      row.spec = spec;
      cv::Mat relevant;
      pfs::eval::relevant_free_space(win.view, win.ego, ro, relevant);
      std::vector<double> ms;
      const pfs::ExtractionResult* r = nullptr;
      for (int k = 0; k < std::max(1, repeats) + 1; ++k) {
        const auto t0 = std::chrono::steady_clock::now();
        r = &extractor.extract(win.view, win.ego);
        const auto t1 = std::chrono::steady_clock::now();
        if (k > 0) ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      }
      std::nth_element(ms.begin(), ms.begin() + static_cast<long>(ms.size() / 2), ms.end());
      row.extract_ms = ms[ms.size() / 2];
      row.pfs = pfs::eval::score_region(r->map, win.view, relevant, ro);
      long long rel = 0, rel_occ = 0;
      for (int y = 0; y < win.view.height; ++y)
        for (int x = 0; x < win.view.width; ++x)
          if (relevant.at<std::uint8_t>(y, x) != 0) {
            ++rel;
            rel_occ += win.view.at(x, y) <= static_cast<float>(ro.occupied_threshold);
          }
      row.relevant_occupied =
          static_cast<double>(rel_occ) / static_cast<double>(std::max(1LL, rel));
      row.primitives = static_cast<int>(r->map.primitives.size());
      row.baseline =
          pfs::eval::score_region(pfs::eval::least_squares_baseline(
                                      relevant, win.view, eo.control_points, eo.max_primitives),
                                  win.view, relevant, ro);
      out.push_back(row);
    }
  }
  return out;
}

std::vector<pfs::Pose2> path_poses(const std::string& source, const DataDirs& dirs,
                                   double spacing_m) {
  std::vector<pfs::Pose2> out;
  const std::string path = source == "campus"  ? campus_log(dirs)
                           : source == "fr079" ? fr079_log(dirs)
                                               : "";
  if (path.empty())
    throw std::invalid_argument("real set: '" + source + "' has no path (campus, fr079)");
  if (!fs::exists(path)) return out;
  const carmen::Log log = carmen::read_log(path);
  double since = spacing_m;  // the first scan is a window
  for (std::size_t k = 0; k < log.scans.size(); ++k) {
    if (k > 0)
      since += (log.scans[k].laser_pose.position() - log.scans[k - 1].laser_pose.position()).norm();
    if (since >= spacing_m) {
      out.push_back(log.scans[k].laser_pose);
      since = 0.0;
    }
  }
  return out;
}

}  // namespace pfsd::eval

namespace pfsd::eval {

HalfSummary summarize(const std::vector<WindowResult>& rows, const std::string& half,
                      const std::string& source) {
  HalfSummary s;
  std::vector<double> ms;
  for (const WindowResult& r : rows) {
    if (r.spec.half != half || (!source.empty() && r.spec.source != source)) continue;
    ++s.windows;
    s.mean_iou += r.pfs.iou;
    s.base_mean_iou += r.baseline.iou;
    s.worst_iou = std::min(s.worst_iou, r.pfs.iou);
    s.base_worst_iou = std::min(s.base_worst_iou, r.baseline.iou);
    s.worst_unknown_inside = std::max(s.worst_unknown_inside, r.pfs.unknown_inside);
    s.worst_occupied_inside = std::max(s.worst_occupied_inside, r.pfs.occupied_inside);
    ms.push_back(r.extract_ms);
    s.max_ms = std::max(s.max_ms, r.extract_ms);
  }
  if (s.windows > 0) {
    s.mean_iou /= s.windows;
    s.base_mean_iou /= s.windows;
    std::sort(ms.begin(), ms.end());
    s.median_ms = ms[ms.size() / 2];
  }
  return s;
}

std::string format_table(const std::vector<WindowResult>& rows) {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line,
                "%-8s %-7s %7s %7s %6s | %6s %6s %6s %2s %6s | %6s %6s %6s | %6s\n", "half",
                "source", "x_m", "y_m", "yaw", "IoU", "unkn%", "occ%", "np", "ms", "base", "unkn%",
                "occ%", "refocc");
  out += line;
  for (const WindowResult& r : rows) {
    std::snprintf(
        line, sizeof line,
        "%-8s %-7s %7.1f %7.1f %6.2f | %6.4f %6.3f %6.3f %2d %6.3f | %6.4f %6.3f %6.3f | %6.3f\n",
        r.spec.half.c_str(), r.spec.source.c_str(), r.spec.ego_in_world.x_m,
        r.spec.ego_in_world.y_m, r.spec.ego_in_world.yaw_rad, r.pfs.iou,
        100.0 * r.pfs.unknown_inside, 100.0 * r.pfs.occupied_inside, r.primitives, r.extract_ms,
        r.baseline.iou, 100.0 * r.baseline.unknown_inside, 100.0 * r.baseline.occupied_inside,
        100.0 * r.relevant_occupied);
    out += line;
  }
  for (const char* source : {"campus", "fr079", "willow", ""}) {
    for (const char* half : {"tuning", "held_out"}) {
      const HalfSummary s = summarize(rows, half, source);
      if (s.windows == 0) continue;
      std::snprintf(line, sizeof line,
                    "%-6s %-8s %2d windows: IoU mean %.4f worst %.4f (baseline %.4f / %.4f); worst "
                    "unknown inside %.3f %%, occupied inside %.3f %%; extraction median %.3f ms, "
                    "max %.3f ms\n",
                    *source ? source : "all", half, s.windows, s.mean_iou, s.worst_iou,
                    s.base_mean_iou, s.base_worst_iou, 100.0 * s.worst_unknown_inside,
                    100.0 * s.worst_occupied_inside, s.median_ms, s.max_ms);
      out += line;
    }
  }
  return out;
}

}  // namespace pfsd::eval
