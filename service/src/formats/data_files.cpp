#include "pfsd/formats/data_files.hpp"

#include <filesystem>

namespace pfsd {

std::optional<std::string> find_data_file(const std::string& relative) {
  for (const char* dir : {PFS_INSTALL_DATADIR, PFS_SOURCE_CONFIG_DIR}) {
    const std::filesystem::path p = std::filesystem::path(dir) / relative;
    std::error_code ec;
    if (std::filesystem::exists(p, ec)) return p.string();
  }
  return std::nullopt;
}

std::string resolve_relative_to(const std::string& path, const std::string& base_file) {
  const std::filesystem::path p(path);
  if (p.is_absolute() || path.empty()) return path;
  return (std::filesystem::path(base_file).parent_path() / p).string();
}

}  // namespace pfsd
