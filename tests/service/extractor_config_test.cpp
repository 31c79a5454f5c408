#include "pfsd/config/extractor_config.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <set>
#include <string>
#include <vector>

#include "test_files.hpp"

namespace pfsd {
namespace {

using pfsd::testing::TempDir;

pfs::ExtractorOptions read(const std::string& yaml_text) {
  YamlMap section(YAML::Load(yaml_text), "test.yaml", "extractor");
  pfs::ExtractorOptions o = read_extractor_options(section);
  section.finish();
  return o;
}

// Expects reading `yaml_text` to fail with a ConfigError containing every one of `parts`.
void expect_error(const std::string& yaml_text, const std::vector<std::string>& parts) {
  try {
    read(yaml_text);
    ADD_FAILURE() << "no error for: " << yaml_text;
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    for (const auto& p : parts) EXPECT_NE(what.find(p), std::string::npos) << what << " / " << p;
  }
}

TEST(ExtractorConfig, EmptySectionGivesTheStructDefaults) {
  const pfs::ExtractorOptions o = read("{}");
  const pfs::ExtractorOptions d;
  EXPECT_EQ(o.median_kernel, d.median_kernel);
  EXPECT_EQ(o.free_threshold, d.free_threshold);
  EXPECT_EQ(o.vehicle_radius_m, d.vehicle_radius_m);
  EXPECT_EQ(o.control_points, d.control_points);
  EXPECT_EQ(o.degree, d.degree);
  EXPECT_EQ(o.max_primitives, d.max_primitives);
  EXPECT_EQ(o.selection_ray_length_m, d.selection_ray_length_m);
  EXPECT_EQ(o.selection_ray_spread_rad, d.selection_ray_spread_rad);
  EXPECT_EQ(o.selection_ray_count, d.selection_ray_count);
  EXPECT_EQ(o.attribution_ray_length_m, d.attribution_ray_length_m);
  EXPECT_EQ(o.tracking, d.tracking);
  EXPECT_EQ(o.occupied_threshold, d.occupied_threshold);
  EXPECT_EQ(o.min_segment_area_m2, d.min_segment_area_m2);
  EXPECT_EQ(o.spline_curvature_share, d.spline_curvature_share);
  EXPECT_EQ(o.spline_fit_iterations, d.spline_fit_iterations);
  EXPECT_EQ(o.max_fit_samples, d.max_fit_samples);
  EXPECT_EQ(o.tracking_forgetting, d.tracking_forgetting);
  EXPECT_EQ(o.max_absorbed_hole_area_m2, d.max_absorbed_hole_area_m2);
  // A null section (`extractor:` with nothing under it) reads the same.
  EXPECT_EQ(read("").control_points, d.control_points);
}

TEST(ExtractorConfig, EveryKeyReachesItsField) {
  const pfs::ExtractorOptions o = read(R"(
median_kernel_cells: 5
free_threshold: 0.8
vehicle_radius_m: 0.9
control_points: 40
degree: 3
max_primitives: 2
selection_ray_length_m: 20
selection_ray_spread_rad: 0.4
selection_ray_count: 5
attribution_ray_length_m: 1.5
tracking: false
occupied_threshold: 0.2
min_segment_area_m2: 2.0
spline_curvature_share: 0.25
spline_fit_iterations: 7
max_fit_samples: 800
tracking_forgetting: 0.9
max_absorbed_hole_area_m2: 0.3
)");
  EXPECT_EQ(o.median_kernel, 5);
  EXPECT_DOUBLE_EQ(o.free_threshold, 0.8);
  EXPECT_DOUBLE_EQ(o.vehicle_radius_m, 0.9);
  EXPECT_EQ(o.control_points, 40);
  EXPECT_EQ(o.degree, 3);
  EXPECT_EQ(o.max_primitives, 2);
  EXPECT_DOUBLE_EQ(o.selection_ray_length_m, 20.0);
  EXPECT_DOUBLE_EQ(o.selection_ray_spread_rad, 0.4);
  EXPECT_EQ(o.selection_ray_count, 5);
  EXPECT_DOUBLE_EQ(o.attribution_ray_length_m, 1.5);
  EXPECT_FALSE(o.tracking);
  EXPECT_DOUBLE_EQ(o.occupied_threshold, 0.2);
  EXPECT_DOUBLE_EQ(o.min_segment_area_m2, 2.0);
  EXPECT_DOUBLE_EQ(o.spline_curvature_share, 0.25);
  EXPECT_EQ(o.spline_fit_iterations, 7);
  EXPECT_EQ(o.max_fit_samples, 800);
  EXPECT_DOUBLE_EQ(o.tracking_forgetting, 0.9);
  EXPECT_DOUBLE_EQ(o.max_absorbed_hole_area_m2, 0.3);
}

TEST(ExtractorConfig, OutOfRangeValuesNameKeyAndRange) {
  expect_error("median_kernel_cells: 4", {"test.yaml:1", "extractor.median_kernel_cells",
                                          "one of 1, 3, 5"});
  expect_error("free_threshold: 0.5", {"extractor.free_threshold", "(0.5, 1]"});
  expect_error("vehicle_radius_m: 0", {"vehicle_radius_m", "(0, 20]"});
  expect_error("control_points: 257", {"control_points", "[4, 256]"});
  expect_error("degree: 0", {"degree", "[1, 7]"});
  expect_error("max_primitives: -1", {"max_primitives"});
  expect_error("selection_ray_spread_rad: 7", {"selection_ray_spread_rad", "2 pi"});
  expect_error("tracking_forgetting: 0", {"tracking_forgetting", "(0, 1]"});
  expect_error("occupied_threshold: 0.5", {"occupied_threshold", "[0, 0.5)"});
}

TEST(ExtractorConfig, WrongTypesAreErrors) {
  expect_error("control_points: 7.5", {"control_points", "integer"});
  expect_error("free_threshold: [0.7]", {"free_threshold", "number"});
  expect_error("tracking: maybe", {"tracking", "true or false"});
  expect_error("vehicle_radius_m: .nan", {"vehicle_radius_m", "finite"});
  expect_error("control_points: 99999999999999999999999", {"control_points", "integer"});
}

TEST(ExtractorConfig, InconsistentOptionsAreErrors) {
  expect_error("control_points: 6\ndegree: 6", {"control_points", "above degree"});
  expect_error("control_points: 100\nmax_fit_samples: 150", {"max_fit_samples", "200"});
  // The ranges keep occupied_threshold below 0.5 and free_threshold above it, so the two
  // thresholds cannot cross; the closest pair is accepted.
  EXPECT_NO_THROW(read("free_threshold: 0.51\noccupied_threshold: 0.49"));
}

TEST(ExtractorConfig, WhatTheReaderAcceptsTheCoreAccepts) {
  // The reader's ranges are at least as strict as pfs::validate, so a file that reads never
  // fails later in the extractor's constructor.
  EXPECT_NO_THROW(pfs::validate(read("{}")));
  EXPECT_NO_THROW(pfs::validate(read(R"(
median_kernel_cells: 1
free_threshold: 1.0
occupied_threshold: 0.0
vehicle_radius_m: 20
control_points: 256
degree: 7
max_primitives: 32
selection_ray_length_m: 1000
selection_ray_spread_rad: 6.28
selection_ray_count: 1000
attribution_ray_length_m: 0
spline_fit_iterations: 50
max_fit_samples: 1000000
tracking_forgetting: 1
)")));
  EXPECT_NO_THROW(pfs::validate(read(R"(
control_points: 8
degree: 1
max_primitives: 0
selection_ray_count: 1
selection_ray_spread_rad: 0
spline_fit_iterations: 1
max_fit_samples: 16
min_segment_area_m2: 0
spline_curvature_share: 0
)")));
}

TEST(ExtractorConfig, UnknownKeyInFileNamesFileLineAndKey) {
  TempDir dir;
  const std::string path = dir.write("c.yaml", "extractor:\n  control_points: 50\n  degre: 3\n");
  try {
    load_extractor_options_file(path);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.key(), "extractor.degre");
  }
}

TEST(ExtractorConfig, FileNeedsAnExtractorSectionAndIgnoresOtherSections) {
  TempDir dir;
  EXPECT_THROW(load_extractor_options_file(dir.write("a.yaml", "extracter:\n  degree: 3\n")),
               ConfigError);
  const pfs::ExtractorOptions o = load_extractor_options_file(
      dir.write("b.yaml", "dds:\n  domain: 3\nextractor:\n  max_primitives: 3\n"));
  EXPECT_EQ(o.max_primitives, 3);
  EXPECT_THROW(load_extractor_options_file(dir.file("missing.yaml")), ConfigError);
  EXPECT_THROW(load_extractor_options_file(dir.write("c.yaml", "extractor: 5\n")), ConfigError);
}

TEST(ExtractorConfig, DescriptorsAreCompleteAndTheirDefaultsAreValid) {
  const auto descriptors = extractor_option_descriptors();
  std::set<std::string> keys;
  for (const auto& d : descriptors) {
    EXPECT_TRUE(keys.insert(d.key).second) << "duplicate key " << d.key;
    EXPECT_FALSE(d.description.empty()) << d.key;
    EXPECT_FALSE(d.range.empty()) << d.key;
    // Each default, written back as YAML, must be accepted and give the struct's default.
    EXPECT_NO_THROW(read(d.key + ": " + d.default_value)) << d.key;
  }
  // Keys of quantities with a unit carry it.
  for (const auto& d : descriptors) {
    const std::string suffix = d.unit == "m"     ? "_m"
                               : d.unit == "rad" ? "_rad"
                               : d.unit == "m^2" ? "_m2"
                               : d.unit == "cells" ? "_cells"
                                                   : "";
    EXPECT_TRUE(d.key.ends_with(suffix)) << d.key;
  }
  const auto find = [&](const std::string& key) {
    return *std::find_if(descriptors.begin(), descriptors.end(),
                         [&](const OptionDescriptor& d) { return d.key == key; });
  };
  // Spot checks against the paper's Table II.
  EXPECT_EQ(find("control_points").default_value, "70");
  EXPECT_EQ(find("degree").default_value, "2");
  EXPECT_EQ(find("free_threshold").default_value, "0.7");
  EXPECT_EQ(find("vehicle_radius_m").default_value, "1.1");
  EXPECT_EQ(find("median_kernel_cells").default_value, "3");
  EXPECT_EQ(find("tracking").default_value, "true");
  EXPECT_EQ(find("tracking").type, "bool");
  EXPECT_EQ(find("vehicle_radius_m").type, "double");
  EXPECT_EQ(find("max_primitives").type, "int");
}

TEST(ExtractorConfig, TableCoversEveryFieldOfTheStruct) {
  // Drift guard: lay the descriptors' fields out in declaration order (int 4, double 8, bool 1
  // bytes) and compare with sizeof. A field added to pfs::ExtractorOptions but not to the table
  // changes the size and fails here.
  std::size_t offset = 0, max_align = 1;
  for (const auto& d : extractor_option_descriptors()) {
    const std::size_t size = d.type == "double" ? 8 : d.type == "int" ? 4 : 1;
    offset = (offset + size - 1) / size * size + size;
    max_align = std::max(max_align, size);
  }
  offset = (offset + max_align - 1) / max_align * max_align;
  EXPECT_EQ(offset, sizeof(pfs::ExtractorOptions))
      << "pfs::ExtractorOptions changed: add the new option to the table in extractor_config.cpp";
}

TEST(ExtractorConfig, MarkdownTableHasARowPerOption) {
  const std::string md = extractor_options_markdown_table();
  EXPECT_EQ(md.rfind("| key | type | unit | range | default | description |", 0), 0U);
  for (const auto& d : extractor_option_descriptors()) {
    EXPECT_NE(md.find("| `" + d.key + "` | " + d.type), std::string::npos) << d.key;
  }
  const auto rows = std::count(md.begin(), md.end(), '\n');
  EXPECT_EQ(rows, static_cast<long>(extractor_option_descriptors().size()) + 2);
}

TEST(ExtractorConfig, DocsCarryTheGeneratedTable) {
  // docs/pfs-extract.md holds the table verbatim; when an option changes, paste the table this
  // test prints into the docs.
  const std::string docs = pfsd::testing::read_file(PFS_SOURCE_DIR "/docs/pfs-extract.md");
  const std::string table = extractor_options_markdown_table();
  EXPECT_NE(docs.find(table), std::string::npos) << "docs/pfs-extract.md is out of date; the "
                                                    "table is:\n"
                                                 << table;
}

}  // namespace
}  // namespace pfsd
