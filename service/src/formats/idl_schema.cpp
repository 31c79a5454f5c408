#include "pfsd/formats/idl_schema.hpp"

#include <set>
#include <stdexcept>
#include <vector>

namespace pfsd::idl {
namespace {

const char* find_text(const std::string& name) {
  for (std::size_t i = 0; i < kIdlTextCount; ++i)
    if (name == kIdlTexts[i].name) return kIdlTexts[i].text;
  return nullptr;
}

/// The types a definition includes (`#include "pkg/msg/Type.idl"`), in order.
std::vector<std::string> includes(const std::string& body) {
  std::vector<std::string> out;
  const std::string key = "#include \"";
  for (std::size_t p = body.find(key); p != std::string::npos; p = body.find(key, p + 1)) {
    const std::size_t start = p + key.size();
    const std::size_t end = body.find(".idl\"", start);
    if (end == std::string::npos) break;
    out.push_back(body.substr(start, end - start));
  }
  return out;
}

/// Depth first, each type once, in the order of the includes.
void collect(const std::string& name, std::set<std::string>& seen, std::string& out) {
  const char* text = find_text(name);
  if (text == nullptr) throw std::invalid_argument("no IDL for the type " + name);
  for (const std::string& dep : includes(text)) {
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
