#include "pfsd/config/radar_config.hpp"

#include <cmath>
#include <sstream>

#include "pfsd/config/option_table.hpp"

namespace pfsd {

namespace {
constexpr double kDeg = M_PI / 180.0;

RadarSensorOptions sensor(const char* frame_id, pfs::MountingPose mounting, double fov_az_deg,
                          double range_max_m) {
  // pfs sim's radar defaults (RadarSimOptions): 4 deg elevation, 0.5 m minimum range.
  return {frame_id, mounting, fov_az_deg * kDeg, 4.0 * kDeg, 0.5, range_max_m};
}
}  // namespace

std::vector<RadarSensorOptions> RadarInputOptions::default_radar_sensors() {
  const pfs::MountingPose front{3.7, 0.0, 0.5, 0.0, 0.0, 0.0};
  return {
      sensor("radar", front, 17.0, 150.0),  // pfs sim's default radar
      sensor("front_far", front, 17.0, 150.0),
      sensor("front_long_range", front, 17.0, 150.0),
      sensor("front_near", front, 56.0, 60.0),
      sensor("front_left_corner", {3.6, 0.8, 0.5, 0.0, 0.0, 45.0 * kDeg}, 150.0, 60.0),
      sensor("front_right_corner", {3.6, -0.8, 0.5, 0.0, 0.0, -45.0 * kDeg}, 150.0, 60.0),
  };
}

const OptionTable<RadarInputOptions>& radar_input_table() {
  static const auto table = [] {
    using R = RadarInputOptions;
    OptionTable<R> t;
    t.choice("unknown_frame_ids", &R::unknown_frame_ids, {"reject", "accept"},
             "a scan whose header.frame_id is not in `sensors`: reject (unknown_sensor), or "
             "accept the geometry it claims (bounded by `limits` only)")
        .real("position_tolerance_m", &R::position_tolerance_m, 0, 1, "m",
              "a scan's mounting x, y, z may differ this much from its sensor's")
        .real("angle_tolerance_rad", &R::angle_tolerance_rad, 0, 0.5, "rad",
              "its mounting angles likewise; its FOV may exceed the sensor's by this much")
        .real("range_tolerance_m", &R::range_tolerance_m, 0, 100, "m",
              "its range limits may lie this much outside the sensor's");
    return t;
  }();
  return table;
}

const OptionTable<RadarSensorOptions>& radar_sensor_table() {
  static const auto table = [] {
    using S = RadarSensorOptions;
    OptionTable<S> t;
    t.text("frame_id", &S::frame_id, "header.frame_id of this radar's scans (required, unique)")
        .real("fov_azimuth_rad", &S::fov_azimuth_rad, 0, 2 * M_PI, "rad",
              "full horizontal opening angle: a scan may claim at most this", true)
        .real("fov_elevation_rad", &S::fov_elevation_rad, 0, M_PI, "rad",
              "full vertical opening angle: a scan may claim at most this")
        .real("range_min_m", &S::range_min_m, 0, 10000, "m",
              "a scan may claim a range_min_m no lower than this")
        .real("range_max_m", &S::range_max_m, 0, 10000, "m",
              "a scan may claim a range_max_m at most this", true);
    return t;
  }();
  return table;
}

void read_radar_options(YamlMap& section, RadarInputOptions& out) {
  radar_input_table().read(section, out);
  if (!section.has("sensors")) return;
  out.sensors.clear();
  for (YamlMap& e : section.get_map_list("sensors")) {
    RadarSensorOptions r;
    radar_sensor_table().read(e, r);
    YamlMap mounting = e.get_map("mounting");
    mounting_option_table().read(mounting, r.mounting);
    mounting.finish();
    e.finish();
    if (r.frame_id.empty()) throw e.error("frame_id", "required");
    if (!(r.range_max_m > r.range_min_m)) throw e.error("range_max_m", "must exceed range_min_m");
    for (const RadarSensorOptions& o : out.sensors) {
      if (o.frame_id == r.frame_id) throw e.error("frame_id", "listed twice: " + r.frame_id);
    }
    out.sensors.push_back(r);
  }
}

std::string radar_sensors_yaml(const std::vector<RadarSensorOptions>& sensors) {
  std::ostringstream s;
  s << "  sensors:  # the radars of pfs sim's scenes; a vehicle lists its own\n";
  for (const RadarSensorOptions& r : sensors) {
    const auto rows = radar_sensor_table().describe(r);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      s << (i == 0 ? "    - " : "      ") << rows[i].key << ": " << rows[i].default_value << "\n";
    }
    s << "      mounting: {";
    const auto m = mounting_option_table().describe(r.mounting);
    for (std::size_t i = 0; i < m.size(); ++i) {
      s << (i == 0 ? "" : ", ") << m[i].key << ": " << m[i].default_value;
    }
    s << "}\n";
  }
  return s.str();
}

RadarGeometryCheck::RadarGeometryCheck(const RadarInputOptions& options)
    : options_(options), tolerance_(options.tolerance()) {
  tolerance_.validate();
}

pfs::SampleError RadarGeometryCheck::check(std::string_view frame_id,
                                           const pfs::RadarScan& scan) const {
  for (const RadarSensorOptions& r : options_.sensors) {
    if (r.frame_id == frame_id) return pfs::check_radar_geometry(scan, r.geometry(), tolerance_);
  }
  return options_.unknown_frame_ids == "accept" ? pfs::SampleError::kNone
                                                : pfs::SampleError::kUnknownSensor;
}

}  // namespace pfsd
