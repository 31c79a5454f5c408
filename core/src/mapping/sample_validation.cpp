#include "pfs/mapping/sample_validation.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace pfs {

const char* to_string(SampleError error) {
  switch (error) {
    case SampleError::kNone: return "none";
    case SampleError::kNonFiniteValue: return "non_finite_value";
    case SampleError::kNonFiniteMounting: return "non_finite_mounting";
    case SampleError::kNegativeRange: return "negative_range";
    case SampleError::kRangeOutOfLimits: return "range_out_of_limits";
    case SampleError::kDetectionOutsideFov: return "detection_outside_fov";
    case SampleError::kInvalidFieldOfView: return "invalid_field_of_view";
    case SampleError::kInvalidRangeLimits: return "invalid_range_limits";
    case SampleError::kInvalidAccuracy: return "invalid_accuracy";
    case SampleError::kTooManyDetections: return "too_many_detections";
    case SampleError::kEmptyImage: return "empty_image";
    case SampleError::kImageTooLarge: return "image_too_large";
    case SampleError::kBufferSizeMismatch: return "buffer_size_mismatch";
    case SampleError::kZeroBaseline: return "zero_baseline";
    case SampleError::kInvalidIntrinsics: return "invalid_intrinsics";
    case SampleError::kInvalidDisparityScale: return "invalid_disparity_scale";
    case SampleError::kSpeedOutOfLimits: return "speed_out_of_limits";
    case SampleError::kYawRateOutOfLimits: return "yaw_rate_out_of_limits";
    case SampleError::kStampBackwards: return "stamp_backwards";
    case SampleError::kStampGap: return "stamp_gap";
    case SampleError::kStampInFuture: return "stamp_in_future";
    case SampleError::kStampBeforeHistory: return "stamp_before_history";
    case SampleError::kStampAfterEgoMotion: return "stamp_after_ego_motion";
    case SampleError::kNoEgoMotion: return "no_ego_motion";
    case SampleError::kNoBeams: return "no_beams";
    case SampleError::kTooManyBeams: return "too_many_beams";
    case SampleError::kInvalidAngleIncrement: return "invalid_angle_increment";
    case SampleError::kAccuracyOutOfLimits: return "accuracy_out_of_limits";
    case SampleError::kStampJump: return "stamp_jump";
    case SampleError::kGeometryMismatch: return "geometry_mismatch";
    case SampleError::kUnknownSensor: return "unknown_sensor";
    case SampleError::kFrameMismatch: return "frame_mismatch";
    case SampleError::kUncertain: return "uncertain";
    case SampleError::kOutlier: return "outlier";
    case SampleError::kTooOld: return "too_old";
    case SampleError::kNoSharedFrame: return "no_shared_frame";
    case SampleError::kNoOwnSharedFrame: return "no_own_shared_frame";
    case SampleError::kTooFar: return "too_far";
    case SampleError::kCount: break;
  }
  return "unknown";
}

namespace {
void require(bool ok, const char* field, const char* what) {
  if (!ok) throw std::invalid_argument(std::string(field) + ": " + what);
}
}  // namespace

void SampleLimits::validate() const {
  require(max_detections > 0, "max_detections", "must be > 0");
  require(max_image_pixels > 0, "max_image_pixels", "must be > 0");
  require(max_image_width > 0, "max_image_width", "must be > 0");
  require(max_image_height > 0, "max_image_height", "must be > 0");
  require(std::isfinite(max_range_m) && max_range_m > 0.0, "max_range_m", "must be > 0");
  require(std::isfinite(fov_tolerance_rad) && fov_tolerance_rad >= 0.0, "fov_tolerance_rad",
          "must be >= 0");
  require(max_laser_beams > 0, "max_laser_beams", "must be > 0");
  require(std::isfinite(max_laser_range_m) && max_laser_range_m > 0.0, "max_laser_range_m",
          "must be > 0");
  require(std::isfinite(max_range_accuracy_m) && max_range_accuracy_m > 0.0, "max_range_accuracy_m",
          "must be > 0");
  require(std::isfinite(max_azimuth_accuracy_rad) && max_azimuth_accuracy_rad > 0.0 &&
              max_azimuth_accuracy_rad <= M_PI,
          "max_azimuth_accuracy_rad", "must be in (0, pi]");
}

void GeometryTolerance::validate() const {
  require(std::isfinite(position_m) && position_m >= 0.0, "position_m", "must be >= 0");
  require(std::isfinite(angle_rad) && angle_rad >= 0.0, "angle_rad", "must be >= 0");
  require(std::isfinite(range_m) && range_m >= 0.0, "range_m", "must be >= 0");
}

SampleError check_radar_geometry(const RadarScan& scan, const RadarGeometry& geometry,
                                 const GeometryTolerance& tolerance) {
  const MountingPose& a = scan.mounting;
  const MountingPose& b = geometry.mounting;
  const auto near_m = [&](double x, double y) { return std::abs(x - y) <= tolerance.position_m; };
  const auto near_rad = [&](double x, double y) {
    return std::abs(Pose2::wrap_angle(x - y)) <= tolerance.angle_rad;
  };
  // Written so that NaN fails every comparison: a non-finite scan never agrees.
  const bool agrees =
      near_m(a.x_m, b.x_m) && near_m(a.y_m, b.y_m) && near_m(a.z_m, b.z_m) &&
      near_rad(a.roll_rad, b.roll_rad) && near_rad(a.pitch_rad, b.pitch_rad) &&
      near_rad(a.yaw_rad, b.yaw_rad) &&
      scan.fov_azimuth_rad <= geometry.fov_azimuth_rad + tolerance.angle_rad &&
      scan.fov_elevation_rad <= geometry.fov_elevation_rad + tolerance.angle_rad &&
      scan.range_max_m <= geometry.range_max_m + tolerance.range_m &&
      scan.range_min_m >= geometry.range_min_m - tolerance.range_m;
  return agrees ? SampleError::kNone : SampleError::kGeometryMismatch;
}

SampleError validate_radar_scan(const RadarScan& scan, const SampleLimits& limits) {
  if (!is_finite(scan.mounting)) return SampleError::kNonFiniteMounting;
  if (!std::isfinite(scan.fov_azimuth_rad) || !std::isfinite(scan.fov_elevation_rad) ||
      !std::isfinite(scan.range_min_m) || !std::isfinite(scan.range_max_m) ||
      !std::isfinite(scan.range_accuracy_m) || !std::isfinite(scan.azimuth_accuracy_rad)) {
    return SampleError::kNonFiniteValue;
  }
  if (scan.fov_azimuth_rad <= 0.0 || scan.fov_azimuth_rad > 2.0 * M_PI + limits.fov_tolerance_rad ||
      scan.fov_elevation_rad < 0.0 || scan.fov_elevation_rad > M_PI) {
    return SampleError::kInvalidFieldOfView;
  }
  if (scan.range_min_m < 0.0 || scan.range_max_m <= scan.range_min_m ||
      scan.range_max_m > limits.max_range_m) {
    return SampleError::kInvalidRangeLimits;
  }
  if (scan.range_accuracy_m < 0.0 || scan.azimuth_accuracy_rad < 0.0) {
    return SampleError::kInvalidAccuracy;
  }
  if (scan.range_accuracy_m > limits.max_range_accuracy_m ||
      scan.azimuth_accuracy_rad > limits.max_azimuth_accuracy_rad) {
    return SampleError::kAccuracyOutOfLimits;
  }
  if (scan.detections.size() > limits.max_detections) return SampleError::kTooManyDetections;
  const double half_az = 0.5 * scan.fov_azimuth_rad + limits.fov_tolerance_rad;
  // fov_elevation_rad == 0: the sensor reports no elevation, any elevation field is ignored
  // except for finiteness.
  const double half_el = 0.5 * scan.fov_elevation_rad + limits.fov_tolerance_rad;
  for (const RadarDetection& d : scan.detections) {
    if (!std::isfinite(d.range_m) || !std::isfinite(d.azimuth_rad) ||
        !std::isfinite(d.elevation_rad) || !std::isfinite(d.range_rate_mps) ||
        !std::isfinite(d.rcs_dbsm)) {
      return SampleError::kNonFiniteValue;
    }
    if (d.range_m < 0.0) return SampleError::kNegativeRange;
    if (d.range_m < scan.range_min_m || d.range_m > scan.range_max_m) {
      return SampleError::kRangeOutOfLimits;
    }
    if (std::abs(d.azimuth_rad) > half_az) return SampleError::kDetectionOutsideFov;
    if (scan.fov_elevation_rad > 0.0 && std::abs(d.elevation_rad) > half_el) {
      return SampleError::kDetectionOutsideFov;
    }
  }
  return SampleError::kNone;
}

SampleError validate_laser_scan(const LaserScan& scan, const SampleLimits& limits) {
  if (!is_finite(scan.mounting)) return SampleError::kNonFiniteMounting;
  if (!std::isfinite(scan.angle_min_rad) || !std::isfinite(scan.angle_increment_rad) ||
      !std::isfinite(scan.time_increment_s) || !std::isfinite(scan.scan_time_s) ||
      !std::isfinite(scan.range_min_m) || !std::isfinite(scan.range_max_m)) {
    return SampleError::kNonFiniteValue;
  }
  if (scan.ranges_m.empty()) return SampleError::kNoBeams;
  if (scan.ranges_m.size() > limits.max_laser_beams) return SampleError::kTooManyBeams;
  if (scan.angle_increment_rad == 0.0) return SampleError::kInvalidAngleIncrement;
  // First to last beam within one turn. (n - 1), not n: drivers that include both ends of a
  // full turn (rplidar_ros: increment = 2 pi / (n - 1)) are valid.
  const double span = static_cast<double>(scan.ranges_m.size() - 1) *
                      std::abs(scan.angle_increment_rad);
  if (span > 2.0 * M_PI + limits.fov_tolerance_rad ||
      std::abs(scan.angle_min_rad) > 2.0 * M_PI + limits.fov_tolerance_rad) {
    return SampleError::kInvalidFieldOfView;
  }
  if (scan.range_min_m < 0.0 || scan.range_max_m <= scan.range_min_m ||
      scan.range_max_m > limits.max_laser_range_m) {
    return SampleError::kInvalidRangeLimits;
  }
  return SampleError::kNone;
}

SampleError validate_image_size(std::uint32_t width, std::uint32_t height,
                                const SampleLimits& limits) {
  if (width == 0 || height == 0) return SampleError::kEmptyImage;
  if (width > limits.max_image_width || height > limits.max_image_height) {
    return SampleError::kImageTooLarge;
  }
  const std::uint64_t pixels = static_cast<std::uint64_t>(width) * height;
  if (pixels > limits.max_image_pixels) return SampleError::kImageTooLarge;
  return SampleError::kNone;
}

SampleError validate_disparity_image(const DisparityImage& image, const SampleLimits& limits) {
  if (const SampleError e = validate_image_size(image.width, image.height, limits);
      e != SampleError::kNone) {
    return e;
  }
  const std::uint64_t pixels =
      static_cast<std::uint64_t>(image.width) * static_cast<std::uint64_t>(image.height);
  if (image.data.size() != pixels) return SampleError::kBufferSizeMismatch;
  if (!std::isfinite(image.fx_px) || !std::isfinite(image.fy_px) || !std::isfinite(image.cx_px) ||
      !std::isfinite(image.cy_px) || !std::isfinite(image.baseline_m) ||
      !std::isfinite(image.disparity_scale)) {
    return SampleError::kNonFiniteValue;
  }
  if (!is_finite(image.mounting)) return SampleError::kNonFiniteMounting;
  if (image.fx_px <= 0.0 || image.fy_px <= 0.0) return SampleError::kInvalidIntrinsics;
  if (image.baseline_m <= 0.0) return SampleError::kZeroBaseline;
  if (image.disparity_scale <= 0.0) return SampleError::kInvalidDisparityScale;
  return SampleError::kNone;
}

SampleError validate_ego_motion(const EgoMotion& sample, double max_speed_mps,
                                double max_yaw_rate_radps) {
  if (!std::isfinite(sample.speed_mps) || !std::isfinite(sample.yaw_rate_radps) ||
      (sample.has_acceleration && !std::isfinite(sample.acceleration_mps2))) {
    return SampleError::kNonFiniteValue;
  }
  if (std::abs(sample.speed_mps) > max_speed_mps) return SampleError::kSpeedOutOfLimits;
  if (std::abs(sample.yaw_rate_radps) > max_yaw_rate_radps) {
    return SampleError::kYawRateOutOfLimits;
  }
  return SampleError::kNone;
}

}  // namespace pfs
