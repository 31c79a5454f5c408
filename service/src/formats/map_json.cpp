#include "pfsd/formats/map_json.hpp"

#include <charconv>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace pfsd {
namespace {

// JSON has no NaN or infinity; null keeps the document parseable and the defect visible.
void number(std::ostream& out, double v) {
  if (!std::isfinite(v)) {
    out << "null";
    return;
  }
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.write(buf, r.ptr - buf);
}

void point(std::ostream& out, const pfs::Vec2& p) {
  out << '[';
  number(out, p.x());
  out << ", ";
  number(out, p.y());
  out << ']';
}

void primitive(std::ostream& out, const pfs::Primitive& p) {
  if (p.kind == pfs::Primitive::Kind::kCircle) {
    out << R"({"kind": "circle", "center": )";
    point(out, p.center_m);
    out << R"(, "radius": )";
    number(out, p.radius_m);
  } else {
    out << R"({"kind": "rectangle", "center": )";
    point(out, p.center_m);
    out << R"(, "length": )";
    number(out, p.length_m);
    out << R"(, "width": )";
    number(out, p.width_m);
    out << R"(, "yaw": )";
    number(out, p.yaw_rad);
  }
  out << '}';
}

// Separators of the two layouts: indented lines (pfs extract --json) or one line (pfs echo).
struct Layout {
  const char* before_points;
  const char* before_attributes;
  const char* before_primitives;
  const char* first_primitive;
  const char* next_primitive;
  const char* after_primitives;  // when there is at least one
};
constexpr Layout kIndented{",\n    ", "],\n    ", "]},\n  ", "\n    ", ",\n    ", "\n  ]"};
constexpr Layout kOneLine{", ", "], ", "]}, ", "", ", ", "]"};

// "boundary": {...}, "primitives": [...] -- the part both layouts share.
void boundary_and_primitives(std::ostream& out, const pfs::PfsMap& map, const Layout& l) {
  if (map.attributes.size() != map.control_points.size()) {
    throw std::invalid_argument("PFS map has " + std::to_string(map.control_points.size()) +
                                " control points but " + std::to_string(map.attributes.size()) +
                                " attributes");
  }
  out << "\"boundary\": {\"degree\": " << map.degree << ", \"closed\": true, \"uniform\": true"
      << l.before_points << "\"control_points\": [";
  for (std::size_t i = 0; i < map.control_points.size(); ++i) {
    out << (i == 0 ? "" : ", ");
    point(out, map.control_points[i]);
  }
  out << l.before_attributes << "\"attributes\": [";
  for (std::size_t i = 0; i < map.attributes.size(); ++i) {
    out << (i == 0 ? "" : ", ") << '"' << pfs::to_string(map.attributes[i]) << '"';
  }
  out << l.before_primitives << "\"primitives\": [";
  for (std::size_t i = 0; i < map.primitives.size(); ++i) {
    out << (i == 0 ? l.first_primitive : l.next_primitive);
    primitive(out, map.primitives[i]);
  }
  out << (map.primitives.empty() ? "]" : l.after_primitives);
}

}  // namespace

void write_map_json(std::ostream& out, const pfs::PfsMap& map,
                    const pfs::ExtractionTiming& timing) {
  out << "{\n  ";
  boundary_and_primitives(out, map, kIndented);
  out << ",\n  \"timing_us\": {\"total\": ";
  number(out, timing.total_us);
  for (int s = 0; s < pfs::ExtractionTiming::kStageCount; ++s) {
    out << ", \"" << pfs::ExtractionTiming::stage_name(s) << "\": ";
    number(out, timing.stage_us[static_cast<std::size_t>(s)]);
  }
  out << "}\n}\n";
}

void write_map_json_line(std::ostream& out, const pfs::PfsMap& map) {
  out << "{\"stamp_ns\": " << map.stamp_ns << ", \"map_pose_in_world\": [";
  number(out, map.map_pose_in_world.x_m);
  out << ", ";
  number(out, map.map_pose_in_world.y_m);
  out << ", ";
  number(out, map.map_pose_in_world.yaw_rad);
  out << "], ";
  boundary_and_primitives(out, map, kOneLine);
  out << '}';
}

std::string map_to_json_line(const pfs::PfsMap& map) {
  std::ostringstream s;
  write_map_json_line(s, map);
  return s.str();
}

std::string map_to_json(const pfs::PfsMap& map, const pfs::ExtractionTiming& timing) {
  std::ostringstream s;
  write_map_json(s, map, timing);
  return s.str();
}

}  // namespace pfsd
