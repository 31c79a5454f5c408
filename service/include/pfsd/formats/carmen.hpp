// CARMEN robot logs (.clf, .log; plain, .gz or .bz2): FLASER laser scans and ODOM odometry
// converted to pfsd's inputs. docs/recording.md describes the mapping and its assumptions.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "pfs/mapping/ego_motion.hpp"
#include "pfs/sensor_data.hpp"
#include "pfs/types.hpp"
#include "pfsd/formats/input_sink.hpp"

namespace pfsd::carmen {

/// Where the ego-motion of a timed log comes from.
enum class EgoSource {
  /// Speed and yaw rate from consecutive ODOM poses (the exact inverse of a CTRV arc), so that
  /// integrating them reproduces the robot's own odometry.
  kPoses,
  /// ODOM's tv and rv fields as logged (fr079's rv is ~560 times too small: docs/recording.md).
  kFields,
};

struct Options {
  /// Logs without time (every stamp 0, e.g. the corrected Freiburg campus log) get scan k at
  /// k / scan_rate_hz. 0.5 Hz: that log keeps one scan per ~1 m of path, so the robot drives
  /// at ~0.5 m/s, under its robot_max_t_vel of 0.7 m/s (docs/recording.md).
  double scan_rate_hz = 0.5;
  /// Ego-motion samples per second between two poses (piecewise constant rates, the last
  /// sample at the pose's stamp); 0 = one sample per pose.
  double ego_rate_hz = 50.0;
  EgoSource ego_source = EgoSource::kPoses;
  /// A range at or above this is no return (+inf in the LaserScan); none = the log's PARAM
  /// robot_front_laser_max, else 80 m. Both logs here write 81.91 m for no return.
  std::optional<double> no_return_m;
  /// The laser's pose on the robot; none = estimated from the FLASER lines (laser pose against
  /// the odometry pose logged with it).
  std::optional<pfs::MountingPose> laser_mounting;
  /// true: a malformed ODOM or FLASER line is skipped and counted; false: it is an InputError
  /// naming the line.
  bool skip_malformed = false;
};

/// One ODOM line.
struct OdomLine {
  std::size_t line = 0;
  pfs::StampNs stamp_ns = 0;
  pfs::Pose2 pose;
  double tv_mps = 0.0, rv_radps = 0.0, accel_mps2 = 0.0;
};

/// One FLASER line.
struct LaserLine {
  std::size_t line = 0;
  pfs::StampNs stamp_ns = 0;
  std::vector<float> ranges_m;
  pfs::Pose2 laser_pose;  ///< x y theta: the laser's pose (corrected, in a corrected log)
  pfs::Pose2 odom_pose;   ///< odom_x odom_y odom_theta: the robot's pose logged with it
};

/// A whole log in memory (fr079: ~10 MB).
struct Log {
  std::string path;
  std::vector<OdomLine> odom;
  std::vector<LaserLine> scans;
  std::optional<double> param_front_laser_max_m;  ///< PARAM robot_front_laser_max
  std::size_t lines = 0;
  std::size_t other_lines = 0;      ///< PARAM, SYNC, NEFF, comments...: not converted
  std::size_t malformed_lines = 0;  ///< skipped (Options::skip_malformed)
  /// Any FLASER stamp not 0 (any ODOM stamp, for a log without scans).
  bool timed() const;
};

/// Reads a log. Throws InputError naming the file and line.
Log read_log(const std::string& path, bool skip_malformed = false);

/// Speed and yaw rate that carry `from` to `to` on one CTRV arc in dt_s (exact for a pure arc;
/// a sideways step is not representable and is lost).
pfs::EgoRates rates_between(const pfs::Pose2& from, const pfs::Pose2& to, double dt_s);

/// The laser's pose on the robot: the median over the scans of laser_pose relative to
/// odom_pose, and the largest deviation from it (metres, radians).
struct LaserMountingEstimate {
  pfs::MountingPose mounting;
  double max_deviation_m = 0.0;
  double max_deviation_rad = 0.0;
};
LaserMountingEstimate estimate_laser_mounting(const Log& log);

struct Summary {
  std::size_t lines = 0, odom_lines = 0, laser_lines = 0, other_lines = 0, malformed_lines = 0;
  std::size_t scans = 0, ego_samples = 0;
  bool timed = true;
  double duration_s = 0.0;
  double distance_m = 0.0;  ///< path length of the ego-motion (|speed| dt)
  LaserMountingEstimate laser;
  double no_return_m = 0.0;
  /// The robot pose logged with each scan (robot = laser pose less the mounting): corrected
  /// poses in a corrected log, odometry otherwise. For metrics.
  std::vector<std::pair<pfs::StampNs, pfs::Pose2>> scan_poses;
  pfs::Pose2 start_pose;  ///< the robot's pose at the first ego-motion sample
};

/// Converts `log` into `sink`, ego-motion and scans in stamp order (= log time; ego-motion first
/// on a tie). Throws std::invalid_argument for bad options.
Summary convert(const Log& log, const Options& options, InputSink& sink);
/// read_log + convert.
Summary convert(const std::string& path, const Options& options, InputSink& sink);

}  // namespace pfsd::carmen
