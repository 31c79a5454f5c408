#include "pfs/sim/sensor_models.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pfs::sim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Vec2 rotate(const Vec2& v, double c, double s) { return {c * v.x() - s * v.y(), s * v.x() + c * v.y()}; }

// Velocity of a point rigidly attached to the vehicle at world position p.
Vec2 point_velocity(const EgoState& ego, const Vec2& p_world) {
  const double yaw = ego.pose_in_world.yaw_rad;
  const Vec2 r = p_world - ego.pose_in_world.position();
  return Vec2(ego.speed_mps * std::cos(yaw), ego.speed_mps * std::sin(yaw)) +
         ego.yaw_rate_radps * Vec2(-r.y(), r.x());
}

constexpr double kVouchProbability = 0.9;

}  // namespace

double radar_detection_probability(const RadarSimOptions& o, double range_m, double rcs_dbsm) {
  const double full_m = o.full_detection_range_fraction * o.range_max_m;
  // Range at which the reference target has the same SNR.
  const double equivalent_m = range_m * std::pow(10.0, (o.reference_rcs_dbsm - rcs_dbsm) / 40.0);
  if (equivalent_m <= full_m) return o.detection_probability;
  if (equivalent_m >= o.range_max_m) return 0.0;
  return o.detection_probability * std::log(o.range_max_m / equivalent_m) /
         std::log(o.range_max_m / full_m);
}

double radar_free_evidence_range_m(const RadarSimOptions& o) {
  const double full_m = o.full_detection_range_fraction * o.range_max_m;
  if (o.detection_probability <= kVouchProbability || o.full_detection_range_fraction >= 1.0)
    return full_m;
  // p * ln(max / R) / ln(max / full) = 0.9
  return o.range_max_m *
         std::pow(full_m / o.range_max_m, kVouchProbability / o.detection_probability);
}

Eigen::Matrix3d rotation_of(const MountingPose& m) {
  const Eigen::Matrix3d rz = Eigen::AngleAxisd(m.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d ry = Eigen::AngleAxisd(m.pitch_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d rx = Eigen::AngleAxisd(m.roll_rad, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return rz * ry * rx;
}

// ------------------------------------------------------------------------------------ radar

RadarModel::RadarModel(const RadarSimOptions& options, std::uint64_t seed)
    : options_(options), random_(seed) {
  if (!(options.fov_azimuth_rad > 0.0 && options.fov_azimuth_rad < 2.0 * M_PI))
    throw std::invalid_argument("radar: fov_azimuth must be in (0, 360) deg");
  if (!(options.ray_spacing_rad > 0.0)) throw std::invalid_argument("radar: ray_spacing must be > 0");
  if (!(options.full_detection_range_fraction > 0.0 && options.full_detection_range_fraction <= 1.0))
    throw std::invalid_argument("radar: full_detection_range_fraction must be in (0, 1]");
  if (!std::isfinite(options.reference_rcs_dbsm))
    throw std::invalid_argument("radar: reference_rcs_dbsm must be finite");
  free_evidence_range_m_ = radar_free_evidence_range_m(options);
  const auto n = static_cast<std::size_t>(
      std::min(100000.0, std::max(1.0, std::ceil(options.fov_azimuth_rad / options.ray_spacing_rad))));
  const Eigen::Matrix3d r = rotation_of(options.mounting);
  ray_azimuth_rad_.resize(n);
  ray_dir_vehicle_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double az = -0.5 * options.fov_azimuth_rad +
                      (static_cast<double>(i) + 0.5) * options.fov_azimuth_rad / static_cast<double>(n);
    ray_azimuth_rad_[i] = az;
    const Eigen::Vector3d d = r * Eigen::Vector3d(std::cos(az), std::sin(az), 0.0);
    ray_dir_vehicle_[i] = Vec2(d.x(), d.y()).normalized();
  }
  fan_ends_.reserve(n);
}

void RadarModel::simulate(const SceneGeometry& geometry, const EgoState& ego, StampNs stamp_ns,
                          RadarScan& scan, CoverageMap* coverage) {
  const RadarSimOptions& o = options_;
  scan.stamp_ns = stamp_ns;
  scan.mounting = o.mounting;
  scan.fov_azimuth_rad = o.fov_azimuth_rad;
  scan.fov_elevation_rad = o.fov_elevation_rad;
  scan.range_min_m = o.range_min_m;
  scan.range_max_m = o.range_max_m;
  scan.range_accuracy_m = o.range_sigma_m;
  scan.azimuth_accuracy_rad = o.azimuth_sigma_rad;
  scan.detections.clear();
  const auto max_det = static_cast<std::size_t>(std::max(0, o.max_detections));
  if (scan.detections.capacity() < ray_dir_vehicle_.size() + 64)
    scan.detections.reserve(ray_dir_vehicle_.size() + 64);

  const Pose2& pose = ego.pose_in_world;
  const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
  const Vec2 sensor = pose.transform(Vec2(o.mounting.x_m, o.mounting.y_m));
  const Vec2 v_sensor = point_velocity(ego, sensor);
  fan_ends_.clear();

  // The whole fan is shifted by a random fraction of the ray spacing each scan, so objects
  // narrower than the spacing (posts, delineators) are hit in some scans, as a real radar's
  // point targets are, instead of never or always.
  const double step = o.fov_azimuth_rad / static_cast<double>(ray_dir_vehicle_.size());
  const double jitter = random_.uniform(-0.5, 0.5) * step;
  const double cj = std::cos(jitter), sj = std::sin(jitter);
  for (std::size_t i = 0; i < ray_dir_vehicle_.size(); ++i) {
    const Vec2 dir = rotate(rotate(ray_dir_vehicle_[i], cj, sj), c, s);
    const RayHit hit = geometry.cast(sensor, dir, o.range_max_m, o.min_object_height_m);
    // Seen: up to a detection; without one, no farther than a missed object could hide.
    const double vouched_m = std::min(hit.hit() ? hit.range_m : o.range_max_m, free_evidence_range_m_);
    fan_ends_.push_back(sensor + dir * vouched_m);
    if (!hit.hit() || hit.range_m < o.range_min_m) continue;
    if (!random_.bernoulli(radar_detection_probability(o, hit.range_m, hit.rcs_dbsm))) continue;
    fan_ends_.back() = sensor + dir * hit.range_m;
    const Vec2 v_target = geometry.velocity_of(hit.mover);
    RadarDetection d;
    // A real radar reports only what lies in its field of view and range window, so the noise
    // is clamped to them (a noisy detection outside would make the whole scan invalid).
    d.range_m = std::clamp(random_.normal(hit.range_m, o.range_sigma_m), o.range_min_m,
                           o.range_max_m);
    d.azimuth_rad = std::clamp(random_.normal(ray_azimuth_rad_[i] + jitter, o.azimuth_sigma_rad),
                               -0.5 * o.fov_azimuth_rad, 0.5 * o.fov_azimuth_rad);
    d.elevation_rad = std::clamp(random_.normal(0.0, o.azimuth_sigma_rad),
                                 -0.5 * o.fov_elevation_rad, 0.5 * o.fov_elevation_rad);
    d.range_rate_mps = random_.normal((v_target - v_sensor).dot(dir), o.range_rate_sigma_mps);
    d.rcs_dbsm = random_.normal(hit.rcs_dbsm, o.rcs_sigma_dbsm);
    scan.detections.push_back(d);
  }

  // Clutter: false targets that behave like stationary points (multipath, ground returns).
  const int n_clutter = random_.poisson(o.clutter_per_scan);
  for (int k = 0; k < n_clutter; ++k) {
    RadarDetection d;
    d.range_m = random_.uniform(o.range_min_m, o.range_max_m);
    d.azimuth_rad = random_.uniform(-0.5 * o.fov_azimuth_rad, 0.5 * o.fov_azimuth_rad);
    d.elevation_rad = random_.uniform(-0.5 * o.fov_elevation_rad, 0.5 * o.fov_elevation_rad);
    const Eigen::Vector3d dv =
        rotation_of(o.mounting) * Eigen::Vector3d(std::cos(d.azimuth_rad), std::sin(d.azimuth_rad), 0.0);
    const Vec2 dir = rotate(Vec2(dv.x(), dv.y()).normalized(), c, s);
    d.range_rate_mps = random_.normal(-v_sensor.dot(dir), o.range_rate_sigma_mps);
    d.rcs_dbsm = random_.uniform(-15.0, 0.0);
    scan.detections.push_back(d);
  }
  if (scan.detections.size() > max_det) {
    // A real detection list is capped; the sensor keeps the nearest targets.
    std::nth_element(scan.detections.begin(), scan.detections.begin() + static_cast<std::ptrdiff_t>(max_det),
                     scan.detections.end(),
                     [](const RadarDetection& a, const RadarDetection& b) { return a.range_m < b.range_m; });
    scan.detections.resize(max_det);
  }
  if (coverage != nullptr) coverage->mark_fan(sensor, fan_ends_);
}

// ----------------------------------------------------------------------------------- stereo

StereoModel::StereoModel(const StereoSimOptions& options, std::uint64_t seed)
    : options_(options), random_(seed), rotation_(rotation_of(options.mounting)) {
  if (options.width_px < 8 || options.height_px < 8 || options.width_px > 4096 || options.height_px > 4096)
    throw std::invalid_argument("stereo: image size must be within [8, 4096] px");
  if (!(options.fx_px > 0.0 && options.fy_px > 0.0 && options.baseline_m > 0.0 &&
        options.disparity_scale > 0.0 && options.max_range_m > 0.0))
    throw std::invalid_argument("stereo: fx, fy, baseline, disparity_scale, max_range must be > 0");
  const std::size_t w = options.width_px, h = options.height_px;
  ray_x_.resize(w * h);
  ray_y_.resize(w * h);
  ray_z_.resize(w * h);
  column_bearing_min_rad_.assign(w, kInf);
  column_bearing_max_rad_.assign(w, -kInf);
  const Eigen::Vector3d axis = rotation_.col(0);
  const double cam_yaw = std::atan2(axis.y(), axis.x());
  for (std::size_t v = 0; v < h; ++v) {
    for (std::size_t u = 0; u < w; ++u) {
      // Body frame of the camera: image u grows toward -y, v toward -z.
      const Eigen::Vector3d d_cam(1.0, -(static_cast<double>(u) - options.cx_px) / options.fx_px,
                                  -(static_cast<double>(v) - options.cy_px) / options.fy_px);
      const Eigen::Vector3d d = rotation_ * d_cam;
      const std::size_t k = v * w + u;
      ray_x_[k] = static_cast<float>(d.x());
      ray_y_[k] = static_cast<float>(d.y());
      ray_z_[k] = static_cast<float>(d.z());
      const double bearing = Pose2::wrap_angle(std::atan2(d.y(), d.x()) - cam_yaw);
      column_bearing_min_rad_[u] = std::min(column_bearing_min_rad_[u], bearing);
      column_bearing_max_rad_[u] = std::max(column_bearing_max_rad_[u], bearing);
    }
  }
  fan_ends_.reserve(w + 2);
  band_near_.reserve(w + 2);
  band_far_.reserve(w + 2);
}

void StereoModel::simulate(const SceneGeometry& geometry, const EgoState& ego, StampNs stamp_ns,
                           DisparityImage& image, CoverageMap* coverage) {
  const StereoSimOptions& o = options_;
  const std::size_t w = o.width_px, h = o.height_px;
  image.stamp_ns = stamp_ns;
  image.width = o.width_px;
  image.height = o.height_px;
  image.data.resize(w * h);
  image.disparity_scale = o.disparity_scale;
  image.invalid_value = 0;
  image.fx_px = o.fx_px;
  image.fy_px = o.fy_px;
  image.cx_px = o.cx_px;
  image.cy_px = o.cy_px;
  image.baseline_m = o.baseline_m;
  image.mounting = o.mounting;

  const Pose2& pose = ego.pose_in_world;
  const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
  const Vec2 cam = pose.transform(Vec2(o.mounting.x_m, o.mounting.y_m));
  const double cam_z = o.mounting.z_m;
  const Eigen::Vector3d axis = rotation_.col(0);
  const double psi = pose.yaw_rad + std::atan2(axis.y(), axis.x());
  const Vec2 fwd(std::cos(psi), std::sin(psi));
  // A ray's horizontal reach at depth max_range: the optical-axis component is 1, so the
  // horizontal length of a ray is at most sqrt(1 + tan^2(half fov)) per metre of depth.
  const double half_fov_tan = std::max(std::abs(o.cx_px), std::abs(static_cast<double>(w) - o.cx_px)) / o.fx_px;
  const double reach_m = o.max_range_m * std::sqrt(1.0 + half_fov_tan * half_fov_tan) + 1.0;

  // Broad phase: objects in reach and not entirely behind the camera, with their bearing span.
  candidates_.clear();
  const auto bearing_of = [&](const Vec2& p) {
    return std::atan2(fwd.x() * p.y() - fwd.y() * p.x(), fwd.dot(p));
  };
  const auto& segs = geometry.segments();
  if (candidates_.capacity() < segs.size() + geometry.circles().size())
    candidates_.reserve(segs.size() + geometry.circles().size());
  for (std::size_t i = 0; i < segs.size(); ++i) {
    const Vec2 pa = segs[i].a_m - cam, pb = segs[i].b_m - cam;
    if (fwd.dot(pa) < 0.0 && fwd.dot(pb) < 0.0) continue;
    // Distance from the camera to the segment.
    const Vec2 e = pb - pa;
    const double l2 = e.squaredNorm();
    const double f = l2 > 0.0 ? std::clamp(-pa.dot(e) / l2, 0.0, 1.0) : 0.0;
    if ((pa + f * e).norm() > reach_m) continue;
    const double ba = bearing_of(pa);
    const double sweep = Pose2::wrap_angle(bearing_of(pb) - ba);
    double lo = std::min(ba, ba + sweep), hi = std::max(ba, ba + sweep);
    if (lo < -M_PI || hi > M_PI) {  // spans the back: keep it for every column
      lo = -M_PI;
      hi = M_PI;
    }
    candidates_.push_back({lo, hi, static_cast<int>(i)});
  }
  const auto& circles = geometry.circles();
  for (std::size_t i = 0; i < circles.size(); ++i) {
    const Vec2 pc = circles[i].center_m - cam;
    const double d = pc.norm();
    if (d - circles[i].radius_m > reach_m) continue;
    if (fwd.dot(pc) < -circles[i].radius_m) continue;
    double lo = -M_PI, hi = M_PI;
    if (d > circles[i].radius_m) {
      const double b = bearing_of(pc), half = std::asin(circles[i].radius_m / d);
      lo = b - half;
      hi = b + half;
    }
    candidates_.push_back({lo, hi, -1 - static_cast<int>(i)});
  }
  if (column_candidates_.capacity() < candidates_.size()) column_candidates_.reserve(candidates_.capacity());

  const double fb = o.fx_px * o.baseline_m;
  const double max_raw = 65535.0;
  for (std::size_t u = 0; u < w; ++u) {
    column_candidates_.clear();
    const double cmin = column_bearing_min_rad_[u] - 1e-6, cmax = column_bearing_max_rad_[u] + 1e-6;
    for (const Candidate& cand : candidates_)
      if (cand.bearing_max_rad >= cmin && cand.bearing_min_rad <= cmax) column_candidates_.push_back(cand);
    for (std::size_t v = 0; v < h; ++v) {
      const std::size_t k = v * w + u;
      const Vec2 dv(ray_x_[k], ray_y_[k]);
      const Vec2 dir = rotate(dv, c, s);
      const double dz = ray_z_[k];
      double t_best = dz < 0.0 ? -cam_z / dz : kInf;  // the ground plane
      for (const Candidate& cand : column_candidates_) {
        double t = kInf, top = 0.0;
        if (cand.index >= 0) {
          const WallSegment& sg = segs[static_cast<std::size_t>(cand.index)];
          t = intersect_segment(cam, dir, sg.a_m, sg.b_m);
          top = sg.height_m;
        } else {
          const WallCircle& ci = circles[static_cast<std::size_t>(-1 - cand.index)];
          t = intersect_circle(cam, dir, ci.center_m, ci.radius_m);
          top = ci.height_m;
        }
        if (t < t_best) {
          const double z = cam_z + t * dz;
          if (z >= 0.0 && z <= top) {
            t_best = t;
          } else if (cand.index < 0 && z > top && dz < 0.0) {
            // A cylinder is solid (an island, a bollard): a ray that comes in over its rim
            // meets its top where it has come down to the top's height, unless it leaves the
            // footprint first; it never reaches the ground inside.
            const WallCircle& ci = circles[static_cast<std::size_t>(-1 - cand.index)];
            const double t_top = (top - cam_z) / dz;
            if (t_top < t_best && t_top <= exit_circle(cam, dir, ci.center_m, ci.radius_m))
              t_best = t_top;
          }
        }
      }
      std::uint16_t raw = 0;
      if (t_best <= o.max_range_m && t_best > 0.0 && !random_.bernoulli(o.invalid_probability)) {
        const double disparity_px = random_.normal(fb / t_best, o.disparity_sigma_px);
        const double q = std::round(disparity_px / o.disparity_scale);
        if (q >= 1.0 && q <= max_raw) raw = static_cast<std::uint16_t>(q);
      }
      image.data[k] = raw;
    }
  }

  if (coverage != nullptr) {
    // What the camera saw, along the image's bearings within max_range_m: the ground up to the
    // first object. A taller one than the camera ends the ray. Behind a lower one (a guardrail,
    // a planted island) the ground is hidden from the object's far side out to where a ray over
    // its top comes down to the ground, exit * h_cam / (h_cam - h), and seen again beyond, up
    // to the next object. Counting the ground behind a low object as seen, as this did before,
    // claimed the far half of the roundabout's ring behind its 1 m island from a camera at 1.3 m
    // (docs/scenarios.md).
    fan_ends_.clear();
    band_near_.clear();
    band_far_.clear();
    const Vec2 none(kInf, kInf);
    const std::size_t n_rays = std::min<std::size_t>(w, 64);
    const double b0 = column_bearing_max_rad_[0], b1 = column_bearing_min_rad_[w - 1];
    for (std::size_t i = 0; i <= n_rays; ++i) {
      const double b = b0 + (b1 - b0) * static_cast<double>(i) / static_cast<double>(n_rays);
      const Vec2 dir(std::cos(psi + b), std::sin(psi + b));
      const RayHit hit = geometry.cast(cam, dir, o.max_range_m, 0.0);
      fan_ends_.push_back(cam + dir * (hit.hit() ? hit.range_m : o.max_range_m));
      Vec2 near = none, far = none;
      if (hit.hit() && hit.height_m < cam_z) {
        const double shadow_end_m = hit.exit_range_m * cam_z / (cam_z - hit.height_m);
        if (shadow_end_m < o.max_range_m) {
          const Vec2 from = cam + dir * shadow_end_m;
          const RayHit next = geometry.cast(from, dir, o.max_range_m - shadow_end_m, 0.0);
          near = from;
          far = from + dir * (next.hit() ? next.range_m : o.max_range_m - shadow_end_m);
        }
      }
      band_near_.push_back(near);
      band_far_.push_back(far);
    }
    coverage->mark_fan(cam, fan_ends_);
    coverage->mark_band(band_near_, band_far_);
  }
}

// ------------------------------------------------------------------------------- ego-motion

EgoMotionModel::EgoMotionModel(const EgoMotionSimOptions& options, std::uint64_t seed)
    : options_(options), random_(seed) {}

void EgoMotionModel::simulate(const EgoState& ego, StampNs stamp_ns, EgoMotion& out) {
  out.stamp_ns = stamp_ns;
  out.speed_mps = std::max(
      0.0, random_.normal(ego.speed_mps * (1.0 + options_.speed_scale_error), options_.speed_sigma_mps));
  const double drift_radps = options_.yaw_drift_rad_per_m * ego.speed_mps;
  out.yaw_rate_radps = random_.normal(ego.yaw_rate_radps + options_.yaw_rate_bias_radps + drift_radps,
                                      options_.yaw_rate_sigma_radps);
  out.has_acceleration = options_.has_acceleration;
  out.acceleration_mps2 =
      options_.has_acceleration ? random_.normal(ego.acceleration_mps2, options_.acceleration_sigma_mps2) : 0.0;
}


// ------------------------------------------------------------------------------- global pose

GlobalPoseModel::GlobalPoseModel(const GlobalPoseSimOptions& options, std::uint64_t seed)
    : options_(options), random_(seed) {
  if (!(options.bias_correlation_time_s > 0.0))
    throw std::invalid_argument("global_pose: bias_correlation_time_s must be > 0");
  // The bias starts in its stationary distribution, so the first fix is as wrong as any later.
  bias_ = Vec3(random_.normal(0.0, options.bias_sigma_xy_m), random_.normal(0.0, options.bias_sigma_xy_m),
               random_.normal(0.0, options.bias_sigma_yaw_rad));
}

void GlobalPoseModel::simulate(const EgoState& ego, StampNs stamp_ns, GlobalPose& out) {
  const GlobalPoseSimOptions& o = options_;
  if (has_last_) {
    // Exact discretisation of the Gauss-Markov process over the elapsed time.
    const double dt_s = std::max(0.0, static_cast<double>(stamp_ns - last_stamp_ns_) * 1e-9);
    const double a = std::exp(-dt_s / o.bias_correlation_time_s);
    const double q = std::sqrt(std::max(0.0, 1.0 - a * a));
    bias_.x() = a * bias_.x() + q * random_.normal(0.0, o.bias_sigma_xy_m);
    bias_.y() = a * bias_.y() + q * random_.normal(0.0, o.bias_sigma_xy_m);
    bias_.z() = a * bias_.z() + q * random_.normal(0.0, o.bias_sigma_yaw_rad);
  }
  has_last_ = true;
  last_stamp_ns_ = stamp_ns;
  const Pose2& p = ego.pose_in_world;
  out.stamp_ns = stamp_ns;
  out.pose_in_shared.x_m = p.x_m + bias_.x() + random_.normal(0.0, o.sigma_xy_m);
  out.pose_in_shared.y_m = p.y_m + bias_.y() + random_.normal(0.0, o.sigma_xy_m);
  out.pose_in_shared.yaw_rad = Pose2::wrap_angle(p.yaw_rad + bias_.z() + random_.normal(0.0, o.sigma_yaw_rad));
  out.var_x_m2 = o.sigma_xy_m * o.sigma_xy_m + o.bias_sigma_xy_m * o.bias_sigma_xy_m;
  out.var_y_m2 = out.var_x_m2;
  out.cov_xy_m2 = 0.0;
  out.var_yaw_rad2 = o.sigma_yaw_rad * o.sigma_yaw_rad + o.bias_sigma_yaw_rad * o.bias_sigma_yaw_rad;
}

}  // namespace pfs::sim
