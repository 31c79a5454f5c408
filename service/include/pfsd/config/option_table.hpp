// One table per options struct: it reads the struct from a YAML mapping (typed, range-checked,
// defaults from the struct) and describes every key for the configuration reference, so the
// docs are generated from the same table the reader uses and cannot drift.
#pragma once

#include <charconv>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "pfsd/config/yaml_reader.hpp"

namespace pfsd {

/// One option as the configuration reference shows it.
struct OptionDescriptor {
  std::string key;            ///< YAML key (carries the unit when there is one)
  std::string type;           ///< "int", "double", "bool" or "string"
  std::string unit;           ///< "m", "rad", "m^2", "cells", "" (dimensionless / count)
  std::string range;          ///< e.g. "(0.5, 1]", "one of 1, 3, 5", "true or false"
  std::string default_value;  ///< from the options struct's default member initialisers
  std::string description;
};

/// The valid values of a real option: an interval whose ends may each be open. `text`, when
/// set, is shown instead of the interval, in the docs and in errors (e.g. "[0, 2 pi]").
struct OptionRange {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;
  bool max_open = false;
  const char* text = nullptr;
};

/// The shortest text that reads back as `v` (errors quote the value exactly as it was read).
inline std::string exact_number(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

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

  /// A real option in `range`; a value outside it is "value V is out of range R" (R: its text).
  OptionTable& real(const char* key, double T::*member, OptionRange range, const char* unit,
                    const char* doc) {
    const std::string range_text = range.text != nullptr ? std::string(range.text)
                                                         : std::string(range.min_open ? "(" : "[") +
                                                               num(range.min) + ", " +
                                                               num(range.max) +
                                                               (range.max_open ? ")" : "]");
    entries_.push_back(
        {[=](YamlMap& m, T& t) {
           const double v = m.get_double(key, t.*member);
           const bool above = range.min_open ? v > range.min : v >= range.min;
           const bool below = range.max_open ? v < range.max : v <= range.max;
           if (!above || !below) {
             throw m.error(key, "value " + exact_number(v) + " is out of range " + range_text);
           }
           t.*member = v;
         },
         [=](const T& t) {
           return OptionDescriptor{key, "double", unit, range_text, num(t.*member), doc};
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

  /// An integer option restricted to a set of values (e.g. odd filter sizes).
  template <class I>
  OptionTable& one_of(const char* key, I T::*member, std::vector<long long> allowed,
                      const char* unit, const char* doc) {
    std::string range_text = "one of ";
    for (std::size_t i = 0; i < allowed.size(); ++i) {
      range_text += (i == 0 ? "" : ", ") + std::to_string(allowed[i]);
    }
    entries_.push_back(
        {[=](YamlMap& m, T& t) {
           const long long v = m.get_int(key, static_cast<long long>(t.*member));
           bool found = false;
           for (const long long a : allowed) found = found || a == v;
           if (!found) {
             throw m.error(key, "value " + std::to_string(v) + " is out of range " + range_text);
           }
           t.*member = static_cast<I>(v);
         },
         [=](const T& t) {
           return OptionDescriptor{key, "int", unit, range_text, std::to_string(t.*member), doc};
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

  /// A rule between options, checked by read() once every key is read: `broken` returns why
  /// the options break it ("" when they keep it), reported as an error of `key`.
  OptionTable& rule(const char* key, std::function<std::string(const T&)> broken) {
    rules_.push_back({key, std::move(broken)});
    return *this;
  }

  /// Reads every key of the table from `map` into `out`; absent keys keep out's values. Then
  /// checks the rules. Does not finish() the map: the caller may read more keys first.
  void read(YamlMap& map, T& out) const {
    for (const auto& e : entries_) e.read(map, out);
    for (const auto& r : rules_) {
      const std::string why = r.broken(out);
      if (!why.empty()) throw map.error(r.key, why);
    }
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
  struct Rule {
    const char* key;
    std::function<std::string(const T&)> broken;
  };
  std::vector<Entry> entries_;
  std::vector<Rule> rules_;
};

}  // namespace pfsd
