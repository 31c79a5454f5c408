#include "pfsd/dds/conversions.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "pfsd/dds/msg_bounds.hpp"

namespace pfsd {
namespace {

constexpr std::int64_t kNsPerS = 1'000'000'000;

Rejection reject(RejectReason r, std::string detail) { return Rejection{r, std::move(detail)}; }

bool finite_all(std::initializer_list<double> values) {
  for (double v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

CheckResult check_frame_id(const std::string& frame_id) {
  if (frame_id.size() > bounds::kFrameIdChars) {
    return reject(RejectReason::kBoundExceeded,
                  "frame_id of " + std::to_string(frame_id.size()) + " characters (max " +
                      std::to_string(bounds::kFrameIdChars) + ")");
  }
  return std::nullopt;
}

CheckResult check_count(const char* what, std::size_t n, std::size_t bound) {
  if (n > bound) {
    return reject(RejectReason::kBoundExceeded, std::string(what) + ": " + std::to_string(n) +
                                                    " elements exceed the bound of " +
                                                    std::to_string(bound));
  }
  return std::nullopt;
}

void fill_header(std_msgs::msg::Header& h, pfs::StampNs stamp_ns, std::string_view frame_id) {
  h.stamp(to_msg_time(stamp_ns));
  h.frame_id(std::string(frame_id));
}

CheckResult read_header(const std_msgs::msg::Header& h, pfs::StampNs& stamp_ns) {
  if (auto r = check_frame_id(h.frame_id())) return r;
  return from_msg_time(h.stamp(), stamp_ns);
}

}  // namespace

std::string_view reason_name(RejectReason r) {
  switch (r) {
    case RejectReason::kBoundExceeded: return "bound_exceeded";
    case RejectReason::kNonFinite: return "non_finite";
    case RejectReason::kBadStamp: return "bad_stamp";
    case RejectReason::kBadPose: return "bad_pose";
    case RejectReason::kSizeMismatch: return "size_mismatch";
    case RejectReason::kOutOfRange: return "out_of_range";
    case RejectReason::kDecodeFailed: return "decode_failed";
    case RejectReason::kMalformed: return "malformed";
    case RejectReason::kOwnVehicleId: return "own_vehicle_id";
    case RejectReason::kCount: break;
  }
  return "unknown";
}

builtin_interfaces::msg::Time to_msg_time(pfs::StampNs stamp_ns) {
  builtin_interfaces::msg::Time t;
  std::int64_t sec = stamp_ns / kNsPerS;
  std::int64_t nsec = stamp_ns % kNsPerS;
  if (nsec < 0) {
    nsec += kNsPerS;
    sec -= 1;
  }
  t.sec(static_cast<std::int32_t>(sec));
  t.nanosec(static_cast<std::uint32_t>(nsec));
  return t;
}

CheckResult from_msg_time(const builtin_interfaces::msg::Time& t, pfs::StampNs& stamp_ns) {
  if (t.sec() < 0) return reject(RejectReason::kBadStamp, "negative stamp");
  if (t.nanosec() >= kNsPerS) {
    return reject(RejectReason::kBadStamp,
                  "nanosec " + std::to_string(t.nanosec()) + " is not below 1e9");
  }
  stamp_ns = static_cast<std::int64_t>(t.sec()) * kNsPerS + t.nanosec();
  return std::nullopt;
}

void to_msg_pose(const pfs::MountingPose& p, geometry_msgs::msg::Pose& out) {
  out.position().x(p.x_m);
  out.position().y(p.y_m);
  out.position().z(p.z_m);
  // R = Rz(yaw) Ry(pitch) Rx(roll) as a quaternion.
  const double cr = std::cos(p.roll_rad / 2), sr = std::sin(p.roll_rad / 2);
  const double cp = std::cos(p.pitch_rad / 2), sp = std::sin(p.pitch_rad / 2);
  const double cy = std::cos(p.yaw_rad / 2), sy = std::sin(p.yaw_rad / 2);
  out.orientation().w(cr * cp * cy + sr * sp * sy);
  out.orientation().x(sr * cp * cy - cr * sp * sy);
  out.orientation().y(cr * sp * cy + sr * cp * sy);
  out.orientation().z(cr * cp * sy - sr * sp * cy);
}

CheckResult from_msg_pose(const geometry_msgs::msg::Pose& p, pfs::MountingPose& out) {
  const auto& q = p.orientation();
  if (!finite_all({p.position().x(), p.position().y(), p.position().z(), q.x(), q.y(), q.z(),
                   q.w()})) {
    return reject(RejectReason::kNonFinite, "non-finite pose");
  }
  const double norm = std::sqrt(q.x() * q.x() + q.y() * q.y() + q.z() * q.z() + q.w() * q.w());
  if (std::abs(norm - 1.0) > 1e-3) {
    return reject(RejectReason::kBadPose, "quaternion norm " + std::to_string(norm) + " is not 1");
  }
  const double w = q.w() / norm, x = q.x() / norm, y = q.y() / norm, z = q.z() / norm;
  out.x_m = p.position().x();
  out.y_m = p.position().y();
  out.z_m = p.position().z();
  out.roll_rad = std::atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
  out.pitch_rad = std::asin(std::clamp(2 * (w * y - z * x), -1.0, 1.0));
  out.yaw_rad = std::atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
  return std::nullopt;
}

// --- radar -----------------------------------------------------------------------------------

void to_msg(const pfs::RadarScan& in, std::string_view frame_id, pfs_msgs::msg::RadarScan& out) {
  if (in.detections.size() > bounds::kRadarDetections) {
    throw std::invalid_argument("radar scan has " + std::to_string(in.detections.size()) +
                                " detections, the bound is " +
                                std::to_string(bounds::kRadarDetections));
  }
  fill_header(out.header(), in.stamp_ns, frame_id);
  to_msg_pose(in.mounting, out.mounting_pose());
  out.fov_azimuth_rad(static_cast<float>(in.fov_azimuth_rad));
  out.fov_elevation_rad(static_cast<float>(in.fov_elevation_rad));
  out.range_min_m(static_cast<float>(in.range_min_m));
  out.range_max_m(static_cast<float>(in.range_max_m));
  out.range_accuracy_m(static_cast<float>(in.range_accuracy_m));
  out.azimuth_accuracy_rad(static_cast<float>(in.azimuth_accuracy_rad));
  auto& dets = out.detections();
  dets.resize(in.detections.size());
  for (std::size_t i = 0; i < in.detections.size(); ++i) {
    const auto& d = in.detections[i];
    dets[i].range_m(static_cast<float>(d.range_m));
    dets[i].azimuth_rad(static_cast<float>(d.azimuth_rad));
    dets[i].elevation_rad(static_cast<float>(d.elevation_rad));
    dets[i].range_rate_mps(static_cast<float>(d.range_rate_mps));
    dets[i].rcs_dbsm(static_cast<float>(d.rcs_dbsm));
  }
}

CheckResult from_msg(const pfs_msgs::msg::RadarScan& in, pfs::RadarScan& out) {
  if (auto r = check_count("detections", in.detections().size(), bounds::kRadarDetections)) {
    return r;
  }
  if (auto r = read_header(in.header(), out.stamp_ns)) return r;
  if (auto r = from_msg_pose(in.mounting_pose(), out.mounting)) return r;
  if (!finite_all({in.fov_azimuth_rad(), in.fov_elevation_rad(), in.range_min_m(),
                   in.range_max_m(), in.range_accuracy_m(), in.azimuth_accuracy_rad()})) {
    return reject(RejectReason::kNonFinite, "non-finite scan parameter");
  }
  out.fov_azimuth_rad = in.fov_azimuth_rad();
  out.fov_elevation_rad = in.fov_elevation_rad();
  out.range_min_m = in.range_min_m();
  out.range_max_m = in.range_max_m();
  out.range_accuracy_m = in.range_accuracy_m();
  out.azimuth_accuracy_rad = in.azimuth_accuracy_rad();
  out.detections.resize(in.detections().size());
  for (std::size_t i = 0; i < in.detections().size(); ++i) {
    const auto& d = in.detections()[i];
    if (!finite_all({d.range_m(), d.azimuth_rad(), d.elevation_rad(), d.range_rate_mps(),
                     d.rcs_dbsm()})) {
      return reject(RejectReason::kNonFinite, "detection " + std::to_string(i) + " is not finite");
    }
    out.detections[i] = {d.range_m(), d.azimuth_rad(), d.elevation_rad(), d.range_rate_mps(),
                         d.rcs_dbsm()};
  }
  return std::nullopt;
}

// --- disparity -------------------------------------------------------------------------------

void to_msg(const pfs::DisparityImage& in, std::string_view frame_id,
            pfs_msgs::msg::DisparityImage& out) {
  if (in.data.size() > bounds::kDisparityPixels) {
    throw std::invalid_argument("disparity image of " + std::to_string(in.data.size()) +
                                " pixels exceeds the bound of " +
                                std::to_string(bounds::kDisparityPixels));
  }
  fill_header(out.header(), in.stamp_ns, frame_id);
  out.width(in.width);
  out.height(in.height);
  out.disparity_scale(static_cast<float>(in.disparity_scale));
  out.invalid_value(in.invalid_value);
  out.fx(static_cast<float>(in.fx_px));
  out.fy(static_cast<float>(in.fy_px));
  out.cx(static_cast<float>(in.cx_px));
  out.cy(static_cast<float>(in.cy_px));
  out.baseline_m(static_cast<float>(in.baseline_m));
  to_msg_pose(in.mounting, out.mounting_pose());
  out.data().assign(in.data.begin(), in.data.end());
}

CheckResult from_msg(const pfs_msgs::msg::DisparityImage& in, pfs::DisparityImage& out) {
  if (auto r = check_count("data", in.data().size(), bounds::kDisparityPixels)) return r;
  if (static_cast<std::uint64_t>(in.width()) * in.height() != in.data().size()) {
    return reject(RejectReason::kSizeMismatch,
                  "data has " + std::to_string(in.data().size()) + " pixels, width x height = " +
                      std::to_string(in.width()) + " x " + std::to_string(in.height()));
  }
  if (auto r = read_header(in.header(), out.stamp_ns)) return r;
  if (auto r = from_msg_pose(in.mounting_pose(), out.mounting)) return r;
  if (!finite_all({in.disparity_scale(), in.fx(), in.fy(), in.cx(), in.cy(), in.baseline_m()})) {
    return reject(RejectReason::kNonFinite, "non-finite camera parameter");
  }
  if (in.baseline_m() <= 0.0f || in.fx() <= 0.0f || in.fy() <= 0.0f ||
      in.disparity_scale() <= 0.0f) {
    return reject(RejectReason::kOutOfRange,
                  "baseline, focal lengths and disparity scale must be positive");
  }
  out.width = in.width();
  out.height = in.height();
  out.disparity_scale = in.disparity_scale();
  out.invalid_value = in.invalid_value();
  out.fx_px = in.fx();
  out.fy_px = in.fy();
  out.cx_px = in.cx();
  out.cy_px = in.cy();
  out.baseline_m = in.baseline_m();
  out.data.assign(in.data().begin(), in.data().end());
  return std::nullopt;
}

// --- ego-motion ------------------------------------------------------------------------------

void to_msg(const pfs::EgoMotion& in, std::string_view frame_id, pfs_msgs::msg::EgoMotion& out) {
  fill_header(out.header(), in.stamp_ns, frame_id);
  out.speed_mps(in.speed_mps);
  out.yaw_rate_radps(in.yaw_rate_radps);
  out.has_acceleration(in.has_acceleration);
  out.acceleration_mps2(in.has_acceleration ? in.acceleration_mps2 : 0.0);
}

CheckResult from_msg(const pfs_msgs::msg::EgoMotion& in, pfs::EgoMotion& out) {
  if (auto r = read_header(in.header(), out.stamp_ns)) return r;
  if (!finite_all({in.speed_mps(), in.yaw_rate_radps()}) ||
      (in.has_acceleration() && !std::isfinite(in.acceleration_mps2()))) {
    return reject(RejectReason::kNonFinite, "non-finite ego-motion");
  }
  out.speed_mps = in.speed_mps();
  out.yaw_rate_radps = in.yaw_rate_radps();
  out.has_acceleration = in.has_acceleration();
  out.acceleration_mps2 = in.has_acceleration() ? in.acceleration_mps2() : 0.0;
  return std::nullopt;
}

// --- global pose -----------------------------------------------------------------------------

void to_msg(const pfs::GlobalPose& in, std::string_view frame_id,
            geometry_msgs::msg::PoseWithCovarianceStamped& out) {
  fill_header(out.header(), in.stamp_ns, frame_id);
  pfs::MountingPose p;
  p.x_m = in.pose_in_shared.x_m;
  p.y_m = in.pose_in_shared.y_m;
  p.yaw_rad = in.pose_in_shared.yaw_rad;
  to_msg_pose(p, out.pose().pose());
  std::array<double, 36> c{};
  c[2 * 6 + 2] = c[3 * 6 + 3] = c[4 * 6 + 4] = -1.0;
  c[0] = in.var_x_m2;
  c[1] = c[6] = in.cov_xy_m2;
  c[7] = in.var_y_m2;
  c[35] = in.var_yaw_rad2;
  out.pose().covariance(c);
}

CheckResult from_msg(const geometry_msgs::msg::PoseWithCovarianceStamped& in,
                     pfs::GlobalPose& out) {
  if (auto r = read_header(in.header(), out.stamp_ns)) return r;
  pfs::MountingPose p;
  if (auto r = from_msg_pose(in.pose().pose(), p)) return r;
  const auto& c = in.pose().covariance();
  const double vx = c[0], vy = c[7], cxy = c[1], vyaw = c[35];
  if (!finite_all({vx, vy, cxy, c[6], vyaw})) {
    return reject(RejectReason::kNonFinite, "non-finite global pose covariance");
  }
  if (vx < 0.0 || vy < 0.0 || vyaw < 0.0) {
    return reject(RejectReason::kOutOfRange, "negative variance in the global pose covariance");
  }
  if (cxy * cxy > vx * vy * (1.0 + 1e-9) || std::abs(cxy - c[6]) > 1e-9 * (1.0 + std::abs(cxy))) {
    return reject(RejectReason::kOutOfRange,
                  "global pose covariance (x, y) block is not symmetric positive semi-definite");
  }
  out.pose_in_shared = {p.x_m, p.y_m, p.yaw_rad};
  out.var_x_m2 = vx;
  out.cov_xy_m2 = cxy;
  out.var_y_m2 = vy;
  out.var_yaw_rad2 = vyaw;
  return std::nullopt;
}

// --- laser -----------------------------------------------------------------------------------

void to_msg(const pfs::LaserScan& in, std::string_view frame_id, sensor_msgs::msg::LaserScan& out) {
  if (in.ranges_m.size() > bounds::kLaserBeams) {
    throw std::invalid_argument("laser scan has " + std::to_string(in.ranges_m.size()) +
                                " beams, the limit is " + std::to_string(bounds::kLaserBeams));
  }
  fill_header(out.header(), in.stamp_ns, frame_id);
  const std::size_t n = in.ranges_m.size();
  out.angle_min(static_cast<float>(in.angle_min_rad));
  out.angle_max(static_cast<float>(
      in.angle_min_rad + (n > 0 ? static_cast<double>(n - 1) : 0.0) * in.angle_increment_rad));
  out.angle_increment(static_cast<float>(in.angle_increment_rad));
  out.time_increment(static_cast<float>(in.time_increment_s));
  out.scan_time(static_cast<float>(in.scan_time_s));
  out.range_min(static_cast<float>(in.range_min_m));
  out.range_max(static_cast<float>(in.range_max_m));
  out.ranges().assign(in.ranges_m.begin(), in.ranges_m.end());
  out.intensities().clear();
}

CheckResult from_msg(const sensor_msgs::msg::LaserScan& in, pfs::LaserScan& out,
                     std::size_t max_beams) {
  max_beams = std::min(max_beams, bounds::kLaserBeams);
  if (auto r = check_count("ranges", in.ranges().size(), max_beams)) return r;
  if (auto r = check_count("intensities", in.intensities().size(), max_beams)) return r;
  if (auto r = read_header(in.header(), out.stamp_ns)) return r;
  if (!finite_all({in.angle_min(), in.angle_max(), in.angle_increment(), in.time_increment(),
                   in.scan_time(), in.range_min(), in.range_max()})) {
    return reject(RejectReason::kNonFinite, "non-finite scan parameter");
  }
  out.angle_min_rad = in.angle_min();
  out.angle_increment_rad = in.angle_increment();
  out.time_increment_s = in.time_increment();
  out.scan_time_s = in.scan_time();
  out.range_min_m = in.range_min();
  out.range_max_m = in.range_max();
  out.ranges_m.assign(in.ranges().begin(), in.ranges().end());
  return std::nullopt;
}

// --- PFS map ---------------------------------------------------------------------------------

void to_msg(const pfs::PfsMap& in, const pfs::PfsMapParameters& params, bool inputs_stale,
            std::string_view world_frame_id, pfs_msgs::msg::PfsMap& out) {
  if (in.control_points.size() > bounds::kControlPoints ||
      in.attributes.size() != in.control_points.size() ||
      in.primitives.size() > bounds::kPrimitives || in.degree < 1 || in.degree > 255) {
    throw std::invalid_argument("PFS map exceeds the message bounds: " +
                                std::to_string(in.control_points.size()) + " control points, " +
                                std::to_string(in.attributes.size()) + " attributes, " +
                                std::to_string(in.primitives.size()) + " primitives");
  }
  fill_header(out.header(), in.stamp_ns, world_frame_id);
  out.map_pose_in_world().x(in.map_pose_in_world.x_m);
  out.map_pose_in_world().y(in.map_pose_in_world.y_m);
  out.map_pose_in_world().theta(in.map_pose_in_world.yaw_rad);
  out.degree(static_cast<std::uint8_t>(in.degree));
  out.closed(true);
  out.uniform(true);
  auto& cps = out.control_points();
  cps.resize(in.control_points.size());
  for (std::size_t i = 0; i < cps.size(); ++i) {
    cps[i].x(in.control_points[i].x());
    cps[i].y(in.control_points[i].y());
  }
  auto& attrs = out.attributes();
  attrs.resize(in.attributes.size());
  for (std::size_t i = 0; i < attrs.size(); ++i) {
    attrs[i] = static_cast<std::uint8_t>(in.attributes[i]);
  }
  auto& prims = out.primitives();
  prims.resize(in.primitives.size());
  for (std::size_t i = 0; i < prims.size(); ++i) {
    const auto& p = in.primitives[i];
    prims[i].kind(static_cast<std::uint8_t>(p.kind));
    prims[i].center().x(p.center_m.x());
    prims[i].center().y(p.center_m.y());
    prims[i].radius_m(p.radius_m);
    prims[i].length_m(p.length_m);
    prims[i].width_m(p.width_m);
    prims[i].yaw_rad(p.yaw_rad);
  }
  out.attribution_ray_length_m(static_cast<float>(params.attribution_ray_length_m));
  out.grid_resolution_m(static_cast<float>(params.grid_resolution_m));
  out.vehicle_radius_m(static_cast<float>(params.vehicle_radius_m));
  out.free_threshold(static_cast<float>(params.free_threshold));
  out.inputs_stale(inputs_stale);
}

void to_msg(const pfs::PlacedMap& in, const pfs::PfsMapParameters& params,
            std::string_view world_frame_id, pfs_msgs::msg::ReceivedPfsMap& out) {
  to_msg(in.map, params, false, world_frame_id, out.pfs_map());
  out.vehicle_id(in.vehicle_id);
  out.age_s(static_cast<float>(in.age_s));
  out.placement_sigma_m(static_cast<float>(in.sigma_position_m));
  out.placement_sigma_yaw_rad(static_cast<float>(in.sigma_yaw_rad));
}

CheckResult from_msg(const pfs_msgs::msg::ReceivedPfsMap& in, pfs::PlacedMap& out) {
  if (auto r = from_msg(in.pfs_map(), out.map)) return r;
  if (!finite_all({in.age_s(), in.placement_sigma_m(), in.placement_sigma_yaw_rad()}))
    return reject(RejectReason::kNonFinite, "non-finite received map age or sigma");
  out.vehicle_id = in.vehicle_id();
  out.stamp_ns = out.map.stamp_ns;
  out.age_s = in.age_s();
  out.sigma_position_m = in.placement_sigma_m();
  out.sigma_yaw_rad = in.placement_sigma_yaw_rad();
  out.placed_ns = 0;
  return std::nullopt;
}

CheckResult from_msg(const pfs_msgs::msg::PfsMap& in, pfs::PfsMap& out,
                     pfs::PfsMapParameters* params) {
  if (auto r = check_count("control_points", in.control_points().size(), bounds::kControlPoints))
    return r;
  if (auto r = check_count("attributes", in.attributes().size(), bounds::kControlPoints)) return r;
  if (auto r = check_count("primitives", in.primitives().size(), bounds::kPrimitives)) return r;
  if (in.attributes().size() != in.control_points().size()) {
    return reject(RejectReason::kSizeMismatch, "attributes and control points differ in count");
  }
  if (in.degree() < 1 || (!in.control_points().empty() && in.degree() >= in.control_points().size())) {
    return reject(RejectReason::kOutOfRange, "degree " + std::to_string(in.degree()) +
                                                 " does not fit the control points");
  }
  if (auto r = read_header(in.header(), out.stamp_ns)) return r;
  const auto& mp = in.map_pose_in_world();
  if (!finite_all({mp.x(), mp.y(), mp.theta()})) {
    return reject(RejectReason::kNonFinite, "non-finite map pose");
  }
  out.map_pose_in_world = {mp.x(), mp.y(), mp.theta()};
  out.degree = in.degree();
  out.control_points.resize(in.control_points().size());
  for (std::size_t i = 0; i < out.control_points.size(); ++i) {
    const auto& c = in.control_points()[i];
    if (!finite_all({c.x(), c.y()})) {
      return reject(RejectReason::kNonFinite, "non-finite control point");
    }
    out.control_points[i] = pfs::Vec2(c.x(), c.y());
  }
  out.attributes.resize(in.attributes().size());
  for (std::size_t i = 0; i < out.attributes.size(); ++i) {
    if (in.attributes()[i] > 1) {
      return reject(RejectReason::kOutOfRange, "attribute value " +
                                                   std::to_string(in.attributes()[i]));
    }
    out.attributes[i] = static_cast<pfs::BoundaryAttribute>(in.attributes()[i]);
  }
  out.primitives.resize(in.primitives().size());
  for (std::size_t i = 0; i < out.primitives.size(); ++i) {
    const auto& p = in.primitives()[i];
    if (p.kind() > 1) return reject(RejectReason::kOutOfRange, "primitive kind");
    if (!finite_all({p.center().x(), p.center().y(), p.radius_m(), p.length_m(), p.width_m(),
                     p.yaw_rad()})) {
      return reject(RejectReason::kNonFinite, "non-finite primitive");
    }
    auto& q = out.primitives[i];
    q.kind = static_cast<pfs::Primitive::Kind>(p.kind());
    q.center_m = pfs::Vec2(p.center().x(), p.center().y());
    q.radius_m = p.radius_m();
    q.length_m = p.length_m();
    q.width_m = p.width_m();
    q.yaw_rad = p.yaw_rad();
  }
  if (params != nullptr) {
    params->attribution_ray_length_m = in.attribution_ray_length_m();
    params->grid_resolution_m = in.grid_resolution_m();
    params->vehicle_radius_m = in.vehicle_radius_m();
    params->free_threshold = in.free_threshold();
  }
  return std::nullopt;
}

// --- V2V envelope ----------------------------------------------------------------------------

void to_msg(std::uint32_t vehicle_id, std::span<const std::uint8_t> payload,
            pfs_msgs::msg::PfsMapV2V& out) {
  if (payload.size() > bounds::kV2vPayloadBytes) {
    throw std::invalid_argument("V2V payload of " + std::to_string(payload.size()) +
                                " bytes exceeds the bound of " +
                                std::to_string(bounds::kV2vPayloadBytes));
  }
  out.vehicle_id(vehicle_id);
  out.payload().assign(payload.begin(), payload.end());
}

void to_msg(const V2vEnvelope& in, pfs_msgs::msg::PfsMapV2V& out) {
  to_msg(in.vehicle_id, in.payload, out);
}

CheckResult from_msg(const pfs_msgs::msg::PfsMapV2V& in, V2vEnvelope& out) {
  if (auto r = check_count("payload", in.payload().size(), bounds::kV2vPayloadBytes)) return r;
  out.vehicle_id = in.vehicle_id();
  out.payload.assign(in.payload().begin(), in.payload().end());
  return std::nullopt;
}

// Empties a map but keeps its vectors' capacity (decode_msg runs per received sample).
static void clear_keeping_capacity(pfs::PfsMap& map) {
  map.stamp_ns = 0;
  map.map_pose_in_world = pfs::Pose2{};
  map.control_points.clear();
  map.attributes.clear();
  map.primitives.clear();
}

CheckResult decode_msg(const pfs_msgs::msg::PfsMapV2V& in, pfs::PfsMap& map,
                       pfs::V2vHeader& header) {
  if (auto r = check_count("payload", in.payload().size(), bounds::kV2vPayloadBytes)) {
    clear_keeping_capacity(map);
    header = pfs::V2vHeader{};
    return r;
  }
  const pfs::V2vDecodeResult d = pfs::decode_v2v(in.payload(), map, header);
  if (!d.ok()) {
    return reject(RejectReason::kDecodeFailed,
                  std::string(pfs::to_string(d.error)) + ": " + std::string(d.message));
  }
  if (header.vehicle_id != in.vehicle_id()) {
    clear_keeping_capacity(map);
    return reject(RejectReason::kOutOfRange,
                  "key vehicle_id " + std::to_string(in.vehicle_id()) +
                      " differs from the payload's " + std::to_string(header.vehicle_id));
  }
  return std::nullopt;
}

// --- debug grid ------------------------------------------------------------------------------

void to_msg(const OccupancyGridData& in, std::string_view frame_id,
            nav_msgs::msg::OccupancyGrid& out) {
  if (static_cast<std::uint64_t>(in.width) * in.height != in.data.size() ||
      in.data.size() > bounds::kGridCells) {
    throw std::invalid_argument("occupancy grid data does not match width x height");
  }
  fill_header(out.header(), in.stamp_ns, frame_id);
  out.info().map_load_time(to_msg_time(in.stamp_ns));
  out.info().resolution(static_cast<float>(in.resolution_m));
  out.info().width(in.width);
  out.info().height(in.height);
  to_msg_pose(pfs::MountingPose{in.origin.x_m, in.origin.y_m, 0.0, 0.0, 0.0, in.origin.yaw_rad},
              out.info().origin());
  out.data().assign(in.data.begin(), in.data.end());
}

CheckResult from_msg(const nav_msgs::msg::OccupancyGrid& in, OccupancyGridData& out) {
  if (auto r = check_count("data", in.data().size(), bounds::kGridCells)) return r;
  const auto& info = in.info();
  if (static_cast<std::uint64_t>(info.width()) * info.height() != in.data().size()) {
    return reject(RejectReason::kSizeMismatch, "grid data does not match width x height");
  }
  if (!std::isfinite(info.resolution()) || info.resolution() <= 0.0f) {
    return reject(RejectReason::kOutOfRange, "grid resolution must be positive");
  }
  if (auto r = read_header(in.header(), out.stamp_ns)) return r;
  pfs::MountingPose origin;
  if (auto r = from_msg_pose(info.origin(), origin)) return r;
  out.width = info.width();
  out.height = info.height();
  out.resolution_m = info.resolution();
  out.origin = {origin.x_m, origin.y_m, origin.yaw_rad};
  out.data.assign(in.data().begin(), in.data().end());
  return std::nullopt;
}

}  // namespace pfsd
