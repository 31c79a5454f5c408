// Strict reading of YAML configuration: every key is typed and range-checked, a key that is
// never read is an error, and every error names the file, line and key.
#pragma once

#include <yaml-cpp/yaml.h>

#include <atomic>
#include <cstddef>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace pfsd {

/// A configuration error: file, line (1-based, 0 when unknown) and the dotted key path.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, int line, std::string key, const std::string& what);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& key() const { return key_; }

 private:
  std::string file_;
  int line_;
  std::string key_;
};

/// The largest configuration file read (1 MiB; the shipped pfsd.yaml is about 20 kB). yaml-cpp
/// takes about 0.17 s per MB, so a 50 MB file would hold whoever reads it for seconds.
inline constexpr std::size_t kMaxConfigFileBytes = std::size_t{1} << 20;

/// The text of a configuration file. ConfigError for a missing or unreadable file, a directory,
/// and a file larger than `max_bytes` (read no further than that, so /dev/zero is an error too).
/// Pipes and FIFOs are read to their end; while `cancel` (when given) is true the read stops
/// with a ConfigError, so a writer that never finishes cannot hold the reading thread forever.
std::string read_config_text(const std::string& path, std::size_t max_bytes = kMaxConfigFileBytes,
                             const std::atomic<bool>* cancel = nullptr);

/// Parses YAML text read from `path` (errors name it). A key given twice in one mapping is an
/// error naming the key path and both lines: yaml-cpp would silently keep the first.
YAML::Node parse_yaml_text(const std::string& text, const std::string& path);

/// read_config_text + parse_yaml_text: ConfigError for a missing, unreadable, oversized or
/// unparsable file or a duplicate key. An empty file is a null node.
YAML::Node load_yaml_file(const std::string& path);

/// A YAML mapping being read. Each get_* marks its key as read; finish() throws for every key
/// that was present but never read (a typo cannot pass silently). Not thread-safe.
class YamlMap {
 public:
  /// `node` must be a mapping (or null, read as empty); `path` is the dotted prefix of its keys.
  YamlMap(const YAML::Node& node, std::string file, std::string path = "");

  bool has(const std::string& key) const;
  double get_double(const std::string& key, double def,
                    double min = -std::numeric_limits<double>::infinity(),
                    double max = std::numeric_limits<double>::infinity());
  double require_double(const std::string& key,
                        double min = -std::numeric_limits<double>::infinity(),
                        double max = std::numeric_limits<double>::infinity());
  long long get_int(const std::string& key, long long def,
                    long long min = std::numeric_limits<long long>::min(),
                    long long max = std::numeric_limits<long long>::max());
  long long require_int(const std::string& key,
                        long long min = std::numeric_limits<long long>::min(),
                        long long max = std::numeric_limits<long long>::max());
  bool get_bool(const std::string& key, bool def);
  std::string get_string(const std::string& key, const std::string& def);
  std::string require_string(const std::string& key);
  /// A string restricted to one of `allowed`.
  std::string get_enum(const std::string& key, const std::string& def,
                       const std::vector<std::string>& allowed);
  /// A sequence of numbers of exactly `n` elements (n < 0: any length).
  std::vector<double> get_doubles(const std::string& key, std::vector<double> def, int n = -1);
  std::vector<double> require_doubles(const std::string& key, int n = -1);
  /// A nested mapping (empty when absent). The child must be finished by the caller.
  YamlMap get_map(const std::string& key);
  /// A sequence of mappings; each element must be finished by the caller.
  std::vector<YamlMap> get_map_list(const std::string& key);
  /// The raw node of a key, marked read (for readers with their own structure).
  YAML::Node raw(const std::string& key);

  /// Throws ConfigError naming the first key that was never read.
  void finish() const;

  /// Builds an error for `key` of this map (line of the key when present).
  [[nodiscard]] ConfigError error(const std::string& key, const std::string& what) const;

  const std::string& file() const { return file_; }
  std::string full_key(const std::string& key) const;
  int line() const;

 private:
  YAML::Node value(const std::string& key, bool required);
  int line_of(const std::string& key) const;

  YAML::Node node_;
  std::string file_;
  std::string path_;
  std::set<std::string> read_;
};

}  // namespace pfsd
