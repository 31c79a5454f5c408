// Reading the extractor's options from YAML (the `extractor:` section of pfsd.yaml and of
// `pfs extract --config`), driven by one table that is also the source of the configuration
// reference in docs/, so the documented keys, units, ranges and defaults cannot drift.
#pragma once

#include <string>
#include <vector>

#include "pfs/extract/extractor.hpp"
#include "pfsd/config/option_table.hpp"  // OptionDescriptor
#include "pfsd/config/yaml_reader.hpp"

namespace pfsd {

/// Every option of pfs::ExtractorOptions, in declaration order (defaults from
/// pfs::ExtractorOptions{}: the paper's Table II).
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
