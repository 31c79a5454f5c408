// One table per options struct: it reads the struct from a YAML mapping (typed, range-checked,
// defaults from the struct) and describes every key for the configuration reference, so the
// docs are generated from the same table the reader uses and cannot drift.
#pragma once

#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "pfsd/config/extractor_config.hpp"  // OptionDescriptor
#include "pfsd/config/yaml_reader.hpp"

namespace pfsd {

template <class T>
class OptionTable {
 public:
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  /// A real option in [min, max] (or (min, max] when min_exclusive).
  OptionTable& real(const char* key, double T::*member, double min, double max, const char* unit,
                    const char* doc, bool min_exclusive = false) {
    entries_.push_back(
        {[=](YamlMap& m, T& t) {
           const double v = m.get_double(key, t.*member, min, max);
           if (min_exclusive && v <= min) {
             throw m.error(key, "must be greater than " + num(min));
           }
           t.*member = v;
         },
         [=](const T& t) {
           return OptionDescriptor{key, "double", unit,
                                   std::string(min_exclusive ? "(" : "[") + num(min) + ", " +
                                       num(max) + (std::isinf(max) ? ")" : "]"),
                                   num(t.*member), doc};
         }});
    return *this;
  }

  template <class I>
  OptionTable& integer(const char* key, I T::*member, long long min, long long max,
                       const char* unit, const char* doc) {
    entries_.push_back({[=](YamlMap& m, T& t) {
                          t.*member = static_cast<I>(
                              m.get_int(key, static_cast<long long>(t.*member), min, max));
                        },
                        [=](const T& t) {
                          return OptionDescriptor{key, "int", unit,
                                                  "[" + std::to_string(min) + ", " +
                                                      std::to_string(max) + "]",
                                                  std::to_string(t.*member), doc};
                        }});
    return *this;
  }

  OptionTable& boolean(const char* key, bool T::*member, const char* doc) {
    entries_.push_back({[=](YamlMap& m, T& t) { t.*member = m.get_bool(key, t.*member); },
                        [=](const T& t) {
                          return OptionDescriptor{key, "bool", "", "true or false",
                                                  t.*member ? "true" : "false", doc};
                        }});
    return *this;
  }

  OptionTable& text(const char* key, std::string T::*member, const char* doc) {
    entries_.push_back({[=](YamlMap& m, T& t) { t.*member = m.get_string(key, t.*member); },
                        [=](const T& t) {
                          return OptionDescriptor{key, "string", "", "any",
                                                  "\"" + t.*member + "\"", doc};
                        }});
    return *this;
  }

  /// A string of at most `max_chars` characters: for a value that ends up in a bounded message
  /// field (msg_bounds.hpp), so a long one is a start-up error, not a message readers reject.
  OptionTable& bounded_text(const char* key, std::string T::*member, std::size_t max_chars,
                            const char* doc) {
    entries_.push_back({[=](YamlMap& m, T& t) {
                          std::string v = m.get_string(key, t.*member);
                          if (v.size() > max_chars) {
                            throw m.error(key, "is " + std::to_string(v.size()) +
                                                   " characters long, at most " +
                                                   std::to_string(max_chars) + " are allowed");
                          }
                          t.*member = std::move(v);
                        },
                        [=](const T& t) {
                          return OptionDescriptor{key, "string", "",
                                                  "at most " + std::to_string(max_chars) +
                                                      " characters",
                                                  "\"" + t.*member + "\"", doc};
                        }});
    return *this;
  }

  /// A string restricted to a set of values.
  OptionTable& choice(const char* key, std::string T::*member, std::vector<std::string> allowed,
                      const char* doc) {
    entries_.push_back({[=](YamlMap& m, T& t) { t.*member = m.get_enum(key, t.*member, allowed); },
                        [=](const T& t) {
                          std::string r = "one of";
                          for (const auto& a : allowed) r += " " + a;
                          return OptionDescriptor{key, "string", "", r, t.*member, doc};
                        }});
    return *this;
  }

  /// Reads every key of the table from `map` into `out`; absent keys keep out's values.
  /// Does not finish() the map: the caller may read more keys first.
  void read(YamlMap& map, T& out) const {
    for (const auto& e : entries_) e.read(map, out);
  }

  std::vector<OptionDescriptor> describe(const T& defaults = T{}) const {
    std::vector<OptionDescriptor> out;
    for (const auto& e : entries_) out.push_back(e.describe(defaults));
    return out;
  }

 private:
  static std::string num(double v) {
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    std::ostringstream s;
    s << v;
    return s.str();
  }
  struct Entry {
    std::function<void(YamlMap&, T&)> read;
    std::function<OptionDescriptor(const T&)> describe;
  };
  std::vector<Entry> entries_;
};

}  // namespace pfsd
