#include "pfsd/formats/cpm_json.hpp"

#include <charconv>
#include <cmath>

namespace pfsd {
namespace {

void number(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

}  // namespace

std::string cpm_region_json(const pfs::CpmRegion& region, const pfs::PfsMap& map) {
  std::string out = "{\"stamp_ns\": " + std::to_string(map.stamp_ns) + ", \"referencePose\": {\"x_m\": ";
  number(out, map.map_pose_in_world.x_m);
  out += ", \"y_m\": ";
  number(out, map.map_pose_in_world.y_m);
  out += ", \"yaw_rad\": ";
  number(out, map.map_pose_in_world.yaw_rad);
  out += "}, \"perceptionRegion\": {\"perceptionRegionConfidence\": " +
         std::to_string(region.confidence_percent) +
         ", \"perceptionRegionShape\": {\"polygonal\": {\"polygon\": [";
  for (std::size_t i = 0; i < region.polygon_cm.size(); ++i) {
    if (i) out += ", ";
    out += "{\"xCoordinate\": " + std::to_string(region.polygon_cm[i][0]) +
           ", \"yCoordinate\": " + std::to_string(region.polygon_cm[i][1]) + "}";
  }
  out += "]}}, \"shadowingApplies\": ";
  out += region.shadowing_applies ? "true" : "false";
  out += "}, \"pfs\": {\"edgeAttributes\": [";
  for (std::size_t i = 0; i < region.edges.size(); ++i) {
    if (i) out += ", ";
    out += region.edges[i] == pfs::BoundarySource::kUnknown ? "\"unknown\"" : "\"obstacle\"";
  }
  out += "], \"maxErrorM\": ";
  number(out, region.max_error_m);
  out += "}}";
  return out;
}

}  // namespace pfsd
