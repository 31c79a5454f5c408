#include "pfsd/formats/scenario_loader.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <stdexcept>

#include "pfs/sim/trajectory.hpp"
#include "pfsd/config/yaml_reader.hpp"

namespace pfsd {

namespace {

namespace fs = std::filesystem;
using pfs::Vec2;
using pfs::sim::kDegToRad;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::size_t kMaxItems = 100000;  // per list: a scene file cannot exhaust memory
constexpr double kMaxCoordM = 1.0e6;

int line_of(const YAML::Node& n) { return n.Mark().is_null() ? 0 : n.Mark().line + 1; }

Vec2 point_from(const YAML::Node& n, const std::string& file, const std::string& key) {
  if (!n.IsSequence() || n.size() != 2)
    throw ConfigError(file, line_of(n), key, "expected a point [x_m, y_m]");
  Vec2 p;
  for (std::size_t i = 0; i < 2; ++i) {
    try {
      p[static_cast<Eigen::Index>(i)] = n[i].as<double>();
    } catch (const YAML::Exception&) {
      throw ConfigError(file, line_of(n), key, "expected a point [x_m, y_m] of numbers");
    }
  }
  if (!p.allFinite() || p.cwiseAbs().maxCoeff() > kMaxCoordM)
    throw ConfigError(file, line_of(n), key, "coordinates must be finite and within +-1e6 m");
  return p;
}

Vec2 require_point(YamlMap& m, const std::string& key) {
  if (!m.has(key)) throw m.error(key, "is required but missing");
  return point_from(m.raw(key), m.file(), m.full_key(key));
}

std::vector<Vec2> require_points(YamlMap& m, const std::string& key, std::size_t min_count) {
  if (!m.has(key)) throw m.error(key, "is required but missing");
  const YAML::Node n = m.raw(key);
  if (!n.IsSequence()) throw m.error(key, "expected a sequence of points [[x_m, y_m], ...]");
  if (n.size() < min_count) throw m.error(key, "needs at least " + std::to_string(min_count) + " points");
  if (n.size() > kMaxItems) throw m.error(key, "more than 100000 points");
  std::vector<Vec2> pts;
  for (std::size_t i = 0; i < n.size(); ++i)
    pts.push_back(point_from(n[i], m.file(), m.full_key(key) + "[" + std::to_string(i) + "]"));
  return pts;
}

// A polyline given as an arc: {center, radius_m, start_deg, end_deg, step_deg}.
std::vector<Vec2> arc_points(YamlMap& arc) {
  const Vec2 c = require_point(arc, "center");
  const double r = arc.require_double("radius_m", 0.01, kMaxCoordM);
  const double a0 = arc.require_double("start_deg", -3600.0, 3600.0);
  const double a1 = arc.require_double("end_deg", -3600.0, 3600.0);
  const double step = arc.get_double("step_deg", 5.0, 0.1, 90.0);
  arc.finish();
  const auto n = static_cast<std::size_t>(std::ceil(std::abs(a1 - a0) / step));
  if (n < 1) throw arc.error("end_deg", "must differ from start_deg");
  std::vector<Vec2> pts;
  for (std::size_t i = 0; i <= n; ++i) {
    const double a = (a0 + (a1 - a0) * static_cast<double>(i) / static_cast<double>(n)) * kDegToRad;
    pts.emplace_back(c.x() + r * std::cos(a), c.y() + r * std::sin(a));
  }
  return pts;
}

pfs::MountingPose mounting_from(YamlMap m, const pfs::MountingPose& def) {
  pfs::MountingPose p;
  p.x_m = m.get_double("x_m", def.x_m, -50.0, 50.0);
  p.y_m = m.get_double("y_m", def.y_m, -50.0, 50.0);
  p.z_m = m.get_double("z_m", def.z_m, 0.0, 20.0);
  p.roll_rad = m.get_double("roll_deg", def.roll_rad / kDegToRad, -180.0, 180.0) * kDegToRad;
  p.pitch_rad = m.get_double("pitch_deg", def.pitch_rad / kDegToRad, -90.0, 90.0) * kDegToRad;
  p.yaw_rad = m.get_double("yaw_deg", def.yaw_rad / kDegToRad, -180.0, 180.0) * kDegToRad;
  m.finish();
  return p;
}

std::int64_t seconds_to_ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

void check_count(YamlMap& m, const std::string& key, std::size_t n) {
  if (n > kMaxItems) throw m.error(key, "more than 100000 elements");
}

// Positions along from -> to every spacing_m (both ends included when they fall on the grid).
std::vector<Vec2> row_positions(YamlMap& m) {
  const Vec2 a = require_point(m, "from");
  const Vec2 b = require_point(m, "to");
  const double spacing = m.require_double("spacing_m", 0.05, kMaxCoordM);
  const double len = (b - a).norm();
  const double count = std::floor(len / spacing + 1e-9) + 1.0;
  if (count > static_cast<double>(kMaxItems)) throw m.error("spacing_m", "gives more than 100000 objects");
  std::vector<Vec2> pts;
  const Vec2 u = len > 0.0 ? Vec2((b - a) / len) : Vec2(1.0, 0.0);
  for (int i = 0; i < static_cast<int>(count); ++i) pts.push_back(a + u * (spacing * i));
  return pts;
}

void read_world(YamlMap w, pfs::sim::World& world) {
  auto polylines = w.get_map_list("polylines");
  check_count(w, "polylines", polylines.size());
  for (auto& m : polylines) {
    pfs::sim::SimPolyline p;
    if (m.has("points") == m.has("arc"))
      throw ConfigError(m.file(), m.line(), m.full_key("points"), "give exactly one of 'points' and 'arc'");
    if (m.has("points")) {
      p.points_m = require_points(m, "points", 2);
    } else {
      YamlMap arc = m.get_map("arc");
      p.points_m = arc_points(arc);
    }
    p.closed = m.get_bool("closed", false);
    p.height_m = m.get_double("height_m", p.height_m, 0.01, 1000.0);
    p.thickness_m = m.get_double("thickness_m", p.thickness_m, 0.01, 100.0);
    p.rcs_dbsm = m.get_double("rcs_dbsm", p.rcs_dbsm, -50.0, 80.0);
    m.finish();
    world.polylines.push_back(std::move(p));
  }
  auto polygons = w.get_map_list("polygons");
  check_count(w, "polygons", polygons.size());
  for (auto& m : polygons) {
    pfs::sim::SimPolygon p;
    p.vertices_m = require_points(m, "points", 3);
    p.height_m = m.get_double("height_m", p.height_m, 0.01, 1000.0);
    p.rcs_dbsm = m.get_double("rcs_dbsm", p.rcs_dbsm, -50.0, 80.0);
    m.finish();
    world.polygons.push_back(std::move(p));
  }
  const auto read_circle = [](YamlMap& m, pfs::sim::SimCircle& c) {
    c.radius_m = m.get_double("radius_m", c.radius_m, 0.01, 1000.0);
    c.height_m = m.get_double("height_m", c.height_m, 0.01, 1000.0);
    c.rcs_dbsm = m.get_double("rcs_dbsm", c.rcs_dbsm, -50.0, 80.0);
  };
  auto circles = w.get_map_list("circles");
  check_count(w, "circles", circles.size());
  for (auto& m : circles) {
    pfs::sim::SimCircle c;
    c.center_m = require_point(m, "center");
    read_circle(m, c);
    m.finish();
    world.circles.push_back(c);
  }
  for (auto& m : w.get_map_list("circle_rows")) {
    pfs::sim::SimCircle c;
    read_circle(m, c);
    for (const Vec2& p : row_positions(m)) {
      c.center_m = p;
      world.circles.push_back(c);
    }
    m.finish();
    check_count(w, "circle_rows", world.circles.size());
  }
  const auto read_box = [](YamlMap& m, pfs::sim::SimBox& b) {
    b.length_m = m.get_double("length_m", b.length_m, 0.01, 1000.0);
    b.width_m = m.get_double("width_m", b.width_m, 0.01, 1000.0);
    b.height_m = m.get_double("height_m", b.height_m, 0.01, 1000.0);
    b.rcs_dbsm = m.get_double("rcs_dbsm", b.rcs_dbsm, -50.0, 80.0);
  };
  auto boxes = w.get_map_list("boxes");
  check_count(w, "boxes", boxes.size());
  for (auto& m : boxes) {
    pfs::sim::SimBox b;
    b.center_m = require_point(m, "center");
    b.yaw_rad = m.get_double("yaw_deg", 0.0, -360.0, 360.0) * kDegToRad;
    read_box(m, b);
    m.finish();
    world.boxes.push_back(b);
  }
  for (auto& m : w.get_map_list("box_rows")) {
    pfs::sim::SimBox b;
    read_box(m, b);
    const auto pos = row_positions(m);
    const Vec2 d = require_point(m, "to") - require_point(m, "from");
    // Boxes stand along the row unless turned (e.g. 90 for cars parked side by side).
    b.yaw_rad = std::atan2(d.y(), d.x()) + m.get_double("yaw_offset_deg", 0.0, -360.0, 360.0) * kDegToRad;
    for (const Vec2& p : pos) {
      b.center_m = p;
      world.boxes.push_back(b);
    }
    m.finish();
    check_count(w, "box_rows", world.boxes.size());
  }
  auto movers = w.get_map_list("movers");
  check_count(w, "movers", movers.size());
  for (auto& m : movers) {
    pfs::sim::MovingObject o;
    o.path_m = require_points(m, "path", 2);
    o.loop = m.get_bool("loop", false);
    o.speed_mps = m.get_double("speed_mps", o.speed_mps, 0.0, 100.0);
    o.start_offset_m = m.get_double("start_offset_m", 0.0, 0.0, kMaxCoordM);
    o.start_time_s = m.get_double("start_time_s", 0.0, 0.0, 3600.0);
    o.length_m = m.get_double("length_m", o.length_m, 0.1, 100.0);
    o.width_m = m.get_double("width_m", o.width_m, 0.1, 100.0);
    o.height_m = m.get_double("height_m", o.height_m, 0.1, 100.0);
    o.rcs_dbsm = m.get_double("rcs_dbsm", o.rcs_dbsm, -50.0, 80.0);
    double len = 0.0;
    for (std::size_t i = 0; i + 1 < o.path_m.size(); ++i) len += (o.path_m[i + 1] - o.path_m[i]).norm();
    if (!(len > 0.0)) throw m.error("path", "must have a non-zero length");
    m.finish();
    world.movers.push_back(std::move(o));
  }
  w.finish();
}

void read_ego(YamlMap e, pfs::sim::EgoTrajectorySpec& ego) {
  YamlMap start = e.get_map("start");
  ego.start_pose_in_world.x_m = start.get_double("x_m", 0.0, -kMaxCoordM, kMaxCoordM);
  ego.start_pose_in_world.y_m = start.get_double("y_m", 0.0, -kMaxCoordM, kMaxCoordM);
  ego.start_pose_in_world.yaw_rad = start.get_double("yaw_deg", 0.0, -360.0, 360.0) * kDegToRad;
  start.finish();
  ego.initial_speed_mps = e.get_double("initial_speed_mps", 0.0, 0.0, 100.0);
  if (!e.has("profile")) throw e.error("profile", "is required but missing");
  auto profile = e.get_map_list("profile");
  if (profile.empty()) throw e.error("profile", "needs at least one segment");
  check_count(e, "profile", profile.size());
  double total_s = 0.0;
  for (auto& m : profile) {
    pfs::sim::EgoProfileSegment s;
    s.duration_s = m.require_double("duration_s", 0.001, 3600.0);
    s.speed_mps = m.get_double("speed_mps", ego.segments.empty() ? ego.initial_speed_mps : ego.segments.back().speed_mps,
                               0.0, 100.0);
    s.yaw_rate_radps = m.get_double("yaw_rate_dps", 0.0, -180.0, 180.0) * kDegToRad;
    total_s += s.duration_s;
    if (total_s > 3600.0) throw m.error("duration_s", "the profile lasts longer than one hour");
    m.finish();
    ego.segments.push_back(s);
  }
  e.finish();
}

void read_sensors(YamlMap s, pfs::sim::Scenario& sc) {
  {
    YamlMap m = s.get_map("ego_motion");
    auto& o = sc.ego_motion;
    o.period_ns = seconds_to_ns(m.get_double("period_s", 0.01, 0.001, 1.0));
    o.phase_ns = seconds_to_ns(m.get_double("phase_s", 0.0, 0.0, 10.0));
    o.speed_sigma_mps = m.get_double("speed_sigma_mps", o.speed_sigma_mps, 0.0, 10.0);
    o.yaw_rate_sigma_radps = m.get_double("yaw_rate_sigma_dps", o.yaw_rate_sigma_radps / kDegToRad, 0.0, 90.0) * kDegToRad;
    o.yaw_rate_bias_radps = m.get_double("yaw_rate_bias_dps", 0.0, -90.0, 90.0) * kDegToRad;
    o.acceleration_sigma_mps2 = m.get_double("acceleration_sigma_mps2", o.acceleration_sigma_mps2, 0.0, 50.0);
    o.has_acceleration = m.get_bool("has_acceleration", o.has_acceleration);
    o.speed_scale_error = m.get_double("speed_scale_error", 0.0, -0.2, 0.2);
    // deg per 100 m -> rad per m
    o.yaw_drift_rad_per_m = m.get_double("yaw_drift_deg_per_100m", 0.0, -10.0, 10.0) * kDegToRad / 100.0;
    m.finish();
  }
  auto radars = s.get_map_list("radars");
  auto cameras = s.get_map_list("stereo");
  if (radars.size() + cameras.size() > 64) throw s.error("radars", "at most 64 radars and cameras");
  for (auto& m : radars) {
    pfs::sim::RadarSimOptions o;
    o.name = m.get_string("name", "radar" + std::to_string(sc.radars.size()));
    o.mounting = mounting_from(m.get_map("mounting"), o.mounting);
    o.fov_azimuth_rad = m.get_double("fov_azimuth_deg", 17.0, 0.1, 359.0) * kDegToRad;
    o.fov_elevation_rad = m.get_double("fov_elevation_deg", 4.0, 0.1, 179.0) * kDegToRad;
    o.range_min_m = m.get_double("range_min_m", o.range_min_m, 0.0, 1000.0);
    o.range_max_m = m.get_double("range_max_m", o.range_max_m, 0.1, 1000.0);
    if (!(o.range_max_m > o.range_min_m)) throw m.error("range_max_m", "must exceed range_min_m");
    o.range_sigma_m = m.get_double("range_sigma_m", o.range_sigma_m, 0.0, 100.0);
    o.azimuth_sigma_rad = m.get_double("azimuth_sigma_deg", o.azimuth_sigma_rad / kDegToRad, 0.0, 45.0) * kDegToRad;
    o.range_rate_sigma_mps = m.get_double("range_rate_sigma_mps", o.range_rate_sigma_mps, 0.0, 100.0);
    o.rcs_sigma_dbsm = m.get_double("rcs_sigma_dbsm", o.rcs_sigma_dbsm, 0.0, 50.0);
    o.ray_spacing_rad = m.get_double("ray_spacing_deg", o.ray_spacing_rad / kDegToRad, 0.01, 10.0) * kDegToRad;
    o.detection_probability = m.get_double("detection_probability", o.detection_probability, 0.0, 1.0);
    o.full_detection_range_fraction =
        m.get_double("full_detection_range_fraction", o.full_detection_range_fraction, 0.01, 1.0);
    o.reference_rcs_dbsm = m.get_double("reference_rcs_dbsm", o.reference_rcs_dbsm, -100.0, 100.0);
    o.clutter_per_scan = m.get_double("clutter_per_scan", o.clutter_per_scan, 0.0, 1000.0);
    o.min_object_height_m = m.get_double("min_object_height_m", o.min_object_height_m, 0.0, 100.0);
    o.max_detections = static_cast<int>(m.get_int("max_detections", o.max_detections, 0, 100000));
    o.period_ns = seconds_to_ns(m.get_double("period_s", 0.065, 0.001, 10.0));
    o.phase_ns = seconds_to_ns(m.get_double("phase_s", 0.0, 0.0, 10.0));
    m.finish();
    sc.radars.push_back(o);
  }
  for (auto& m : cameras) {
    pfs::sim::StereoSimOptions o;
    o.name = m.get_string("name", "stereo" + std::to_string(sc.cameras.size()));
    o.mounting = mounting_from(m.get_map("mounting"), o.mounting);
    o.width_px = static_cast<std::uint32_t>(m.get_int("width_px", o.width_px, 8, 4096));
    o.height_px = static_cast<std::uint32_t>(m.get_int("height_px", o.height_px, 8, 4096));
    o.fx_px = m.get_double("fx_px", o.fx_px * o.width_px / 320.0, 1.0, 1e5);
    o.fy_px = m.get_double("fy_px", o.fx_px, 1.0, 1e5);
    o.cx_px = m.get_double("cx_px", 0.5 * (o.width_px - 1.0), -1e5, 1e5);
    o.cy_px = m.get_double("cy_px", 0.5 * (o.height_px - 1.0), -1e5, 1e5);
    o.baseline_m = m.get_double("baseline_m", o.baseline_m, 0.01, 10.0);
    o.disparity_sigma_px = m.get_double("disparity_sigma_px", o.disparity_sigma_px, 0.0, 100.0);
    o.invalid_probability = m.get_double("invalid_probability", o.invalid_probability, 0.0, 1.0);
    o.disparity_scale = m.get_double("disparity_scale", o.disparity_scale, 1e-4, 1.0);
    o.max_range_m = m.get_double("max_range_m", o.max_range_m, 0.1, 1000.0);
    o.period_ns = seconds_to_ns(m.get_double("period_s", 0.05, 0.001, 10.0));
    o.phase_ns = seconds_to_ns(m.get_double("phase_s", 0.0, 0.0, 10.0));
    m.finish();
    sc.cameras.push_back(o);
  }
  s.finish();
}

void read_vehicle_body(YamlMap v, pfs::sim::Scenario& sc) {
  sc.vehicle.length_m = v.get_double("length_m", sc.vehicle.length_m, 0.5, 30.0);
  sc.vehicle.width_m = v.get_double("width_m", sc.vehicle.width_m, 0.3, 5.0);
  sc.vehicle.rear_overhang_m = v.get_double("rear_overhang_m", sc.vehicle.rear_overhang_m, 0.0, sc.vehicle.length_m);
  sc.body_height_m = v.get_double("height_m", sc.body_height_m, 0.1, 10.0);
  sc.rcs_dbsm = v.get_double("rcs_dbsm", sc.rcs_dbsm, -50.0, 80.0);
  v.finish();
}

void read_global_pose(YamlMap g, pfs::sim::GlobalPoseSimOptions& o, bool enabled_by_default) {
  o.enabled = g.get_bool("enabled", enabled_by_default);
  o.period_ns = seconds_to_ns(g.get_double("period_s", 0.1, 0.001, 10.0));
  o.phase_ns = seconds_to_ns(g.get_double("phase_s", 0.0, 0.0, 10.0));
  o.sigma_xy_m = g.get_double("sigma_xy_m", o.sigma_xy_m, 0.0, 100.0);
  o.sigma_yaw_rad = g.get_double("sigma_yaw_deg", o.sigma_yaw_rad / kDegToRad, 0.0, 90.0) * kDegToRad;
  o.bias_sigma_xy_m = g.get_double("bias_sigma_xy_m", o.bias_sigma_xy_m, 0.0, 100.0);
  o.bias_sigma_yaw_rad = g.get_double("bias_sigma_yaw_deg", o.bias_sigma_yaw_rad / kDegToRad, 0.0, 90.0) * kDegToRad;
  o.bias_correlation_time_s = g.get_double("bias_correlation_time_s", o.bias_correlation_time_s, 0.1, 1e5);
  g.finish();
}

// One entry of `vehicles:`. Keys it does not give (vehicle, sensors, global_pose) come from the
// file's top level, so a platoon of identical cars names its sensors once.
pfs::sim::VehicleSpec read_vehicle(YamlMap v, const YAML::Node& root, const std::string& file,
                                   std::size_t index) {
  pfs::sim::Scenario sc;  // its top-level ego fields carry the vehicle being read
  sc.vehicle_name = v.get_string("name", "vehicle" + std::to_string(index));
  if (sc.vehicle_name.empty()) throw v.error("name", "must not be empty");
  sc.vehicle_id = static_cast<std::uint32_t>(
      v.get_int("vehicle_id", static_cast<long long>(index) + 1, 0, std::numeric_limits<std::uint32_t>::max()));
  const auto section = [&](const char* key) {
    if (v.has(key)) return v.get_map(key);
    YAML::Node shared;  // null (an empty section) unless the file's top level gives it
    for (const auto& kv : root)
      if (kv.first.Scalar() == key) shared = kv.second;
    return YamlMap(shared, file, key);
  };
  read_vehicle_body(section("vehicle"), sc);
  if (!v.has("ego")) throw v.error("ego", "is required but missing (each vehicle has its own trajectory)");
  read_ego(v.get_map("ego"), sc.ego);
  read_sensors(section("sensors"), sc);
  if (v.has("odometry")) {  // this vehicle's drift, over the (shared) sensors' ego_motion
    YamlMap o = v.get_map("odometry");
    sc.ego_motion.speed_scale_error = o.get_double("speed_scale_error", sc.ego_motion.speed_scale_error, -0.2, 0.2);
    sc.ego_motion.yaw_drift_rad_per_m =
        o.get_double("yaw_drift_deg_per_100m", sc.ego_motion.yaw_drift_rad_per_m / kDegToRad * 100.0, -10.0, 10.0) *
        kDegToRad / 100.0;
    o.finish();
  }
  read_global_pose(section("global_pose"), sc.global_pose, true);
  v.finish();
  return pfs::sim::ego_vehicle(sc);
}

}  // namespace

pfs::sim::Scenario scenario_from_yaml(const YAML::Node& root, const std::string& file) {
  YamlMap m(root, file);
  if (!root.IsMap()) throw ConfigError(file, 0, "", "a scenario file must be a mapping");
  pfs::sim::Scenario sc;
  sc.name = m.get_string("name", fs::path(file).stem().string());
  sc.description = m.get_string("description", "");
  sc.duration_s = m.require_double("duration_s", 0.001, 3600.0);
  sc.start_stamp_ns = m.get_int("start_stamp_ns", 0, 0, std::numeric_limits<std::int64_t>::max() / 2);
  if (m.has("shared_frame")) {
    YamlMap f = m.get_map("shared_frame");
    if (!f.has("origin")) throw f.error("origin", "is required but missing");
    YamlMap o = f.get_map("origin");
    pfs::sim::GeodeticOrigin g;
    g.latitude_deg = o.require_double("latitude_deg", -90.0, 90.0);
    g.longitude_deg = o.require_double("longitude_deg", -180.0, 180.0);
    g.altitude_m = o.get_double("altitude_m", 0.0, -1000.0, 1e4);
    o.finish();
    f.finish();
    sc.shared_frame_origin = g;
  }
  if (m.has("vehicles")) {
    if (m.has("ego")) throw m.error("ego", "give each vehicle its own 'ego' under 'vehicles', not one at the top");
    auto list = m.get_map_list("vehicles");
    if (list.empty()) throw m.error("vehicles", "needs at least one vehicle");
    if (list.size() > 16) throw m.error("vehicles", "at most 16 vehicles");
    std::vector<int> lines;
    for (std::size_t k = 0; k < list.size(); ++k) {
      lines.push_back(list[k].line());
      sc.vehicles.push_back(read_vehicle(std::move(list[k]), root, file, k));
      for (std::size_t j = 0; j < k; ++j) {
        const std::string key = "vehicles[" + std::to_string(k) + "]";
        if (sc.vehicles[j].name == sc.vehicles[k].name)
          throw ConfigError(file, lines[k], key + ".name", "repeats the name of vehicles[" + std::to_string(j) + "]");
        if (sc.vehicles[j].vehicle_id == sc.vehicles[k].vehicle_id)
          throw ConfigError(file, lines[k], key + ".vehicle_id",
                            "repeats the id of vehicles[" + std::to_string(j) + "]");
      }
    }
    // The shared sections were read per vehicle; mark them read here.
    for (const char* key : {"vehicle", "sensors", "global_pose"})
      if (m.has(key)) (void)m.raw(key);
    sc = pfs::sim::as_seen_by(sc, 0);
  } else {
    read_vehicle_body(m.get_map("vehicle"), sc);
    if (!m.has("ego")) throw m.error("ego", "is required but missing");
    read_ego(m.get_map("ego"), sc.ego);
    read_sensors(m.get_map("sensors"), sc);
    read_global_pose(m.get_map("global_pose"), sc.global_pose, false);
  }
  read_world(m.get_map("world"), sc.world);
  m.finish();
  // Cross-field checks the reader cannot see key by key; report against the whole file.
  try {
    pfs::sim::validate(sc);
    pfs::sim::EgoTrajectory check(sc.ego);  // vehicles[k]'s are checked by validate
  } catch (const std::invalid_argument& e) {
    throw ConfigError(file, 0, "", e.what());
  }
  return sc;
}

pfs::sim::Scenario load_scenario(const std::string& path) {
  return scenario_from_yaml(load_yaml_file(path), path);
}

std::vector<std::string> scenario_search_dirs() {
  return {std::string(PFS_INSTALL_DATADIR) + "/scenarios", std::string(PFS_SOURCE_CONFIG_DIR) + "/scenarios"};
}

std::string resolve_scenario(const std::string& name_or_path) {
  std::error_code ec;
  if (fs::is_regular_file(name_or_path, ec)) return name_or_path;
  const bool looks_like_path = name_or_path.find('/') != std::string::npos;
  if (!looks_like_path) {
    const std::string file = name_or_path.ends_with(".yaml") ? name_or_path : name_or_path + ".yaml";
    for (const auto& dir : scenario_search_dirs()) {
      const fs::path p = fs::path(dir) / file;
      if (fs::is_regular_file(p, ec)) return p.string();
    }
  }
  throw ConfigError(name_or_path, 0, "", "no such scenario file or shipped scene (see pfs sim --list)");
}

std::vector<ScenarioInfo> list_scenarios() {
  std::map<std::string, ScenarioInfo> found;
  for (const auto& dir : scenario_search_dirs()) {
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      if (it->path().extension() != ".yaml" || !it->is_regular_file(ec)) continue;
      const std::string name = it->path().stem().string();
      if (found.count(name) != 0) continue;  // an earlier directory wins
      ScenarioInfo info;
      info.name = name;
      info.path = it->path().string();
      try {
        const auto sc = load_scenario(info.path);
        info.description = sc.description;
        info.duration_s = sc.duration_s;
        for (std::size_t k = 0; k < pfs::sim::vehicle_count(sc); ++k)
          info.vehicles.push_back(pfs::sim::vehicle_spec(sc, k).name);
      } catch (const ConfigError& e) {
        info.description = std::string("(does not load: ") + e.what() + ")";
      }
      found.emplace(name, std::move(info));
    }
  }
  std::vector<ScenarioInfo> out;
  for (auto& [name, info] : found) out.push_back(std::move(info));
  return out;
}

}  // namespace pfsd
