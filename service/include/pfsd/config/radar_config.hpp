// The radars pfsd reads (rt/sensors/radar/scan), by header.frame_id: each one's geometry comes
// from configuration, and a scan must agree with it. A scan's mounting, field of view and range
// limits decide where and how much free space it clears, so a writer that could choose them
// could erase any building around the vehicle with an empty scan (issue #18).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "pfs/mapping/sample_validation.hpp"
#include "pfs/types.hpp"
#include "pfsd/config/yaml_reader.hpp"

namespace pfsd {

/// One configured radar: its frame_id and the geometry its scans must agree with.
struct RadarSensorOptions {
  std::string frame_id;
  pfs::MountingPose mounting;
  double fov_azimuth_rad = 0.0;
  double fov_elevation_rad = 0.0;
  double range_min_m = 0.0;
  double range_max_m = 0.0;
  pfs::RadarGeometry geometry() const {
    return {mounting, fov_azimuth_rad, fov_elevation_rad, range_min_m, range_max_m};
  }
};

/// The `radar` section.
struct RadarInputOptions {
  /// "reject": a scan whose frame_id is not in `sensors` is rejected (unknown_sensor);
  /// "accept": it is taken with the geometry it claims (bounded by `limits` only).
  std::string unknown_frame_ids = "reject";
  double position_tolerance_m = 0.05;
  double angle_tolerance_rad = 0.01;
  double range_tolerance_m = 0.5;
  /// The defaults are the radars of pfs sim's scenes (config/scenarios/); a vehicle lists its own.
  std::vector<RadarSensorOptions> sensors = default_radar_sensors();

  pfs::GeometryTolerance tolerance() const {
    return {position_tolerance_m, angle_tolerance_rad, range_tolerance_m};
  }
  static std::vector<RadarSensorOptions> default_radar_sensors();
};

template <class T>
class OptionTable;
/// The tables of the section's keys and of one `sensors` entry (its `mounting` is laser.mounting's
/// table), for the reader and the generated docs.
const OptionTable<RadarInputOptions>& radar_input_table();
const OptionTable<RadarSensorOptions>& radar_sensor_table();
const OptionTable<pfs::MountingPose>& mounting_option_table();  // daemon_config.cpp

/// Reads the `radar` section (the caller finishes it). A `sensors` list replaces the default one.
void read_radar_options(YamlMap& section, RadarInputOptions& out);
/// The `sensors` list as YAML (two spaces in), for the default configuration.
std::string radar_sensors_yaml(const std::vector<RadarSensorOptions>& sensors);

/// The check the radar input applies to every scan, after its value checks. Thread-compatible
/// and immutable after construction (the DDS thread and offline replay call it).
class RadarGeometryCheck {
 public:
  explicit RadarGeometryCheck(const RadarInputOptions& options);
  /// kNone, kUnknownSensor or kGeometryMismatch.
  pfs::SampleError check(std::string_view frame_id, const pfs::RadarScan& scan) const;

 private:
  RadarInputOptions options_;
  pfs::GeometryTolerance tolerance_;
};

}  // namespace pfsd
