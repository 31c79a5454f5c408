#include "pfs/sim/scenario.hpp"

#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace pfs::sim {

namespace {

[[noreturn]] void fail(const std::string& field, const std::string& what) {
  throw std::invalid_argument(field + ": " + what);
}
void positive(const std::string& field, double v) {
  if (!std::isfinite(v) || v <= 0.0) fail(field, "must be finite and > 0");
}
void non_negative(const std::string& field, double v) {
  if (!std::isfinite(v) || v < 0.0) fail(field, "must be finite and >= 0");
}
void finite(const std::string& field, double v) {
  if (!std::isfinite(v)) fail(field, "must be finite");
}
void probability(const std::string& field, double v) {
  if (!(v >= 0.0 && v <= 1.0)) fail(field, "must be within [0, 1]");
}
void points(const std::string& field, const std::vector<Vec2>& pts, std::size_t min_count) {
  if (pts.size() < min_count) fail(field, "needs at least " + std::to_string(min_count) + " points");
  for (const auto& p : pts)
    if (!p.allFinite()) fail(field, "points must be finite");
}
void mounting(const std::string& field, const MountingPose& m) {
  if (!is_finite(m)) fail(field, "must be finite");
}
std::string at(const std::string& list, std::size_t i) { return list + "[" + std::to_string(i) + "]"; }

constexpr std::size_t kMaxVehicles = 16;


void validate_world(const World& w) {
  for (std::size_t i = 0; i < w.polylines.size(); ++i) {
    const auto& p = w.polylines[i];
    points(at("world.polylines", i) + ".points", p.points_m, 2);
    positive(at("world.polylines", i) + ".height_m", p.height_m);
    positive(at("world.polylines", i) + ".thickness_m", p.thickness_m);
    finite(at("world.polylines", i) + ".rcs_dbsm", p.rcs_dbsm);
  }
  for (std::size_t i = 0; i < w.polygons.size(); ++i) {
    points(at("world.polygons", i) + ".points", w.polygons[i].vertices_m, 3);
    positive(at("world.polygons", i) + ".height_m", w.polygons[i].height_m);
    finite(at("world.polygons", i) + ".rcs_dbsm", w.polygons[i].rcs_dbsm);
  }
  for (std::size_t i = 0; i < w.circles.size(); ++i) {
    const auto& c = w.circles[i];
    if (!c.center_m.allFinite()) fail(at("world.circles", i) + ".center", "must be finite");
    positive(at("world.circles", i) + ".radius_m", c.radius_m);
    positive(at("world.circles", i) + ".height_m", c.height_m);
    finite(at("world.circles", i) + ".rcs_dbsm", c.rcs_dbsm);
  }
  for (std::size_t i = 0; i < w.boxes.size(); ++i) {
    const auto& b = w.boxes[i];
    if (!b.center_m.allFinite()) fail(at("world.boxes", i) + ".center", "must be finite");
    positive(at("world.boxes", i) + ".length_m", b.length_m);
    positive(at("world.boxes", i) + ".width_m", b.width_m);
    positive(at("world.boxes", i) + ".height_m", b.height_m);
    finite(at("world.boxes", i) + ".yaw", b.yaw_rad);
    finite(at("world.boxes", i) + ".rcs_dbsm", b.rcs_dbsm);
  }
  for (std::size_t i = 0; i < w.movers.size(); ++i) {
    const auto& m = w.movers[i];
    const std::string f = at("world.movers", i);
    points(f + ".path", m.path_m, 2);
    double len = 0.0;
    for (std::size_t k = 0; k + 1 < m.path_m.size(); ++k) len += (m.path_m[k + 1] - m.path_m[k]).norm();
    if (!(len > 0.0)) fail(f + ".path", "must have a non-zero length");
    non_negative(f + ".speed_mps", m.speed_mps);
    finite(f + ".start_offset_m", m.start_offset_m);
    finite(f + ".start_time_s", m.start_time_s);
    positive(f + ".length_m", m.length_m);
    positive(f + ".width_m", m.width_m);
    positive(f + ".height_m", m.height_m);
    finite(f + ".rcs_dbsm", m.rcs_dbsm);
  }
}

// `p`: the prefix of every field name ("" for the top-level vehicle, "vehicles[k]." else).
void validate_vehicle(const std::string& p, const VehicleSpec& sc) {
  positive(p + "vehicle.length_m", sc.footprint.length_m);
  positive(p + "vehicle.width_m", sc.footprint.width_m);
  non_negative(p + "vehicle.rear_overhang_m", sc.footprint.rear_overhang_m);
  positive(p + "vehicle.height_m", sc.body_height_m);
  finite(p + "vehicle.rcs_dbsm", sc.rcs_dbsm);
  if (sc.radars.size() + sc.cameras.size() > 64) fail(p + "sensors", "at most 64 radars and cameras");

  const auto& e = sc.ego_motion;
  positive(p + "sensors.ego_motion.period_ns", static_cast<double>(e.period_ns));
  non_negative(p + "sensors.ego_motion.phase_ns", static_cast<double>(e.phase_ns));
  non_negative(p + "sensors.ego_motion.speed_sigma_mps", e.speed_sigma_mps);
  non_negative(p + "sensors.ego_motion.yaw_rate_sigma", e.yaw_rate_sigma_radps);
  finite(p + "sensors.ego_motion.yaw_rate_bias", e.yaw_rate_bias_radps);
  non_negative(p + "sensors.ego_motion.acceleration_sigma_mps2", e.acceleration_sigma_mps2);
  if (!(e.speed_scale_error > -0.5 && e.speed_scale_error < 0.5))
    fail(p + "sensors.ego_motion.speed_scale_error", "must be within (-0.5, 0.5)");
  if (!(std::abs(e.yaw_drift_rad_per_m) <= 0.01))
    fail(p + "sensors.ego_motion.yaw_drift", "must be within +-0.01 rad/m (57 deg per 100 m)");

  const auto& g = sc.global_pose;
  positive(p + "global_pose.period_ns", static_cast<double>(g.period_ns));
  non_negative(p + "global_pose.phase_ns", static_cast<double>(g.phase_ns));
  non_negative(p + "global_pose.sigma_xy_m", g.sigma_xy_m);
  non_negative(p + "global_pose.sigma_yaw", g.sigma_yaw_rad);
  non_negative(p + "global_pose.bias_sigma_xy_m", g.bias_sigma_xy_m);
  non_negative(p + "global_pose.bias_sigma_yaw", g.bias_sigma_yaw_rad);
  positive(p + "global_pose.bias_correlation_time_s", g.bias_correlation_time_s);

  for (std::size_t i = 0; i < sc.radars.size(); ++i) {
    const auto& r = sc.radars[i];
    const std::string f = p + at("sensors.radars", i);
    mounting(f + ".mounting", r.mounting);
    if (!(r.fov_azimuth_rad > 0.0 && r.fov_azimuth_rad < 2.0 * M_PI)) fail(f + ".fov_azimuth", "must be within (0, 360) deg");
    if (!(r.fov_elevation_rad > 0.0 && r.fov_elevation_rad < M_PI)) fail(f + ".fov_elevation", "must be within (0, 180) deg");
    non_negative(f + ".range_min_m", r.range_min_m);
    positive(f + ".range_max_m", r.range_max_m);
    if (!(r.range_max_m > r.range_min_m)) fail(f + ".range_max_m", "must exceed range_min_m");
    non_negative(f + ".range_sigma_m", r.range_sigma_m);
    non_negative(f + ".azimuth_sigma", r.azimuth_sigma_rad);
    non_negative(f + ".range_rate_sigma_mps", r.range_rate_sigma_mps);
    non_negative(f + ".rcs_sigma_dbsm", r.rcs_sigma_dbsm);
    positive(f + ".ray_spacing", r.ray_spacing_rad);
    if (r.fov_azimuth_rad / r.ray_spacing_rad > 100000.0) fail(f + ".ray_spacing", "gives more than 100000 rays");
    probability(f + ".detection_probability", r.detection_probability);
    if (!(r.full_detection_range_fraction > 0.0 && r.full_detection_range_fraction <= 1.0))
      fail(f + ".full_detection_range_fraction", "must be within (0, 1]");
    finite(f + ".reference_rcs_dbsm", r.reference_rcs_dbsm);
    if (!(r.clutter_per_scan >= 0.0 && r.clutter_per_scan <= 1000.0)) fail(f + ".clutter_per_scan", "must be within [0, 1000]");
    non_negative(f + ".min_object_height_m", r.min_object_height_m);
    if (r.max_detections < 0 || r.max_detections > 100000) fail(f + ".max_detections", "must be within [0, 100000]");
    positive(f + ".period_ns", static_cast<double>(r.period_ns));
    non_negative(f + ".phase_ns", static_cast<double>(r.phase_ns));
  }
  for (std::size_t i = 0; i < sc.cameras.size(); ++i) {
    const auto& c = sc.cameras[i];
    const std::string f = p + at("sensors.stereo", i);
    mounting(f + ".mounting", c.mounting);
    if (c.width_px < 8 || c.width_px > 4096) fail(f + ".width_px", "must be within [8, 4096]");
    if (c.height_px < 8 || c.height_px > 4096) fail(f + ".height_px", "must be within [8, 4096]");
    positive(f + ".fx_px", c.fx_px);
    positive(f + ".fy_px", c.fy_px);
    finite(f + ".cx_px", c.cx_px);
    finite(f + ".cy_px", c.cy_px);
    positive(f + ".baseline_m", c.baseline_m);
    non_negative(f + ".disparity_sigma_px", c.disparity_sigma_px);
    probability(f + ".invalid_probability", c.invalid_probability);
    positive(f + ".disparity_scale", c.disparity_scale);
    positive(f + ".max_range_m", c.max_range_m);
    positive(f + ".period_ns", static_cast<double>(c.period_ns));
    non_negative(f + ".phase_ns", static_cast<double>(c.phase_ns));
  }
  // The trajectory checks its own profile (EgoTrajectory's constructor).
  const Pose2& start = sc.trajectory.start_pose_in_world;
  finite(p + "ego.start", start.x_m + start.y_m + start.yaw_rad);
  if (!p.empty()) {
    // The profile's own messages name "ego...": say which vehicle's.
    try {
      const EgoTrajectory check(sc.trajectory);
    } catch (const std::invalid_argument& ex) {
      throw std::invalid_argument(p + ex.what());
    }
  }
}

}  // namespace

void validate(const Scenario& sc) {
  if (!(sc.duration_s > 0.0 && sc.duration_s <= 3600.0)) fail("duration_s", "must be within (0, 3600]");
  validate_world(sc.world);
  if (sc.vehicles.empty()) {
    validate_vehicle("", ego_vehicle(sc));
  } else {
    if (sc.vehicles.size() > kMaxVehicles)
      fail("vehicles", "at most " + std::to_string(kMaxVehicles) + " vehicles");
    for (std::size_t k = 0; k < sc.vehicles.size(); ++k) {
      const std::string f = at("vehicles", k);
      if (sc.vehicles[k].name.empty()) fail(f + ".name", "must not be empty");
      for (std::size_t j = 0; j < k; ++j) {
        if (sc.vehicles[j].name == sc.vehicles[k].name)
          fail(f + ".name", "repeats vehicles[" + std::to_string(j) + "]'s name '" + sc.vehicles[k].name + "'");
        if (sc.vehicles[j].vehicle_id == sc.vehicles[k].vehicle_id)
          fail(f + ".vehicle_id", "repeats vehicles[" + std::to_string(j) + "]'s id " +
                                      std::to_string(sc.vehicles[k].vehicle_id));
      }
      validate_vehicle(f + ".", sc.vehicles[k]);
    }
  }
  if (sc.shared_frame_origin) {
    const GeodeticOrigin& o = *sc.shared_frame_origin;
    if (!(std::abs(o.latitude_deg) <= 90.0)) fail("shared_frame.origin.latitude_deg", "must be within [-90, 90]");
    if (!(std::abs(o.longitude_deg) <= 180.0)) fail("shared_frame.origin.longitude_deg", "must be within [-180, 180]");
    if (!(std::abs(o.altitude_m) <= 1e5)) fail("shared_frame.origin.altitude_m", "must be within +-100 km");
  }
}

std::size_t vehicle_count(const Scenario& s) { return s.vehicles.empty() ? 1 : s.vehicles.size(); }

VehicleSpec ego_vehicle(const Scenario& s) {
  VehicleSpec v;
  v.name = s.vehicle_name;
  v.vehicle_id = s.vehicle_id;
  v.trajectory = s.ego;
  v.footprint = s.vehicle;
  v.body_height_m = s.body_height_m;
  v.rcs_dbsm = s.rcs_dbsm;
  v.ego_motion = s.ego_motion;
  v.radars = s.radars;
  v.cameras = s.cameras;
  v.global_pose = s.global_pose;
  return v;
}

VehicleSpec vehicle_spec(const Scenario& s, std::size_t k) {
  if (k >= vehicle_count(s))
    throw std::out_of_range("vehicle " + std::to_string(k) + ": the scene has " +
                            std::to_string(vehicle_count(s)) + " vehicle(s)");
  return s.vehicles.empty() ? ego_vehicle(s) : s.vehicles[k];
}

Scenario as_seen_by(const Scenario& s, std::size_t k) {
  const VehicleSpec v = vehicle_spec(s, k);
  Scenario out = s;
  out.vehicle_name = v.name;
  out.vehicle_id = v.vehicle_id;
  out.ego = v.trajectory;
  out.vehicle = v.footprint;
  out.body_height_m = v.body_height_m;
  out.rcs_dbsm = v.rcs_dbsm;
  out.ego_motion = v.ego_motion;
  out.radars = v.radars;
  out.cameras = v.cameras;
  out.global_pose = v.global_pose;
  return out;
}

std::optional<std::size_t> find_vehicle(const Scenario& s, const std::string& name_or_index) {
  const std::size_t n = vehicle_count(s);
  for (std::size_t k = 0; k < n; ++k)
    if ((s.vehicles.empty() ? s.vehicle_name : s.vehicles[k].name) == name_or_index) return k;
  if (name_or_index.empty() || name_or_index.size() > 6) return std::nullopt;
  std::size_t k = 0;
  for (const char c : name_or_index) {
    if (c < '0' || c > '9') return std::nullopt;
    k = 10 * k + static_cast<std::size_t>(c - '0');
  }
  if (k >= n) return std::nullopt;
  return k;
}

}  // namespace pfs::sim
