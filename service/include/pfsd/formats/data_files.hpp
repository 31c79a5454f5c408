// Where shipped data files (QoS profiles, scenes) are found.
#pragma once

#include <optional>
#include <string>

namespace pfsd {

/// Finds `relative` (e.g. "qos/pfsd_qos.xml") in the installed data directory
/// (PFS_INSTALL_DATADIR) or, for a build that was not installed, the source tree's config/.
/// Returns nullopt when neither has it.
std::optional<std::string> find_data_file(const std::string& relative);

/// `path` as given when absolute, else relative to the directory of `base_file`.
std::string resolve_relative_to(const std::string& path, const std::string& base_file);

}  // namespace pfsd
