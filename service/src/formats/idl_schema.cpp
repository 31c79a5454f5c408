#include "pfsd/formats/idl_schema.hpp"

#include <regex>
#include <set>
#include <stdexcept>

namespace pfsd::idl {
namespace {

const char* find_text(const std::string& name) {
  for (std::size_t i = 0; i < kIdlTextCount; ++i)
    if (name == kIdlTexts[i].name) return kIdlTexts[i].text;
  return nullptr;
}

/// Depth first, each type once, in the order of the includes.
void collect(const std::string& name, std::set<std::string>& seen, std::string& out) {
  static const std::regex include_line(R"re(#include\s+"([A-Za-z0-9_]+/msg/[A-Za-z0-9_]+)\.idl")re");
  const char* text = find_text(name);
  if (text == nullptr) throw std::invalid_argument("no IDL for the type " + name);
  const std::string body(text);
  for (std::sregex_iterator it(body.begin(), body.end(), include_line), end; it != end; ++it) {
    const std::string dep = (*it)[1].str();
    if (!seen.insert(dep).second) continue;
    out += "\n" + std::string(80, '=') + "\nIDL: " + dep + "\n";
    out += find_text(dep) != nullptr ? find_text(dep) : "";
    collect(dep, seen, out);
  }
}

}  // namespace

std::string ros_type_name(const std::string& dds) {
  std::string s = dds;
  const std::string marker = "::dds_::";
  if (const auto p = s.find(marker); p != std::string::npos) s.erase(p, marker.size() - 2);
  if (!s.empty() && s.back() == '_') s.pop_back();
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.compare(i, 2, "::") == 0) {
      out += '/';
      ++i;
    } else {
      out += s[i];
    }
  }
  return out;
}

std::string ros2idl_schema(const std::string& ros_type) {
  const char* text = find_text(ros_type);
  if (text == nullptr) throw std::invalid_argument("no IDL for the type " + ros_type);
  std::string out = text;
  std::set<std::string> seen{ros_type};
  collect(ros_type, seen, out);
  return out;
}

}  // namespace pfsd::idl
