#include "pfsd/formats/carmen.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string_view>

#include "pfsd/formats/text_lines.hpp"

namespace pfsd::carmen {
namespace {

/// The largest FLASER a line may announce (both logs here have 360 beams).
constexpr long kMaxBeams = 10000;

std::vector<std::string_view> tokens(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < s.size() && s[i] != ' ' && s[i] != '\t') ++i;
    if (i > start) out.push_back(s.substr(start, i - start));
  }
  return out;
}

/// A malformed line: the reason, thrown as InputError or counted by the caller.
struct Malformed {
  std::string reason;
};

double number(std::string_view s, const char* what) {
  double v = 0.0;
  const char* end = s.data() + s.size();
  const auto [p, ec] = std::from_chars(s.data(), end, v);
  if (ec != std::errc() || p != end || !std::isfinite(v))
    throw Malformed{std::string(what) + ": not a finite number: '" + std::string(s) + "'"};
  return v;
}

pfs::StampNs stamp(std::string_view s) {
  const double t = number(s, "ipc_timestamp");
  try {
    return stamp_ns_from_seconds(t);
  } catch (const std::out_of_range&) {
    throw Malformed{"ipc_timestamp out of range: '" + std::string(s) + "'"};
  }
}

OdomLine parse_odom(const std::vector<std::string_view>& t) {
  // ODOM x y theta tv rv accel ipc_timestamp [ipc_hostname logger_timestamp]
  if (t.size() < 8) throw Malformed{"ODOM needs 7 numbers, has " + std::to_string(t.size() - 1)};
  OdomLine o;
  o.pose = {number(t[1], "x"), number(t[2], "y"), number(t[3], "theta")};
  o.tv_mps = number(t[4], "tv");
  o.rv_radps = number(t[5], "rv");
  o.accel_mps2 = number(t[6], "accel");
  o.stamp_ns = stamp(t[7]);
  return o;
}

LaserLine parse_flaser(const std::vector<std::string_view>& t) {
  // FLASER n r_1..r_n x y theta odom_x odom_y odom_theta ipc_timestamp [host logger_timestamp]
  if (t.size() < 2) throw Malformed{"FLASER without a beam count"};
  long n = 0;
  const auto [p, ec] = std::from_chars(t[1].data(), t[1].data() + t[1].size(), n);
  if (ec != std::errc() || p != t[1].data() + t[1].size() || n < 1 || n > kMaxBeams)
    throw Malformed{"FLASER beam count '" + std::string(t[1]) + "' is not in 1.." +
                    std::to_string(kMaxBeams)};
  const auto beams = static_cast<std::size_t>(n);
  if (t.size() < 2 + beams + 7)
    throw Malformed{"FLASER with " + std::to_string(n) + " beams needs " +
                    std::to_string(beams + 8) + " fields, has " + std::to_string(t.size() - 1)};
  LaserLine l;
  l.ranges_m.resize(beams);
  for (std::size_t i = 0; i < beams; ++i) {
    const double r = number(t[2 + i], "range");
    if (r < 0.0) throw Malformed{"negative range " + std::string(t[2 + i])};
    l.ranges_m[i] = static_cast<float>(r);
  }
  const std::size_t k = 2 + beams;
  l.laser_pose = {number(t[k], "x"), number(t[k + 1], "y"), number(t[k + 2], "theta")};
  l.odom_pose = {number(t[k + 3], "odom_x"), number(t[k + 4], "odom_y"),
                 number(t[k + 5], "odom_theta")};
  l.stamp_ns = stamp(t[k + 6]);
  return l;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

pfs::Pose2 planar(const pfs::MountingPose& m) { return {m.x_m, m.y_m, m.yaw_rad}; }

struct TimedPose {
  pfs::StampNs stamp_ns = 0;
  pfs::Pose2 pose;
};

/// Ego-motion along a pose sequence: per interval the rates of its CTRV arc, held constant over
/// ceil(dt * rate) samples, the last one at the interval's end. A pose whose stamp is not after
/// the previous one is skipped.
std::vector<pfs::EgoMotion> ego_from_poses(const std::vector<TimedPose>& poses, double rate_hz) {
  std::vector<pfs::EgoMotion> out;
  if (poses.empty()) return out;
  std::size_t prev = 0;
  pfs::EgoMotion first;
  first.stamp_ns = poses.front().stamp_ns;
  out.push_back(first);  // rates filled from the first interval below
  bool first_rates = true;
  for (std::size_t k = 1; k < poses.size(); ++k) {
    const pfs::StampNs t0 = poses[prev].stamp_ns, t1 = poses[k].stamp_ns;
    if (t1 <= t0) continue;
    const double dt = pfs::seconds_between(t0, t1);
    const pfs::EgoRates r = rates_between(poses[prev].pose, poses[k].pose, dt);
    if (first_rates) {
      out.front().speed_mps = r.speed_mps;
      out.front().yaw_rate_radps = r.yaw_rate_radps;
      first_rates = false;
    }
    auto m = static_cast<pfs::StampNs>(rate_hz > 0.0 ? std::ceil(dt * rate_hz - 1e-9) : 1.0);
    m = std::clamp<pfs::StampNs>(m, 1, t1 - t0);
    for (pfs::StampNs j = 1; j <= m; ++j) {
      pfs::EgoMotion e;
      e.stamp_ns = j == m ? t1 : t0 + (t1 - t0) * j / m;
      e.speed_mps = r.speed_mps;
      e.yaw_rate_radps = r.yaw_rate_radps;
      out.push_back(e);
    }
    prev = k;
  }
  return out;
}

}  // namespace

bool Log::timed() const {
  // The scans decide: the corrected campus log has 0 on every FLASER line but garbage on some
  // ODOM lines (81.91, 3.7e-86, ...).
  for (const LaserLine& l : scans)
    if (l.stamp_ns != 0) return true;
  if (!scans.empty()) return false;
  for (const OdomLine& o : odom)
    if (o.stamp_ns != 0) return true;
  return false;
}

Log read_log(const std::string& path, bool skip_malformed) {
  Log log;
  log.path = path;
  TextLineReader in(path);
  std::string line;
  while (in.next(line)) {
    ++log.lines;
    const std::vector<std::string_view> t = tokens(line);
    if (t.empty()) continue;
    try {
      if (t[0] == "ODOM") {
        OdomLine o = parse_odom(t);
        o.line = in.line_number();
        log.odom.push_back(o);
      } else if (t[0] == "FLASER") {
        LaserLine l = parse_flaser(t);
        l.line = in.line_number();
        log.scans.push_back(std::move(l));
      } else {
        if (t[0] == "PARAM" && t.size() >= 3 && t[1] == "robot_front_laser_max") {
          const double v = number(t[2], "robot_front_laser_max");
          if (v <= 0.0) throw Malformed{"robot_front_laser_max must be > 0"};
          log.param_front_laser_max_m = v;
        }
        ++log.other_lines;
      }
    } catch (const Malformed& m) {
      if (!skip_malformed) throw InputError(path, in.line_number(), m.reason);
      ++log.malformed_lines;
    }
  }
  return log;
}

pfs::EgoRates rates_between(const pfs::Pose2& from, const pfs::Pose2& to, double dt_s) {
  // On an arc turning by phi the chord has length 2 R sin(phi / 2) = s * sinc(phi / 2) and
  // points along the heading at the arc's middle.
  const double phi = pfs::Pose2::wrap_angle(to.yaw_rad - from.yaw_rad);
  const double half = 0.5 * phi;
  const double sinc = std::abs(half) < 1e-6 ? 1.0 : std::sin(half) / half;
  const double dx = to.x_m - from.x_m, dy = to.y_m - from.y_m;
  const double forward = dx * std::cos(from.yaw_rad + half) + dy * std::sin(from.yaw_rad + half);
  const double chord = std::hypot(dx, dy) * (forward < 0.0 ? -1.0 : 1.0);
  return {chord / sinc / dt_s, phi / dt_s};
}

LaserMountingEstimate estimate_laser_mounting(const Log& log) {
  LaserMountingEstimate e;
  std::vector<double> x, y, yaw;
  for (const LaserLine& l : log.scans) {
    const pfs::Pose2 d = l.odom_pose.between(l.laser_pose);
    x.push_back(d.x_m);
    y.push_back(d.y_m);
    yaw.push_back(d.yaw_rad);
  }
  e.mounting.x_m = median(x);
  e.mounting.y_m = median(y);
  e.mounting.yaw_rad = median(yaw);
  for (std::size_t i = 0; i < x.size(); ++i) {
    e.max_deviation_m =
        std::max(e.max_deviation_m, std::hypot(x[i] - e.mounting.x_m, y[i] - e.mounting.y_m));
    e.max_deviation_rad = std::max(e.max_deviation_rad,
                                   std::abs(pfs::Pose2::wrap_angle(yaw[i] - e.mounting.yaw_rad)));
  }
  return e;
}

Summary convert(const Log& log, const Options& o, InputSink& sink) {
  if (!(o.scan_rate_hz > 0.0 && o.scan_rate_hz <= 1000.0))
    throw std::invalid_argument("carmen: scan_rate_hz must be in (0, 1000]");
  if (!(o.ego_rate_hz >= 0.0 && o.ego_rate_hz <= 1000.0))
    throw std::invalid_argument("carmen: ego_rate_hz must be in [0, 1000]");
  if (o.no_return_m && !(*o.no_return_m > 0.0 && std::isfinite(*o.no_return_m)))
    throw std::invalid_argument("carmen: no_return_m must be > 0");
  if (o.laser_mounting && !pfs::is_finite(*o.laser_mounting))
    throw std::invalid_argument("carmen: laser mounting is not finite");

  Summary s;
  s.lines = log.lines;
  s.odom_lines = log.odom.size();
  s.laser_lines = log.scans.size();
  s.other_lines = log.other_lines;
  s.malformed_lines = log.malformed_lines;
  s.timed = log.timed();
  s.laser = estimate_laser_mounting(log);
  const pfs::MountingPose mounting = o.laser_mounting.value_or(s.laser.mounting);
  const pfs::Pose2 laser_in_robot_inv = planar(mounting).inverse();
  s.no_return_m = o.no_return_m.value_or(log.param_front_laser_max_m.value_or(80.0));

  // Scan stamps: logged, or k / scan_rate for a log without time.
  const auto scan_period_ns = static_cast<pfs::StampNs>(std::llround(1e9 / o.scan_rate_hz));
  std::vector<pfs::StampNs> scan_stamp(log.scans.size());
  for (std::size_t k = 0; k < log.scans.size(); ++k)
    scan_stamp[k] = s.timed ? log.scans[k].stamp_ns : static_cast<pfs::StampNs>(k) * scan_period_ns;
  for (std::size_t k = 0; k < log.scans.size(); ++k)
    s.scan_poses.emplace_back(scan_stamp[k], log.scans[k].laser_pose.compose(laser_in_robot_inv));

  std::vector<pfs::EgoMotion> ego;
  if (!s.timed) {
    // The scans' (corrected) poses are the trajectory; ODOM lines carry raw odometry only.
    std::vector<TimedPose> poses;
    for (const auto& [t, p] : s.scan_poses) poses.push_back({t, p});
    ego = ego_from_poses(poses, o.ego_rate_hz);
    if (!poses.empty()) s.start_pose = poses.front().pose;
  } else if (o.ego_source == EgoSource::kPoses) {
    std::vector<TimedPose> poses;
    for (const OdomLine& l : log.odom) poses.push_back({l.stamp_ns, l.pose});
    ego = ego_from_poses(poses, o.ego_rate_hz);
    if (!poses.empty()) s.start_pose = poses.front().pose;
  } else {
    for (const OdomLine& l : log.odom) {
      if (!ego.empty() && l.stamp_ns <= ego.back().stamp_ns) continue;
      pfs::EgoMotion e;
      e.stamp_ns = l.stamp_ns;
      e.speed_mps = l.tv_mps;
      e.yaw_rate_radps = l.rv_radps;
      ego.push_back(e);
    }
    if (!log.odom.empty()) s.start_pose = log.odom.front().pose;
  }
  for (std::size_t i = 1; i < ego.size(); ++i)
    s.distance_m +=
        std::abs(ego[i].speed_mps) * pfs::seconds_between(ego[i - 1].stamp_ns, ego[i].stamp_ns);

  // Scans in stamp order (a log writes them in the order they arrived).
  std::vector<std::size_t> order(log.scans.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return scan_stamp[a] < scan_stamp[b]; });

  pfs::LaserScan scan;
  scan.mounting = mounting;
  scan.angle_min_rad = -0.5 * M_PI;
  scan.range_min_m = 0.0;
  scan.range_max_m = s.no_return_m;
  const float inf = std::numeric_limits<float>::infinity();
  std::size_t e = 0, k = 0;
  while (e < ego.size() || k < order.size()) {
    if (k >= order.size() || (e < ego.size() && ego[e].stamp_ns <= scan_stamp[order[k]])) {
      sink.ego_motion(ego[e].stamp_ns, ego[e]);
      ++e;
      continue;
    }
    const LaserLine& l = log.scans[order[k]];
    scan.stamp_ns = scan_stamp[order[k]];
    const std::size_t n = l.ranges_m.size();
    scan.angle_increment_rad = n > 1 ? M_PI / static_cast<double>(n - 1) : 0.0;
    scan.ranges_m.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      scan.ranges_m[i] = l.ranges_m[i] >= s.no_return_m ? inf : l.ranges_m[i];
    sink.laser(scan.stamp_ns, scan);
    ++k;
  }
  s.scans = order.size();
  s.ego_samples = ego.size();
  pfs::StampNs first = std::numeric_limits<pfs::StampNs>::max();
  pfs::StampNs last = std::numeric_limits<pfs::StampNs>::min();
  if (!ego.empty()) {
    first = ego.front().stamp_ns;
    last = ego.back().stamp_ns;
  }
  if (!order.empty()) {
    first = std::min(first, scan_stamp[order.front()]);
    last = std::max(last, scan_stamp[order.back()]);
  }
  if (ego.empty() && order.empty()) first = last = 0;
  s.duration_s = pfs::seconds_between(first, last);
  return s;
}

Summary convert(const std::string& path, const Options& options, InputSink& sink) {
  return convert(read_log(path, options.skip_malformed), options, sink);
}

}  // namespace pfsd::carmen
