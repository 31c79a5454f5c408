#include "pfsd/formats/idl_texts.hpp"

#include <algorithm>
#include <stdexcept>

namespace pfsd {
namespace {

/// The types named by `#include "pkg/msg/Type.idl"` lines, in order.
std::vector<std::string> includes_of(std::string_view text) {
  std::vector<std::string> out;
  constexpr std::string_view kInclude = "#include \"";
  std::size_t pos = 0;
  while ((pos = text.find(kInclude, pos)) != std::string_view::npos) {
    const std::size_t start = pos + kInclude.size();
    const std::size_t end = text.find('"', start);
    if (end == std::string_view::npos) break;
    std::string_view file = text.substr(start, end - start);
    if (file.size() > 4 && file.substr(file.size() - 4) == ".idl")
      out.emplace_back(file.substr(0, file.size() - 4));
    pos = end;
  }
  return out;
}

}  // namespace

std::optional<std::string_view> idl_text(std::string_view type_name) {
  const std::vector<IdlText>& t = idl_texts();
  const auto it =
      std::find_if(t.begin(), t.end(), [&](const IdlText& x) { return x.type_name == type_name; });
  if (it == t.end()) return std::nullopt;
  return it->text;
}

std::string ros2idl_schema(std::string_view type_name) {
  const std::optional<std::string_view> main = idl_text(type_name);
  if (!main) throw std::invalid_argument("no IDL for type " + std::string(type_name));
  std::string out(*main);
  // Depth-first over the includes, each type once.
  std::vector<std::string> done = {std::string(type_name)};
  std::vector<std::string> todo = includes_of(*main);
  std::reverse(todo.begin(), todo.end());
  while (!todo.empty()) {
    const std::string name = todo.back();
    todo.pop_back();
    if (std::find(done.begin(), done.end(), name) != done.end()) continue;
    const std::optional<std::string_view> text = idl_text(name);
    if (!text)
      throw std::invalid_argument("IDL of " + std::string(type_name) + " includes unknown " + name);
    done.push_back(name);
    out += "\n" + std::string(80, '=') + "\nIDL: " + name + "\n";
    out += *text;
    std::vector<std::string> more = includes_of(*text);
    for (auto it = more.rbegin(); it != more.rend(); ++it) todo.push_back(*it);
  }
  return out;
}

}  // namespace pfsd
