// `pfs extract`: one PFS map from an occupancy grid file (ROS map_server format), written as
// JSON and optionally drawn as PNG. Usage and formats: docs/pfs-extract.md.
#include <charconv>
#include <cmath>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "pfs/extract/extractor.hpp"
#include "pfs/pfs_map.hpp"
#include "pfsd/cli/cli.hpp"
#include "pfsd/config/extractor_config.hpp"
#include "pfsd/formats/grid_file.hpp"
#include "pfsd/formats/map_json.hpp"
#include "pfsd/formats/map_render.hpp"
#include "pfsd/config/yaml_reader.hpp"

namespace pfsd::cli {
namespace {

struct ExtractArgs {
  std::string grid_yaml;
  std::string ego;
  std::string config;
  std::string json;
  std::string png;
};

// A failure with the exit status it maps to; the message is printed as one line.
struct Failure {
  int status;
  std::string message;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

std::optional<double> parse_number(const std::string& text) {
  const std::string t = trim(text);
  if (t.empty()) return std::nullopt;
  double v = 0.0;
  const char* first = t.data();
  if (*first == '+') ++first;  // from_chars does not take a leading '+'
  const auto r = std::from_chars(first, t.data() + t.size(), v);
  if (r.ec != std::errc() || r.ptr != t.data() + t.size() || !std::isfinite(v)) {
    return std::nullopt;
  }
  return v;
}

pfs::Pose2 parse_ego(const std::string& text) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, ',')) parts.push_back(part);
  if (!text.empty() && text.back() == ',') parts.emplace_back();
  std::vector<double> v;
  for (const auto& p : parts) {
    const auto n = parse_number(p);
    if (!n) break;
    v.push_back(*n);
  }
  if (parts.size() != 3 || v.size() != 3) {
    throw Failure{kExitConfigError, "--ego '" + text +
                                        "': expected X,Y,YAW (metres, metres, radians; three "
                                        "finite numbers separated by commas)"};
  }
  return {v[0], v[1], v[2]};
}

std::string format(double v, int precision = 3) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(precision);
  s << v;
  return s.str();
}

void write_json(const std::string& path, const pfs::PfsMap& map,
                const pfs::ExtractionTiming& timing) {
  const std::string json = map_to_json(map, timing);
  if (path == "-") {
    std::cout << json << std::flush;
    return;
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw Failure{kExitFailure, "cannot open JSON output file '" + path + "'"};
  out << json;
  out.close();
  if (!out) throw Failure{kExitFailure, "cannot write JSON output file '" + path + "'"};
}

int run_extract(const ExtractArgs& args) {
  try {
    const pfs::Pose2 ego = parse_ego(args.ego);

    pfs::ExtractorOptions options;
    if (!args.config.empty()) {
      try {
        options = load_extractor_options_file(args.config);
      } catch (const ConfigError& e) {
        throw Failure{kExitConfigError, std::string("configuration error: ") + e.what()};
      }
    }
    std::optional<pfs::Extractor> extractor;
    try {
      extractor.emplace(options);
    } catch (const std::invalid_argument& e) {
      throw Failure{kExitConfigError, std::string("configuration error: ") + e.what()};
    }

    GridFile grid;
    try {
      grid = load_grid_file(args.grid_yaml);
    } catch (const ConfigError& e) {
      throw Failure{kExitFailure, std::string("grid file: ") + e.what()};
    }
    // Checked here, with the extent in the message, rather than left to the extractor's
    // generic exception.
    if (!grid.contains(ego.position())) {
      const std::string rotated =
          grid.origin_yaw_rad == 0.0
              ? ""
              : " in its own axes, turned by the origin yaw " + format(grid.origin_yaw_rad, 6) +
                    " rad about the origin";
      throw Failure{kExitFailure,
                    "ego position (" + format(ego.x_m) + ", " + format(ego.y_m) +
                        ") m is outside the grid " + args.grid_yaml + ", which covers x in [" +
                        format(grid.origin_m.x()) + ", " + format(grid.max_x_m()) +
                        ") m and y in [" + format(grid.origin_m.y()) + ", " +
                        format(grid.max_y_m()) + ") m" + rotated};
    }

    // The extractor works in the grid's aligned frame; the JSON is in the map frame (the frame
    // of the YAML's origin pose): with an origin yaw, the map is turned back about the origin.
    const pfs::Pose2 ego_aligned = grid.aligned_in_map().between(ego);
    const pfs::ExtractionResult& result = extractor->extract(grid.view(), ego_aligned);
    if (!result.segment_found) {
      std::cerr << "pfs extract: no free segment ahead of the ego pose; writing an empty map"
                << (result.message.empty() ? "" : " (extractor: " + result.message + ")") << '\n';
    }
    write_json(args.json,
               grid.origin_yaw_rad == 0.0 ? result.map
                                          : pfs::transformed(result.map, grid.aligned_in_map()),
               result.timing);
    if (!args.png.empty()) {
      try {
        // Drawn in the image's own orientation (the aligned frame).
        write_png(args.png, render_map(grid.view(), result.map, ego_aligned));
      } catch (const std::exception& e) {
        throw Failure{kExitFailure, e.what()};
      }
    }

    // The summary goes where the JSON does not.
    std::ostream& summary = args.json == "-" ? std::cerr : std::cout;
    const pfs::PfsMap& m = result.map;
    std::size_t unknown = 0, circles = 0;
    for (const auto a : m.attributes) unknown += a == pfs::BoundaryAttribute::kUnknown;
    for (const auto& p : m.primitives) circles += p.kind == pfs::Primitive::Kind::kCircle;
    const double unknown_fraction =
        m.attributes.empty() ? 0.0
                             : static_cast<double>(unknown) / static_cast<double>(m.attributes.size());
    summary << "control points: " << m.control_points.size() << " (degree " << m.degree
            << ")\nprimitives: " << m.primitives.size() << " (" << circles << " circles, "
            << m.primitives.size() - circles << " rectangles)\nunknown fraction: "
            << format(unknown_fraction) << "\ntotal time: " << format(result.timing.total_us / 1000.0)
            << " ms\n";
    return kExitOk;
  } catch (const Failure& f) {
    std::cerr << "pfs extract: " << f.message << '\n';
    return f.status;
  } catch (const std::exception& e) {
    // The extractor's own checks, a failed allocation, a bug: still one line and a status.
    std::cerr << "pfs extract: error: " << e.what() << '\n';
    return kExitFailure;
  }
}

}  // namespace

void add_extract_command(CLI::App& app, int& exit_code) {
  CLI::App* sub = app.add_subcommand(
      "extract", "Extract a PFS map from an occupancy grid file (ROS map_server YAML + image)");
  auto args = std::make_shared<ExtractArgs>();
  sub->add_option("grid", args->grid_yaml, "Grid file: map_server YAML naming a PGM or PNG image")
      ->required();
  sub->add_option("--ego", args->ego,
                  "Vehicle pose X,Y,YAW in the frame of the grid's origin (m, m, rad); negative "
                  "values as --ego=-1,2,0")
      ->required();
  sub->add_option("--config", args->config,
                  "YAML file with the extractor options under 'extractor:' (e.g. pfsd.yaml)");
  sub->add_option("--json", args->json, "Output JSON file, '-' for standard output")->required();
  sub->add_option("--png", args->png, "Also draw the map over the grid into this PNG file");
  sub->callback([args, &exit_code] { exit_code = run_extract(*args); });
}

}  // namespace pfsd::cli
