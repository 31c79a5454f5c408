#include "pfsd/config/extractor_config.hpp"

#include <cmath>
#include <sstream>

#include "pfsd/config/option_table.hpp"

namespace pfsd {
namespace {

using pfs::ExtractorOptions;

// Upper bounds of the PfsMap message (service/include/pfsd/dds/msg_bounds.hpp: kControlPoints,
// kPrimitives), so every map the extractor makes can be published.
constexpr long long kMaxControlPoints = 256;
constexpr long long kMaxPrimitives = 32;

// Defaults are never written here: they are read from ExtractorOptions{}.
const OptionTable<ExtractorOptions>& extractor_table() {
  static const auto table = [] {
    using E = ExtractorOptions;
    OptionTable<E> t;
    t.one_of("median_kernel_cells", &E::median_kernel, {1, 3, 5}, "cells",
             "Median filter size applied to the grid first (1 = off).")
        .real("free_threshold", &E::free_threshold, {.min = 0.5, .max = 1.0, .min_open = true},
              "",
              "A cell is free when its free probability is at least this. Above 0.5, so an "
              "unknown cell is never free.")
        .real("vehicle_radius_m", &E::vehicle_radius_m, {.min = 0.0, .max = 20.0, .min_open = true},
              "m", "Radius of the disc used for erosion and dilation: half the vehicle's width.")
        .integer("control_points", &E::control_points, 4, kMaxControlPoints, "",
                 "Control points of the closed B-spline of the outer boundary.")
        .integer("degree", &E::degree, 1, 7, "",
                 "Degree of the B-spline (the paper's order 3 is degree 2).")
        .integer("max_primitives", &E::max_primitives, 0, kMaxPrimitives, "",
                 "Most circles / oriented rectangles kept for objects inside the free space.")
        .real("selection_ray_length_m", &E::selection_ray_length_m,
              {.min = 0.0, .max = 1000.0, .min_open = true}, "m",
              "Length of the virtual rays cast ahead of the vehicle to pick the free-space "
              "segment.")
        .real("selection_ray_spread_rad", &E::selection_ray_spread_rad,
              {.min = 0.0, .max = 2 * M_PI, .text = "[0, 2 pi]"}, "rad",
              "Full angular spread of those rays.")
        .integer("selection_ray_count", &E::selection_ray_count, 1, 1000, "",
                 "Number of those rays.")
        .real("attribution_ray_length_m", &E::attribution_ray_length_m,
              {.min = 0.0, .max = 100.0}, "m",
              "Length of the rays cast outward from the curve: a span with no occupied cell "
              "within it is \"unknown\", otherwise \"obstacle\".")
        .boolean("tracking", &E::tracking,
                 "Estimate the spline recursively over frames (information filter) instead of "
                 "fitting each frame from scratch.")
        .real("occupied_threshold", &E::occupied_threshold,
              {.min = 0.0, .max = 0.5, .max_open = true}, "",
              "A cell is occupied when its free probability is at most this; must be below "
              "free_threshold.")
        .real("min_segment_area_m2", &E::min_segment_area_m2, {.min = 0.0, .max = 1e6}, "m^2",
              "Consistency check: an eroded segment smaller than this is not taken as the "
              "segment ahead.")
        .real("spline_curvature_share", &E::spline_curvature_share, {.min = 0.0, .max = 1.0}, "",
              "Share of the control points placed by turning angle rather than by arc length.")
        .integer("spline_fit_iterations", &E::spline_fit_iterations, 1, 50, "",
                 "Fit iterations (least squares, foot-point re-parameterisation, conservative "
                 "push).")
        .integer("max_fit_samples", &E::max_fit_samples, 8, 1000000, "",
                 "Most boundary samples used by the fit (the traced boundary is subsampled); at "
                 "least 2 * control_points.")
        .real("tracking_forgetting", &E::tracking_forgetting,
              {.min = 0.0, .max = 1.0, .min_open = true}, "",
              "Weight of the previous frame's information after prediction (1 = no "
              "forgetting).")
        .real("max_absorbed_hole_area_m2", &E::max_absorbed_hole_area_m2,
              {.min = 0.0, .max = 1e6}, "m^2",
              "Objects inside the free space that get no primitive are cut out of it by a "
              "keyhole in the outer boundary; those of at most this area (trees, posts, "
              "unobserved patches) are left inside the curve instead, smallest first, within "
              "absorbed_occupied_fraction (0 keeps every object out).")
        .real("absorbed_occupied_fraction", &E::absorbed_occupied_fraction,
              {.min = 0.0, .max = 0.01}, "",
              "Budget of absorbed objects: their occupied cells at most this share of the "
              "relevant free space's cells (0 absorbs none and keeps every occupied cell of an "
              "object out; the issue's limit for the whole map is 0.002).")
        .boolean("keep_out_of_unknown", &E::keep_out_of_unknown,
                 "The curve is kept off cells the grid has not seen as free (neither free after "
                 "the median nor occupied) as it is kept off occupied cells, so the map never "
                 "claims unknown space as free; false lets it bulge into unknown space.")
        // Options that constrain each other.
        .rule("occupied_threshold",
              [](const E& o) {
                return o.occupied_threshold < o.free_threshold
                           ? ""
                           : "must be below free_threshold (" + exact_number(o.free_threshold) +
                                 ")";
              })
        .rule("control_points",
              [](const E& o) {
                return o.control_points > o.degree
                           ? ""
                           : "must be above degree (" + std::to_string(o.degree) + ")";
              })
        .rule("max_fit_samples", [](const E& o) {
          return o.max_fit_samples >= 2 * o.control_points
                     ? ""
                     : "must be at least 2 * control_points (" +
                           std::to_string(2 * o.control_points) + ")";
        });
    return t;
  }();
  return table;
}

}  // namespace

std::vector<OptionDescriptor> extractor_option_descriptors() {
  return extractor_table().describe();
}

pfs::ExtractorOptions read_extractor_options(YamlMap& section) {
  ExtractorOptions o;
  extractor_table().read(section, o);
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
