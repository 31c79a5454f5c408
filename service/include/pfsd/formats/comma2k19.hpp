// comma2k19 (commaai/comma2k19, MIT) segments as CSV files: CAN radar tracks, CAN speed, IMU and
// the fused global pose, converted to pfsd's inputs. docs/recording.md describes the mapping and
// its assumptions.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "pfs/sensor_data.hpp"
#include "pfs/types.hpp"
#include "pfsd/formats/input_sink.hpp"

namespace pfsd::comma2k19 {

struct Vec3Sample {
  pfs::StampNs stamp_ns = 0;
  Eigen::Vector3d value = Eigen::Vector3d::Zero();
};

/// Which device axis is vertical, from the mean specific force (at rest and on average while
/// driving it is +g, pointing up).
struct ImuMounting {
  int vertical_axis = 2;  ///< 0 = x, 1 = y, 2 = z of the device
  double up_sign = 1.0;   ///< up = up_sign * that axis
  Eigen::Vector3d mean_specific_force_mps2 = Eigen::Vector3d::Zero();
  double tilt_rad = 0.0;  ///< angle between that axis and the measured vertical
  /// Yaw rate counter-clockwise (seen from above) from a gyro sample.
  double yaw_rate_radps(const Eigen::Vector3d& gyro_radps) const {
    return up_sign * gyro_radps[vertical_axis];
  }
};

/// The car's stock radar and how its CAN tracks are read. The track messages 0x210-0x21F
/// (528-543) are Toyota's ACC radar tracks; the defaults describe that radar as mounted behind
/// the front emblem of a RAV4-sized car (4.6 m long, 2.66 m wheelbase: the bumper ~3.6 m ahead
/// of the rear axle, the vehicle frame's origin).
struct Options {
  pfs::MountingPose radar_mounting{3.6, 0.0, 0.5, 0.0, 0.0, 0.0};
  /// Full opening angle. The tracks of the example minute span +-17.2 deg; +-20 deg keeps them
  /// all inside with a margin (the radar's own FOV is not published).
  double radar_fov_azimuth_rad = 40.0 * M_PI / 180.0;
  double radar_fov_elevation_rad = 10.0 * M_PI / 180.0;
  double radar_range_min_m = 0.5;
  /// Farthest track in the example: 184 m.
  double radar_range_max_m = 250.0;
  double radar_range_accuracy_m = 0.5;                     ///< 1-sigma, of a track
  double radar_azimuth_accuracy_rad = 1.0 * M_PI / 180.0;  ///< 1-sigma, of a track
  /// Track rows closer in time than this belong to one radar cycle (one cycle's 16 messages
  /// arrive within ~5 ms; cycles are ~45-50 ms apart). A slot seen twice also starts a new cycle.
  double radar_cycle_gap_s = 0.02;
  /// A CAN speed sample is given the gyro's rate interpolated between the two gyro samples
  /// around it; farther apart than this (a gap in the IMU), the speed sample is dropped.
  double imu_max_gap_s = 0.1;
  /// The device's vertical axis; none = estimated from gravity (estimate_imu_mounting).
  std::optional<ImuMounting> imu_mounting;
};

/// Throws std::invalid_argument when `accel` is empty or its mean is not ~1 g (5-15 m/s^2).
ImuMounting estimate_imu_mounting(std::span<const Vec3Sample> accel);

/// One row of global_pose.csv.
struct GlobalPoseSample {
  pfs::StampNs stamp_ns = 0;
  Eigen::Vector3d ecef_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond device_to_ecef = Eigen::Quaterniond::Identity();
  Eigen::Vector3d ecef_velocity_mps = Eigen::Vector3d::Zero();
};

/// A global pose in the local east-north-up frame of the trajectory's origin.
struct EnuPose {
  pfs::StampNs stamp_ns = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
  /// Heading of the device's x axis projected on the horizontal plane, counter-clockwise
  /// from east. The device is mounted looking forward; its yaw against the car is constant.
  double heading_rad = 0.0;
  /// Direction of the horizontal velocity, counter-clockwise from east.
  double course_rad = 0.0;
};

/// The fused global pose as a trajectory in a local ENU frame whose origin is the first
/// sample's position (WGS84 ellipsoid). Ground truth for ego-motion, and a global pose input.
class GlobalTrajectory {
 public:
  /// Samples in stamp order, at least one. Throws std::invalid_argument otherwise.
  explicit GlobalTrajectory(std::vector<GlobalPoseSample> samples);

  const std::vector<GlobalPoseSample>& samples() const { return samples_; }
  const std::vector<EnuPose>& enu() const { return enu_; }
  const Eigen::Vector3d& origin_ecef_m() const { return origin_ecef_m_; }
  double origin_latitude_rad() const { return lat_rad_; }
  double origin_longitude_rad() const { return lon_rad_; }
  /// ECEF point in the local ENU frame.
  Eigen::Vector3d to_enu(const Eigen::Vector3d& ecef_m) const;

  /// The device's yaw against the car's direction of travel: the circular mean of heading -
  /// course over the samples faster than 3 m/s (0 when there are none). The device is stuck to
  /// the windshield by hand, so it is rarely exactly straight.
  double device_yaw_in_car_rad() const { return device_yaw_in_car_rad_; }

  /// The car's planar pose (x east, y north, yaw = device heading less its yaw in the car)
  /// interpolated at a stamp; none outside the trajectory's time span. The position is the
  /// device's (on the windshield), not the rear axle's.
  std::optional<pfs::Pose2> pose_at(pfs::StampNs stamp_ns) const;
  /// Horizontal path length [m].
  double distance_m() const;

 private:
  std::vector<GlobalPoseSample> samples_;
  std::vector<EnuPose> enu_;
  Eigen::Vector3d origin_ecef_m_;
  double lat_rad_ = 0.0, lon_rad_ = 0.0;
  double device_yaw_in_car_rad_ = 0.0;
  Eigen::Matrix3d ecef_to_enu_;
};

/// Readers of the single files. Each throws pfsd::InputError naming file and line for a missing
/// column, a row with the wrong number of fields, a value that is not a number, or a time that
/// goes backwards.
std::vector<Vec3Sample> read_vec3_csv(const std::string& path);  ///< imu_*.csv
GlobalTrajectory read_global_pose(const std::string& path);      ///< global_pose.csv

/// What a conversion found.
struct Summary {
  std::size_t radar_rows = 0;             ///< track rows read
  std::size_t radar_scans = 0;            ///< radar cycles emitted
  std::size_t radar_tracks = 0;           ///< tracks emitted as detections
  std::size_t tracks_invalid = 0;         ///< empty / invalid slots dropped
  std::size_t tracks_outside_limits = 0;  ///< outside the configured FOV or range limits
  std::size_t speed_rows = 0;
  std::size_t ego_samples = 0;
  std::size_t ego_without_imu = 0;  ///< speed samples outside the gyro's coverage
  ImuMounting imu;
  pfs::StampNs first_stamp_ns = 0;
  pfs::StampNs last_stamp_ns = 0;
};

/// Converts the segment in `dir` (can_radar.csv, can_speed.csv, imu_accelerometer.csv,
/// imu_gyro.csv) into `sink`, radar scans and ego-motion merged in log-time order. Throws
/// pfsd::InputError for bad input, std::invalid_argument for bad options.
Summary convert(const std::string& dir, const Options& options, InputSink& sink);

/// How a track is told to be an empty slot: a non-finite value, forward_m <= 0 or at the
/// radar's "no target" distance (>= 255 m, Toyota's LONG_DIST field maximum).
bool is_valid_track(double forward_m, double left_m, double relative_speed_mps);

}  // namespace pfsd::comma2k19
