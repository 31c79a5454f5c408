// Reading the extractor's options from YAML (the `extractor:` section of pfsd.yaml and of
// `pfs extract --config`), driven by one table that is also the source of the configuration
// reference in docs/, so the documented keys, units, ranges and defaults cannot drift.
#pragma once

#include <string>
#include <vector>

#include "pfs/extract/extractor.hpp"
#include "pfsd/config/yaml_reader.hpp"

namespace pfsd {

/// One option of the extractor as the configuration reference shows it.
struct OptionDescriptor {
  std::string key;            ///< YAML key (carries the unit when there is one)
  std::string type;           ///< "int", "double" or "bool"
  std::string unit;           ///< "m", "rad", "m^2", "cells", "" (dimensionless / count)
  std::string range;          ///< e.g. "(0.5, 1]", "one of 1, 3, 5", "true or false"
  std::string default_value;  ///< from pfs::ExtractorOptions{} (the paper's Table II)
  std::string description;
};

/// Every option of pfs::ExtractorOptions, in declaration order.
std::vector<OptionDescriptor> extractor_option_descriptors();

/// Builds the options from the keys of `section` (the `extractor:` mapping). Absent keys keep
/// the defaults of pfs::ExtractorOptions. Throws ConfigError naming file, line and key for a
/// wrong type, a value out of range or inconsistent options (occupied_threshold must be below
/// free_threshold, control_points above degree). Does not call section.finish(): the caller
/// does, after reading any keys of its own, so unknown keys are reported.
pfs::ExtractorOptions read_extractor_options(YamlMap& section);

/// Loads `path` and reads its top-level `extractor:` section (required), finishing it so
/// unknown keys in it are errors. Other top-level sections are left alone: they belong to the
/// daemon's other components, so config/pfsd.yaml itself can be passed. Throws ConfigError.
pfs::ExtractorOptions load_extractor_options_file(const std::string& path);

/// The configuration reference as a Markdown table (key, type, unit, range, default,
/// description), generated from extractor_option_descriptors().
std::string extractor_options_markdown_table();

}  // namespace pfsd
