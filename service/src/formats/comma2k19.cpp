#include "pfsd/formats/comma2k19.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <stdexcept>
#include <string_view>

#include "pfsd/formats/text_lines.hpp"

namespace pfsd::comma2k19 {
namespace {

/// One CSV file with a header row; the named columns of every row as numbers.
struct CsvColumns {
  std::vector<std::vector<double>> rows;  ///< rows[i][k] = value of columns[k]
  std::vector<std::size_t> line;          ///< file line of rows[i]
};

double parse_number(std::string_view s, const std::string& path, std::size_t line,
                    const std::string& column) {
  double v = 0.0;
  const char* end = s.data() + s.size();
  // from_chars reads "nan", "inf" and "-0" as the data set writes them.
  const auto [p, ec] = std::from_chars(s.data(), end, v);
  if (ec != std::errc() || p != end)
    throw InputError(path, line, "column " + column + ": not a number: '" + std::string(s) + "'");
  return v;
}

std::vector<std::string_view> split(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = s.find(',', start);
    out.push_back(s.substr(start, comma == std::string_view::npos ? comma : comma - start));
    if (comma == std::string_view::npos) return out;
    start = comma + 1;
  }
}

/// Reads the named columns; the first named column is a time that must not go backwards.
CsvColumns read_csv(const std::string& path, const std::vector<std::string>& names) {
  TextLineReader in(path);
  std::string line;
  if (!in.next(line)) throw InputError(path, 1, "empty file (no header row)");
  const std::vector<std::string_view> header = split(line);
  std::vector<std::size_t> index;
  for (const std::string& n : names) {
    const auto it = std::find(header.begin(), header.end(), n);
    if (it == header.end()) throw InputError(path, 1, "no column '" + n + "' in the header");
    index.push_back(static_cast<std::size_t>(it - header.begin()));
  }
  CsvColumns out;
  while (in.next(line)) {
    if (line.empty()) continue;
    const std::vector<std::string_view> f = split(line);
    if (f.size() != header.size())
      throw InputError(
          path, in.line_number(),
          std::to_string(f.size()) + " fields, the header has " + std::to_string(header.size()));
    std::vector<double> row(names.size());
    for (std::size_t k = 0; k < names.size(); ++k)
      row[k] = parse_number(f[index[k]], path, in.line_number(), names[k]);
    if (!std::isfinite(row[0])) throw InputError(path, in.line_number(), "time is not finite");
    if (!out.rows.empty() && row[0] < out.rows.back()[0])
      throw InputError(path, in.line_number(), "time goes backwards");
    out.rows.push_back(std::move(row));
    out.line.push_back(in.line_number());
  }
  return out;
}

pfs::StampNs stamp_of(double t_s, const std::string& path, std::size_t line) {
  try {
    return stamp_ns_from_seconds(t_s);
  } catch (const std::out_of_range& e) {
    throw InputError(path, line, e.what());
  }
}

// WGS84.
constexpr double kWgs84A = 6378137.0;
constexpr double kWgs84F = 1.0 / 298.257223563;

}  // namespace

ImuMounting estimate_imu_mounting(std::span<const Vec3Sample> accel) {
  if (accel.empty()) throw std::invalid_argument("no accelerometer samples");
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Vec3Sample& s : accel) sum += s.value;
  ImuMounting m;
  m.mean_specific_force_mps2 = sum / static_cast<double>(accel.size());
  const double g = m.mean_specific_force_mps2.norm();
  if (!(g > 5.0 && g < 15.0))
    throw std::invalid_argument("mean specific force " + std::to_string(g) +
                                " m/s^2 is not ~1 g: not an accelerometer in m/s^2");
  Eigen::Index axis = 0;
  m.mean_specific_force_mps2.cwiseAbs().maxCoeff(&axis);
  m.vertical_axis = static_cast<int>(axis);
  m.up_sign = m.mean_specific_force_mps2[axis] >= 0.0 ? 1.0 : -1.0;
  m.tilt_rad = std::acos(std::min(1.0, std::abs(m.mean_specific_force_mps2[axis]) / g));
  return m;
}

GlobalTrajectory::GlobalTrajectory(std::vector<GlobalPoseSample> samples)
    : samples_(std::move(samples)) {
  if (samples_.empty()) throw std::invalid_argument("global trajectory without samples");
  for (std::size_t i = 1; i < samples_.size(); ++i)
    if (samples_[i].stamp_ns < samples_[i - 1].stamp_ns)
      throw std::invalid_argument("global trajectory stamps go backwards");
  origin_ecef_m_ = samples_.front().ecef_m;
  // Geodetic latitude of the origin by Bowring's method (sub-millimetre near the surface).
  const double x = origin_ecef_m_.x(), y = origin_ecef_m_.y(), z = origin_ecef_m_.z();
  const double e2 = kWgs84F * (2.0 - kWgs84F);
  const double b = kWgs84A * (1.0 - kWgs84F);
  const double ep2 = (kWgs84A * kWgs84A - b * b) / (b * b);
  const double p = std::hypot(x, y);
  const double th = std::atan2(z * kWgs84A, p * b);
  lon_rad_ = std::atan2(y, x);
  lat_rad_ = std::atan2(z + ep2 * b * std::pow(std::sin(th), 3),
                        p - e2 * kWgs84A * std::pow(std::cos(th), 3));
  const double sl = std::sin(lat_rad_), cl = std::cos(lat_rad_);
  const double so = std::sin(lon_rad_), co = std::cos(lon_rad_);
  ecef_to_enu_ << -so, co, 0.0, -sl * co, -sl * so, cl, cl * co, cl * so, sl;
  enu_.reserve(samples_.size());
  for (const GlobalPoseSample& s : samples_) {
    EnuPose e;
    e.stamp_ns = s.stamp_ns;
    e.position_m = to_enu(s.ecef_m);
    e.velocity_mps = ecef_to_enu_ * s.ecef_velocity_mps;
    const Eigen::Vector3d x_axis = ecef_to_enu_ * (s.device_to_ecef * Eigen::Vector3d::UnitX());
    e.heading_rad = std::atan2(x_axis.y(), x_axis.x());
    e.course_rad = std::atan2(e.velocity_mps.y(), e.velocity_mps.x());
    enu_.push_back(e);
  }
  double sin_sum = 0.0, cos_sum = 0.0;
  for (const EnuPose& e : enu_) {
    if (e.velocity_mps.head<2>().norm() < 3.0) continue;  // the course is noise when slow
    sin_sum += std::sin(e.heading_rad - e.course_rad);
    cos_sum += std::cos(e.heading_rad - e.course_rad);
  }
  if (sin_sum != 0.0 || cos_sum != 0.0) device_yaw_in_car_rad_ = std::atan2(sin_sum, cos_sum);
}

Eigen::Vector3d GlobalTrajectory::to_enu(const Eigen::Vector3d& ecef_m) const {
  return ecef_to_enu_ * (ecef_m - origin_ecef_m_);
}

std::optional<pfs::Pose2> GlobalTrajectory::pose_at(pfs::StampNs stamp_ns) const {
  if (stamp_ns < enu_.front().stamp_ns || stamp_ns > enu_.back().stamp_ns) return std::nullopt;
  const auto it = std::lower_bound(enu_.begin(), enu_.end(), stamp_ns,
                                   [](const EnuPose& e, pfs::StampNs t) { return e.stamp_ns < t; });
  if (it->stamp_ns == stamp_ns || it == enu_.begin())
    return pfs::Pose2{it->position_m.x(), it->position_m.y(),
                      pfs::Pose2::wrap_angle(it->heading_rad - device_yaw_in_car_rad_)};
  const EnuPose& a = *(it - 1);
  const EnuPose& b = *it;
  const double u =
      static_cast<double>(stamp_ns - a.stamp_ns) / static_cast<double>(b.stamp_ns - a.stamp_ns);
  const Eigen::Vector3d p = a.position_m + u * (b.position_m - a.position_m);
  const double dyaw = pfs::Pose2::wrap_angle(b.heading_rad - a.heading_rad);
  return pfs::Pose2{p.x(), p.y(),
                    pfs::Pose2::wrap_angle(a.heading_rad + u * dyaw - device_yaw_in_car_rad_)};
}

double GlobalTrajectory::distance_m() const {
  double d = 0.0;
  for (std::size_t i = 1; i < enu_.size(); ++i)
    d += (enu_[i].position_m - enu_[i - 1].position_m).head<2>().norm();
  return d;
}

std::vector<Vec3Sample> read_vec3_csv(const std::string& path) {
  // The axis columns are named by unit (x_mps2, x_radps): take the three after the time.
  TextLineReader in(path);
  std::string header;
  if (!in.next(header)) throw InputError(path, 1, "empty file (no header row)");
  const std::vector<std::string_view> h = split(header);
  if (h.size() != 4 || h[0] != "t_s" || h[1].substr(0, 2) != "x_" || h[2].substr(0, 2) != "y_" ||
      h[3].substr(0, 2) != "z_")
    throw InputError(path, 1, "expected the header t_s,x_*,y_*,z_*");
  const CsvColumns c =
      read_csv(path, {"t_s", std::string(h[1]), std::string(h[2]), std::string(h[3])});
  std::vector<Vec3Sample> out;
  out.reserve(c.rows.size());
  for (std::size_t i = 0; i < c.rows.size(); ++i) {
    const std::vector<double>& r = c.rows[i];
    Vec3Sample s;
    s.stamp_ns = stamp_of(r[0], path, c.line[i]);
    s.value = {r[1], r[2], r[3]};
    if (!s.value.allFinite()) throw InputError(path, c.line[i], "value is not finite");
    out.push_back(s);
  }
  return out;
}

GlobalTrajectory read_global_pose(const std::string& path) {
  const CsvColumns c = read_csv(path, {"t_s", "ecef_x_m", "ecef_y_m", "ecef_z_m", "q_w", "q_x",
                                       "q_y", "q_z", "ecef_vx_mps", "ecef_vy_mps", "ecef_vz_mps"});
  if (c.rows.empty()) throw InputError(path, 2, "no rows");
  std::vector<GlobalPoseSample> out;
  out.reserve(c.rows.size());
  for (std::size_t i = 0; i < c.rows.size(); ++i) {
    const std::vector<double>& r = c.rows[i];
    for (const double v : r)
      if (!std::isfinite(v)) throw InputError(path, c.line[i], "value is not finite");
    GlobalPoseSample s;
    s.stamp_ns = stamp_of(r[0], path, c.line[i]);
    s.ecef_m = {r[1], r[2], r[3]};
    Eigen::Quaterniond q(r[4], r[5], r[6], r[7]);
    const double n = q.norm();
    if (std::abs(n - 1.0) > 0.01)
      throw InputError(path, c.line[i], "quaternion norm " + std::to_string(n) + " is not 1");
    s.device_to_ecef = q.normalized();
    s.ecef_velocity_mps = {r[8], r[9], r[10]};
    const double radius = s.ecef_m.norm();
    if (radius < 6.3e6 || radius > 6.5e6)
      throw InputError(path, c.line[i], "position is not near the earth's surface");
    out.push_back(s);
  }
  return GlobalTrajectory(std::move(out));
}

bool is_valid_track(double forward_m, double left_m, double relative_speed_mps) {
  return std::isfinite(forward_m) && std::isfinite(left_m) && std::isfinite(relative_speed_mps) &&
         forward_m > 0.0 && forward_m < 255.0;
}

Summary convert(const std::string& dir, const Options& o, InputSink& sink) {
  if (!(o.radar_fov_azimuth_rad > 0.0 && o.radar_fov_azimuth_rad <= 2.0 * M_PI) ||
      !(o.radar_range_max_m > o.radar_range_min_m) || !(o.radar_range_min_m >= 0.0) ||
      !(o.radar_cycle_gap_s > 0.0) || !(o.imu_max_gap_s > 0.0) || !pfs::is_finite(o.radar_mounting))
    throw std::invalid_argument("comma2k19 options: bad radar FOV, range limits or gaps");
  const std::filesystem::path d(dir);
  if (!std::filesystem::is_directory(d))
    throw InputError(dir, 0, "not a directory (expected a comma2k19 segment of CSV files)");
  Summary sum;

  // Ego-motion: CAN speed with the gyro's yaw rate at its stamp.
  const std::string accel_path = (d / "imu_accelerometer.csv").string();
  const std::string gyro_path = (d / "imu_gyro.csv").string();
  const std::string speed_path = (d / "can_speed.csv").string();
  const std::string radar_path = (d / "can_radar.csv").string();
  if (o.imu_mounting) {
    sum.imu = *o.imu_mounting;
    if (sum.imu.vertical_axis < 0 || sum.imu.vertical_axis > 2)
      throw std::invalid_argument("comma2k19 options: imu_mounting.vertical_axis not 0, 1 or 2");
  } else {
    const std::vector<Vec3Sample> accel = read_vec3_csv(accel_path);
    try {
      sum.imu = estimate_imu_mounting(accel);
    } catch (const std::invalid_argument& e) {
      throw InputError(accel_path, 0, e.what());
    }
  }
  const std::vector<Vec3Sample> gyro = read_vec3_csv(gyro_path);
  const CsvColumns speed = read_csv(speed_path, {"t_s", "speed_mps"});
  sum.speed_rows = speed.rows.size();
  std::vector<pfs::EgoMotion> ego;
  ego.reserve(speed.rows.size());
  const auto max_gap_ns = static_cast<pfs::StampNs>(o.imu_max_gap_s * 1e9);
  std::size_t g = 0;
  for (std::size_t i = 0; i < speed.rows.size(); ++i) {
    pfs::EgoMotion m;
    m.stamp_ns = stamp_of(speed.rows[i][0], speed_path, speed.line[i]);
    m.speed_mps = speed.rows[i][1];
    if (!std::isfinite(m.speed_mps))
      throw InputError(speed_path, speed.line[i], "speed is not finite");
    while (g + 1 < gyro.size() && gyro[g + 1].stamp_ns <= m.stamp_ns) ++g;
    if (gyro.empty() || g + 1 >= gyro.size() || gyro[g].stamp_ns > m.stamp_ns ||
        gyro[g + 1].stamp_ns - gyro[g].stamp_ns > max_gap_ns) {
      ++sum.ego_without_imu;
      continue;
    }
    const Vec3Sample& a = gyro[g];
    const Vec3Sample& b = gyro[g + 1];
    const double u = b.stamp_ns == a.stamp_ns ? 0.0
                                              : static_cast<double>(m.stamp_ns - a.stamp_ns) /
                                                    static_cast<double>(b.stamp_ns - a.stamp_ns);
    m.yaw_rate_radps = sum.imu.yaw_rate_radps(a.value + u * (b.value - a.value));
    ego.push_back(m);
  }
  for (std::size_t i = 1; i < ego.size(); ++i) {
    if (ego[i].stamp_ns == ego[i - 1].stamp_ns)  // the ego-motion buffer would refuse it
      throw InputError(speed_path, 0, "two speed samples with the same time");
  }

  // Radar: one scan per cycle of track messages.
  const CsvColumns radar =
      read_csv(radar_path, {"t_s", "forward_m", "left_m", "relative_speed_mps", "track_address"});
  sum.radar_rows = radar.rows.size();
  struct TimedScan {
    pfs::StampNs log_time_ns = 0;
    pfs::RadarScan scan;
  };
  std::vector<TimedScan> scans;
  const auto gap_ns = static_cast<pfs::StampNs>(o.radar_cycle_gap_s * 1e9);
  std::vector<double> addresses;
  pfs::StampNs last_row_ns = 0;
  const double half_fov = 0.5 * o.radar_fov_azimuth_rad;
  for (std::size_t i = 0; i < radar.rows.size(); ++i) {
    const std::vector<double>& r = radar.rows[i];
    const pfs::StampNs t = stamp_of(r[0], radar_path, radar.line[i]);
    const double address = r[4];
    const bool new_cycle =
        scans.empty() || t - last_row_ns > gap_ns ||
        std::find(addresses.begin(), addresses.end(), address) != addresses.end();
    if (new_cycle) {
      TimedScan s;
      s.scan.stamp_ns = t;
      s.scan.mounting = o.radar_mounting;
      s.scan.fov_azimuth_rad = o.radar_fov_azimuth_rad;
      s.scan.fov_elevation_rad = o.radar_fov_elevation_rad;
      s.scan.range_min_m = o.radar_range_min_m;
      s.scan.range_max_m = o.radar_range_max_m;
      s.scan.range_accuracy_m = o.radar_range_accuracy_m;
      s.scan.azimuth_accuracy_rad = o.radar_azimuth_accuracy_rad;
      scans.push_back(std::move(s));
      addresses.clear();
    }
    addresses.push_back(address);
    last_row_ns = t;
    TimedScan& s = scans.back();
    s.log_time_ns = t;  // the cycle is complete with its last message
    if (!is_valid_track(r[1], r[2], r[3])) {
      ++sum.tracks_invalid;
      continue;
    }
    pfs::RadarDetection det;
    det.range_m = std::hypot(r[1], r[2]);
    det.azimuth_rad = std::atan2(r[2], r[1]);
    // The track's speed is along the radar's x axis; a track's lateral speed is not reported
    // (taken as 0), so its line-of-sight component is the x speed times cos(azimuth).
    det.range_rate_mps = r[3] * r[1] / det.range_m;
    if (det.range_m < o.radar_range_min_m || det.range_m > o.radar_range_max_m ||
        std::abs(det.azimuth_rad) > half_fov) {
      ++sum.tracks_outside_limits;
      continue;
    }
    s.scan.detections.push_back(det);
    ++sum.radar_tracks;
  }
  sum.radar_scans = scans.size();

  // Both streams merged by log time (ego-motion first on a tie: a scan needs its pose).
  std::size_t e = 0, s = 0;
  while (e < ego.size() || s < scans.size()) {
    if (s >= scans.size() || (e < ego.size() && ego[e].stamp_ns <= scans[s].log_time_ns)) {
      sink.ego_motion(ego[e].stamp_ns, ego[e]);
      ++e;
    } else {
      sink.radar(scans[s].log_time_ns, scans[s].scan);
      ++s;
    }
  }
  sum.ego_samples = ego.size();
  if (!ego.empty() || !scans.empty()) {
    const pfs::StampNs big = std::numeric_limits<pfs::StampNs>::max();
    sum.first_stamp_ns = std::min(ego.empty() ? big : ego.front().stamp_ns,
                                  scans.empty() ? big : scans.front().scan.stamp_ns);
    sum.last_stamp_ns = std::max(ego.empty() ? 0 : ego.back().stamp_ns,
                                 scans.empty() ? 0 : scans.back().log_time_ns);
  }
  return sum;
}

}  // namespace pfsd::comma2k19
