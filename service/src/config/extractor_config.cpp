#include "pfsd/config/extractor_config.hpp"

#include <charconv>
#include <cmath>
#include <sstream>
#include <variant>

namespace pfsd {
namespace {

using pfs::ExtractorOptions;
using Field = std::variant<int ExtractorOptions::*, double ExtractorOptions::*,
                           bool ExtractorOptions::*>;

// One row of the table: where the option lives in the struct, its key, unit and valid range.
// Defaults are never written here: they are read from ExtractorOptions{} through `field`.
struct Entry {
  const char* key;
  Field field;
  const char* unit;
  double min;
  double max;
  bool min_open;  // true: the range excludes min
  bool max_open;
  std::vector<int> allowed;  // for ints with a set of valid values instead of a range
  const char* range_text;    // shown instead of the numeric range when not null
  const char* description;
};

// Upper bounds of the PfsMap message (service/include/pfsd/dds/msg_bounds.hpp: kControlPoints,
// kPrimitives), so every map the extractor makes can be published.
constexpr double kMaxControlPoints = 256;
constexpr double kMaxPrimitives = 32;

const std::vector<Entry>& table() {
  static const std::vector<Entry> entries = {
      {"median_kernel_cells", &ExtractorOptions::median_kernel, "cells", 1, 5, false, false,
       {1, 3, 5}, nullptr, "Median filter size applied to the grid first (1 = off)."},
      {"free_threshold", &ExtractorOptions::free_threshold, "", 0.5, 1.0, true, false, {},
       nullptr,
       "A cell is free when its free probability is at least this. Above 0.5, so an unknown "
       "cell is never free."},
      {"vehicle_radius_m", &ExtractorOptions::vehicle_radius_m, "m", 0.0, 20.0, true, false, {},
       nullptr, "Radius of the disc used for erosion and dilation: half the vehicle's width."},
      {"control_points", &ExtractorOptions::control_points, "", 4, kMaxControlPoints, false,
       false, {}, nullptr, "Control points of the closed B-spline of the outer boundary."},
      {"degree", &ExtractorOptions::degree, "", 1, 7, false, false, {}, nullptr,
       "Degree of the B-spline (the paper's order 3 is degree 2)."},
      {"max_primitives", &ExtractorOptions::max_primitives, "", 0, kMaxPrimitives, false, false,
       {}, nullptr, "Most circles / oriented rectangles kept for objects inside the free space."},
      {"selection_ray_length_m", &ExtractorOptions::selection_ray_length_m, "m", 0.0, 1000.0,
       true, false, {}, nullptr,
       "Length of the virtual rays cast ahead of the vehicle to pick the free-space segment."},
      {"selection_ray_spread_rad", &ExtractorOptions::selection_ray_spread_rad, "rad", 0.0,
       2 * M_PI, false, false, {}, "[0, 2 pi]", "Full angular spread of those rays."},
      {"selection_ray_count", &ExtractorOptions::selection_ray_count, "", 1, 1000, false, false,
       {}, nullptr, "Number of those rays."},
      {"attribution_ray_length_m", &ExtractorOptions::attribution_ray_length_m, "m", 0.0, 100.0,
       false, false, {}, nullptr,
       "Length of the rays cast outward from the curve: a span with no occupied cell within it "
       "is \"unknown\", otherwise \"obstacle\"."},
      {"tracking", &ExtractorOptions::tracking, "", 0, 0, false, false, {}, "true or false",
       "Estimate the spline recursively over frames (information filter) instead of fitting "
       "each frame from scratch."},
      {"occupied_threshold", &ExtractorOptions::occupied_threshold, "", 0.0, 0.5, false, true,
       {}, nullptr,
       "A cell is occupied when its free probability is at most this; must be below "
       "free_threshold."},
      {"min_segment_area_m2", &ExtractorOptions::min_segment_area_m2, "m^2", 0.0, 1e6, false,
       false, {}, nullptr,
       "Consistency check: an eroded segment smaller than this is not taken as the segment "
       "ahead."},
      {"spline_curvature_share", &ExtractorOptions::spline_curvature_share, "", 0.0, 1.0, false,
       false, {}, nullptr,
       "Share of the control points placed by turning angle rather than by arc length."},
      {"spline_fit_iterations", &ExtractorOptions::spline_fit_iterations, "", 1, 50, false,
       false, {}, nullptr,
       "Fit iterations (least squares, foot-point re-parameterisation, conservative push)."},
      {"max_fit_samples", &ExtractorOptions::max_fit_samples, "", 8, 1000000, false, false, {},
       nullptr,
       "Most boundary samples used by the fit (the traced boundary is subsampled); at least "
       "2 * control_points."},
      {"tracking_forgetting", &ExtractorOptions::tracking_forgetting, "", 0.0, 1.0, true, false,
       {}, nullptr,
       "Weight of the previous frame's information after prediction (1 = no forgetting)."},
      {"max_absorbed_hole_area_m2", &ExtractorOptions::max_absorbed_hole_area_m2, "m^2", 0.0,
       1e6, false, false, {}, nullptr,
       "Objects inside the free space that get no primitive are cut out of it by a keyhole in "
       "the outer boundary; those of at most this area (trees, posts, unobserved patches) are "
       "left inside the curve instead, smallest first, within absorbed_occupied_fraction (0 "
       "keeps every object out)."},
      {"absorbed_occupied_fraction", &ExtractorOptions::absorbed_occupied_fraction, "", 0.0,
       0.01, false, false, {}, nullptr,
       "Budget of absorbed objects: their occupied cells at most this share of the relevant "
       "free space's cells (0 absorbs none and keeps every occupied cell of an object out; the "
       "issue's limit for the whole map is 0.002)."},
  };
  return entries;
}

std::string format_number(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

const char* type_name(const Field& f) {
  if (std::holds_alternative<int ExtractorOptions::*>(f)) return "int";
  if (std::holds_alternative<double ExtractorOptions::*>(f)) return "double";
  return "bool";
}

std::string range_of(const Entry& e) {
  if (e.range_text != nullptr) return e.range_text;
  std::string s;
  if (!e.allowed.empty()) {
    s = "one of ";
    for (std::size_t i = 0; i < e.allowed.size(); ++i) {
      s += (i == 0 ? "" : ", ") + std::to_string(e.allowed[i]);
    }
    return s;
  }
  return std::string(e.min_open ? "(" : "[") + format_number(e.min) + ", " +
         format_number(e.max) + (e.max_open ? ")" : "]");
}

std::string default_of(const Entry& e) {
  const ExtractorOptions defaults{};
  return std::visit(
      [&defaults](auto member) -> std::string {
        const auto v = defaults.*member;
        if constexpr (std::is_same_v<decltype(v), const bool>) {
          return v ? "true" : "false";
        } else {
          return format_number(static_cast<double>(v));
        }
      },
      e.field);
}

bool in_range(const Entry& e, double v) {
  if (!e.allowed.empty()) {
    for (int a : e.allowed) {
      if (v == a) return true;
    }
    return false;
  }
  const bool above = e.min_open ? v > e.min : v >= e.min;
  const bool below = e.max_open ? v < e.max : v <= e.max;
  return above && below;
}

void check_range(YamlMap& section, const Entry& e, double v) {
  if (in_range(e, v)) return;
  throw section.error(e.key, "value " + format_number(v) + " is out of range " + range_of(e));
}

}  // namespace

std::vector<OptionDescriptor> extractor_option_descriptors() {
  std::vector<OptionDescriptor> out;
  for (const Entry& e : table()) {
    out.push_back({e.key, type_name(e.field), e.unit, range_of(e), default_of(e), e.description});
  }
  return out;
}

pfs::ExtractorOptions read_extractor_options(YamlMap& section) {
  ExtractorOptions o;
  for (const Entry& e : table()) {
    if (auto* m = std::get_if<int ExtractorOptions::*>(&e.field)) {
      const long long v = section.get_int(e.key, o.**m);
      check_range(section, e, static_cast<double>(v));
      o.**m = static_cast<int>(v);
    } else if (auto* d = std::get_if<double ExtractorOptions::*>(&e.field)) {
      const double v = section.get_double(e.key, o.**d);
      check_range(section, e, v);
      o.**d = v;
    } else {
      auto* b = std::get_if<bool ExtractorOptions::*>(&e.field);
      o.**b = section.get_bool(e.key, o.**b);
    }
  }
  // Options that constrain each other.
  if (o.occupied_threshold >= o.free_threshold) {
    throw section.error("occupied_threshold", "must be below free_threshold (" +
                                                  format_number(o.free_threshold) + ")");
  }
  if (o.control_points <= o.degree) {
    throw section.error("control_points", "must be above degree (" + std::to_string(o.degree) +
                                              ")");
  }
  if (o.max_fit_samples < 2 * o.control_points) {
    throw section.error("max_fit_samples", "must be at least 2 * control_points (" +
                                               std::to_string(2 * o.control_points) + ")");
  }
  return o;
}

pfs::ExtractorOptions load_extractor_options_file(const std::string& path) {
  YamlMap root(load_yaml_file(path), path);
  if (!root.has("extractor")) {
    throw ConfigError(path, root.line(), "extractor", "the file has no 'extractor' section");
  }
  YamlMap section = root.get_map("extractor");
  const pfs::ExtractorOptions o = read_extractor_options(section);
  section.finish();
  return o;
}

std::string extractor_options_markdown_table() {
  std::ostringstream s;
  s << "| key | type | unit | range | default | description |\n";
  s << "|---|---|---|---|---|---|\n";
  for (const OptionDescriptor& d : extractor_option_descriptors()) {
    s << "| `" << d.key << "` | " << d.type << " | " << (d.unit.empty() ? "-" : d.unit) << " | "
      << d.range << " | " << d.default_value << " | " << d.description << " |\n";
  }
  return s.str();
}

}  // namespace pfsd
