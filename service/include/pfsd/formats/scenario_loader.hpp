// Scenario files (YAML, docs/scenarios.md) -> pfs::sim::Scenario, strictly: every key typed and
// range-checked, unknown keys rejected, every error a ConfigError naming file, line and key.
#pragma once

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "pfs/sim/scenario.hpp"

namespace pfsd {

/// Reads a scenario file. Throws ConfigError for a missing, unparsable or invalid file.
pfs::sim::Scenario load_scenario(const std::string& path);

/// Builds a scenario from a parsed document; `file` names it in errors and gives the default
/// name (the file's stem).
pfs::sim::Scenario scenario_from_yaml(const YAML::Node& root, const std::string& file);

/// Directories searched for shipped scenes, in order: the installed data directory
/// (PFS_INSTALL_DATADIR/scenarios), then the source tree's config/scenarios.
std::vector<std::string> scenario_search_dirs();

/// An existing file path is returned as is; otherwise `name` (with or without ".yaml") is looked
/// up in scenario_search_dirs(). Throws ConfigError when nothing matches.
std::string resolve_scenario(const std::string& name_or_path);

struct ScenarioInfo {
  std::string name;
  std::string path;
  std::string description;
  double duration_s = 0.0;
  std::vector<std::string> vehicles;  ///< names (one for a single-vehicle scene)
};

/// The shipped scenes (first directory wins for a name), sorted by name. Files that fail to load
/// are listed with the error as their description.
std::vector<ScenarioInfo> list_scenarios();

}  // namespace pfsd
