#include "pfsd/config/yaml_reader.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <map>
#include <sstream>

namespace pfsd {
namespace {

std::string format_error(const std::string& file, int line, const std::string& key,
                         const std::string& what) {
  std::ostringstream s;
  s << file;
  if (line > 0) s << ':' << line;
  if (!key.empty()) s << ": key '" << key << "'";
  s << ": " << what;
  return s.str();
}

std::string describe(const YAML::Node& n) {
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a sequence";
  if (n.IsMap()) return "a mapping";
  return "nothing";
}

}  // namespace

ConfigError::ConfigError(std::string file, int line, std::string key, const std::string& what)
    : std::runtime_error(format_error(file, line, key, what)),
      file_(std::move(file)),
      line_(line),
      key_(std::move(key)) {}

namespace {

/// Closes a descriptor on every way out.
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

/// Throws for a key given twice in a mapping, anywhere below `n`. Nodes shared through aliases
/// are walked once (by the position of their anchor), so a "billion laughs" file costs its size.
void check_duplicate_keys(const YAML::Node& n, const std::string& file, const std::string& path,
                          std::set<std::size_t>& walked) {
  if (!n.IsMap() && !n.IsSequence()) return;
  if (!n.Mark().is_null() && !walked.insert(static_cast<std::size_t>(n.Mark().pos)).second) return;
  const auto line_of = [](const YAML::Node& k) { return k.Mark().is_null() ? 0 : k.Mark().line + 1; };
  if (n.IsSequence()) {
    std::size_t i = 0;
    for (const auto& e : n) {
      check_duplicate_keys(e, file, path + "[" + std::to_string(i++) + "]", walked);
    }
    return;
  }
  std::map<std::string, int> first_line;
  for (const auto& kv : n) {
    if (!kv.first.IsScalar()) continue;  // a complex key is never one of ours: finish() names it
    const std::string& key = kv.first.Scalar();
    const std::string full = path.empty() ? key : path + "." + key;
    const auto [it, fresh] = first_line.emplace(key, line_of(kv.first));
    if (!fresh) {
      throw ConfigError(file, line_of(kv.first), full,
                        "duplicate key (first at line " + std::to_string(it->second) +
                            "): give each key once");
    }
    check_duplicate_keys(kv.second, file, full, walked);
  }
}

}  // namespace

std::string read_config_text(const std::string& path, std::size_t max_bytes,
                             const std::atomic<bool>* cancel) {
  const auto fail = [&](const std::string& what) { return ConfigError(path, 0, "", what); };
  // Non-blocking open: a FIFO without a writer reads as empty instead of blocking here.
  Fd f{::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC)};
  if (f.fd < 0) throw fail(std::string("cannot open file: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(f.fd, &st) != 0) throw fail(std::string("cannot read file: ") + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) throw fail("is a directory, not a configuration file");
  const std::string too_big = "larger than " + std::to_string(max_bytes) +
                              " bytes, the limit of a configuration file";
  if (S_ISREG(st.st_mode) && static_cast<std::size_t>(st.st_size) > max_bytes) throw fail(too_big);
  std::string text;
  char buf[65536];
  while (true) {
    if (cancel != nullptr && cancel->load()) throw fail("reading was cancelled");
    const ssize_t n = ::read(f.fd, buf, sizeof buf);
    if (n > 0) {
      text.append(buf, static_cast<std::size_t>(n));
      if (text.size() > max_bytes) throw fail(too_big);
      continue;
    }
    if (n == 0) break;  // end of file (a pipe: every writer closed)
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) {
      throw fail(std::string("cannot read file: ") + std::strerror(errno));
    }
    pollfd p{f.fd, POLLIN, 0};
    ::poll(&p, 1, 100);  // a pipe with a writer and no data yet: wait, looking at `cancel`
  }
  return text;
}

YAML::Node parse_yaml_text(const std::string& text, const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path, e.mark.is_null() ? 0 : e.mark.line + 1, "",
                      "not valid YAML: " + e.msg);
  }
  std::set<std::size_t> walked;
  check_duplicate_keys(root, path, "", walked);
  return root;
}

YAML::Node load_yaml_file(const std::string& path) {
  return parse_yaml_text(read_config_text(path), path);
}

YamlMap::YamlMap(const YAML::Node& node, std::string file, std::string path)
    : node_(node), file_(std::move(file)), path_(std::move(path)) {
  if (node_.IsDefined() && !node_.IsNull() && !node_.IsMap()) {
    throw ConfigError(file_, line(), path_, "expected a mapping, found " + describe(node_));
  }
}

std::string YamlMap::full_key(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

int YamlMap::line() const {
  const YAML::Mark m = node_.Mark();
  return m.is_null() ? 0 : m.line + 1;
}

int YamlMap::line_of(const std::string& key) const {
  if (node_.IsMap()) {
    for (const auto& kv : node_) {
      if (kv.first.IsScalar() && kv.first.Scalar() == key) {
        const YAML::Mark m = kv.first.Mark();
        return m.is_null() ? line() : m.line + 1;
      }
    }
  }
  return line();
}

ConfigError YamlMap::error(const std::string& key, const std::string& what) const {
  return ConfigError(file_, line_of(key), full_key(key), what);
}

bool YamlMap::has(const std::string& key) const {
  return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

YAML::Node YamlMap::value(const std::string& key, bool required) {
  read_.insert(key);
  if (!has(key)) {
    if (required) throw error(key, "is required but missing");
    // A default-constructed YAML::Node is a *defined* null node; callers test IsDefined().
    return YAML::Node(YAML::NodeType::Undefined);
  }
  return node_[key];
}

YAML::Node YamlMap::raw(const std::string& key) { return value(key, false); }

double YamlMap::get_double(const std::string& key, double def, double min, double max) {
  const YAML::Node n = value(key, false);
  double v = def;
  if (n.IsDefined()) {
    if (!n.IsScalar()) throw error(key, "expected a number, found " + describe(n));
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      throw error(key, "expected a number, found " + describe(n));
    }
    if (!std::isfinite(v)) throw error(key, "must be finite, found " + describe(n));
  }
  if (v < min || v > max) {
    std::ostringstream s;
    s << "value " << v << " is out of range [" << min << ", " << max << "]";
    throw error(key, s.str());
  }
  return v;
}

double YamlMap::require_double(const std::string& key, double min, double max) {
  value(key, true);
  return get_double(key, 0.0, min, max);
}

long long YamlMap::get_int(const std::string& key, long long def, long long min, long long max) {
  const YAML::Node n = value(key, false);
  long long v = def;
  if (n.IsDefined()) {
    if (!n.IsScalar()) throw error(key, "expected an integer, found " + describe(n));
    try {
      v = n.as<long long>();
    } catch (const YAML::Exception&) {
      throw error(key, "expected an integer, found " + describe(n));
    }
  }
  if (v < min || v > max) {
    std::ostringstream s;
    s << "value " << v << " is out of range [" << min << ", " << max << "]";
    throw error(key, s.str());
  }
  return v;
}

long long YamlMap::require_int(const std::string& key, long long min, long long max) {
  value(key, true);
  return get_int(key, 0, min, max);
}

bool YamlMap::get_bool(const std::string& key, bool def) {
  const YAML::Node n = value(key, false);
  if (!n.IsDefined()) return def;
  if (!n.IsScalar()) throw error(key, "expected true or false, found " + describe(n));
  try {
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    throw error(key, "expected true or false, found " + describe(n));
  }
}

std::string YamlMap::get_string(const std::string& key, const std::string& def) {
  const YAML::Node n = value(key, false);
  if (!n.IsDefined()) return def;
  if (!n.IsScalar()) throw error(key, "expected a string, found " + describe(n));
  return n.Scalar();
}

std::string YamlMap::require_string(const std::string& key) {
  value(key, true);
  return get_string(key, "");
}

std::string YamlMap::get_enum(const std::string& key, const std::string& def,
                              const std::vector<std::string>& allowed) {
  const std::string v = get_string(key, def);
  for (const auto& a : allowed) {
    if (a == v) return v;
  }
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  throw error(key, "'" + v + "' is not one of: " + list);
}

std::vector<double> YamlMap::get_doubles(const std::string& key, std::vector<double> def,
                                         int n) {
  const YAML::Node node = value(key, false);
  if (!node.IsDefined()) return def;
  if (!node.IsSequence()) throw error(key, "expected a sequence of numbers, found " + describe(node));
  std::vector<double> out;
  for (const auto& e : node) {
    try {
      out.push_back(e.as<double>());
    } catch (const YAML::Exception&) {
      throw error(key, "expected a sequence of numbers, found element " + describe(e));
    }
    if (!std::isfinite(out.back())) throw error(key, "elements must be finite");
  }
  if (n >= 0 && static_cast<int>(out.size()) != n) {
    throw error(key, "expected " + std::to_string(n) + " numbers, found " +
                         std::to_string(out.size()));
  }
  return out;
}

std::vector<double> YamlMap::require_doubles(const std::string& key, int n) {
  value(key, true);
  return get_doubles(key, {}, n);
}

YamlMap YamlMap::get_map(const std::string& key) {
  const YAML::Node n = value(key, false);
  if (n.IsDefined() && !n.IsMap()) throw error(key, "expected a mapping, found " + describe(n));
  return YamlMap(n, file_, full_key(key));
}

std::vector<YamlMap> YamlMap::get_map_list(const std::string& key) {
  const YAML::Node n = value(key, false);
  std::vector<YamlMap> out;
  if (!n.IsDefined()) return out;
  if (!n.IsSequence()) throw error(key, "expected a sequence, found " + describe(n));
  std::size_t i = 0;
  for (const auto& e : n) {
    const std::string p = full_key(key) + "[" + std::to_string(i++) + "]";
    if (!e.IsMap()) {
      const YAML::Mark m = e.Mark();
      throw ConfigError(file_, m.is_null() ? 0 : m.line + 1, p,
                        "expected a mapping, found " + describe(e));
    }
    out.emplace_back(e, file_, p);
  }
  return out;
}

void YamlMap::finish() const {
  if (!node_.IsMap()) return;
  for (const auto& kv : node_) {
    const std::string k = kv.first.Scalar();
    if (read_.count(k) == 0) {
      throw ConfigError(file_, kv.first.Mark().line + 1, full_key(k), "unknown key");
    }
  }
}

}  // namespace pfsd
