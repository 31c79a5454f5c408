// Checks of outside input (radar and laser scans, disparity images, ego-motion samples) before it
// may reach the grid. Every check returns a reason the caller can count per topic; none throws or
// aborts.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "pfs/sensor_data.hpp"

namespace pfs {

/// Why a sample was rejected (or kNone when it was accepted). Stable order: it indexes counters.
enum class SampleError : std::uint8_t {
  kNone = 0,
  kNonFiniteValue,          ///< NaN or infinity in a value (range, azimuth, speed, intrinsics...)
  kNonFiniteMounting,       ///< NaN or infinity in the mounting pose
  kNegativeRange,           ///< a detection with range < 0
  kRangeOutOfLimits,        ///< a detection outside [range_min_m, range_max_m]
  kDetectionOutsideFov,     ///< a detection's azimuth / elevation outside the field of view
  kInvalidFieldOfView,      ///< FOV <= 0 or > 2 pi
  kInvalidRangeLimits,      ///< range_min_m < 0, range_max_m <= range_min_m or above the limit
  kInvalidAccuracy,         ///< negative range or azimuth accuracy
  kTooManyDetections,       ///< more detections than SampleLimits::max_detections
  kEmptyImage,              ///< width or height is 0
  kImageTooLarge,           ///< width * height above max_image_pixels, or width / height above
                            ///< max_image_width / max_image_height
  kBufferSizeMismatch,      ///< data.size() != width * height
  kZeroBaseline,            ///< stereo baseline <= 0
  kInvalidIntrinsics,       ///< fx or fy <= 0
  kInvalidDisparityScale,   ///< disparity_scale <= 0
  kSpeedOutOfLimits,        ///< |speed| above EgoMotionOptions::max_speed_mps
  kYawRateOutOfLimits,      ///< |yaw rate| above EgoMotionOptions::max_yaw_rate_radps
  kStampBackwards,          ///< ego-motion stamp not after the previous one (unconfirmed)
  kStampGap,                ///< ego-motion gap above EgoMotionOptions::max_gap_s (not integrated)
  kStampInFuture,           ///< stamp later than the caller's clock + tolerance
  kStampBeforeHistory,      ///< measurement older than the ego-motion history
  kStampAfterEgoMotion,     ///< measurement newer than the latest ego-motion sample
  kNoEgoMotion,             ///< no ego-motion sample yet
  kNoBeams,                 ///< a laser scan without a single beam
  kTooManyBeams,            ///< more beams than SampleLimits::max_laser_beams
  kInvalidAngleIncrement,   ///< a laser scan's angle increment is 0
  kAccuracyOutOfLimits,     ///< range or azimuth accuracy above SampleLimits::max_*_accuracy
  kStampJump,               ///< ego-motion jump above EgoMotionOptions::max_jump_s, unconfirmed
  kGeometryMismatch,        ///< a scan's mounting, FOV or range limits disagree with its sensor's
  kUnknownSensor,           ///< a scan from a sensor (frame_id) the configuration does not list
  // The shared frame (global pose input) and other vehicles' maps (issue #20):
  kFrameMismatch,           ///< a global pose in another frame than shared_frame.frame_id
  kUncertain,               ///< a global pose, or a received map's pose, beyond the sigma limit
  kOutlier,                 ///< a global pose that disagrees with the shared-frame fit (gated)
  kTooOld,                  ///< a received map older than its age limit on the shared clock
  kNoSharedFrame,           ///< a received map whose sender has no shared frame
  kNoOwnSharedFrame,        ///< a received map while this vehicle has no (fresh) shared frame
  kTooFar,                  ///< a received map whose pose is beyond the configured radius
  kCount
};

inline constexpr std::size_t kSampleErrorCount = static_cast<std::size_t>(SampleError::kCount);

/// Stable snake_case name, e.g. "buffer_size_mismatch" (for status messages and logs).
const char* to_string(SampleError error);

/// Counters indexed by SampleError.
using SampleErrorCounts = std::array<std::uint64_t, kSampleErrorCount>;

/// Sanity limits that bound the work one sample can cause.
struct SampleLimits {
  std::size_t max_detections = 4096;          ///< detections per radar scan
  std::size_t max_image_pixels = 4'000'000;   ///< width * height of a disparity image
  /// Width and height of a disparity image. The stereo model keeps per-column and per-row
  /// buffers (52 bytes a column, 12 a row), so without these a 4 000 000 x 1 image
  /// within max_image_pixels grew them to 250 MB for good. 8192 is beyond any automotive
  /// stereo camera (2-8 Mpx sensors are 1920-3840 wide) and bounds them to 0.5 MB.
  std::uint32_t max_image_width = 8192;
  std::uint32_t max_image_height = 8192;
  double max_range_m = 1000.0;                ///< upper bound for a scan's range_max_m
  double fov_tolerance_rad = 1e-6;            ///< slack at the FOV edge (float rounding)
  /// Beams per laser scan. ROS drivers publish up to ~3600 (0.1 deg over a full turn); fr079's
  /// scanner has 360. Bounds the work of one scan and the preallocated input slot.
  std::size_t max_laser_beams = 4096;
  /// Upper bound for a laser scan's range_max_m [m]. Plausibility only: the laser model's own
  /// max_range_m bounds the ray length.
  double max_laser_range_m = 200.0;
  /// Upper bounds of a scan's 1-sigma accuracies. They set the size of every detection's
  /// occupied footprint (k sigma along and across the beam), so they bound a scan's cost: at
  /// 100 m / 3 rad each footprint covers the whole grid and a 1024-detection scan costs seconds.
  /// 2 m and 0.035 rad (2 degrees) are 5 times the coarsest automotive radar's (about 0.4 m,
  /// 0.4 degrees at the boresight, 1.6 degrees at the FOV edge) and leave at most an 85 x 85
  /// cell box per detection on the default grid (docs/grid-mapping.md).
  double max_range_accuracy_m = 2.0;
  double max_azimuth_accuracy_rad = 0.035;

  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// What the configuration says about one radar: the geometry its scans must agree with.
struct RadarGeometry {
  MountingPose mounting;          ///< sensor pose in the vehicle frame
  double fov_azimuth_rad = 0.0;   ///< full horizontal opening angle
  double fov_elevation_rad = 0.0; ///< full vertical opening angle
  double range_min_m = 0.0;
  double range_max_m = 0.0;
};

/// How far a scan may be from its configured geometry. Float rounding on the wire is about
/// 1e-7 relative (1e-5 m at 150 m); the defaults leave room for a sensor's own rounding.
struct GeometryTolerance {
  double position_m = 0.05;  ///< mounting x, y, z
  double angle_rad = 0.01;   ///< mounting roll, pitch, yaw; FOV angles
  double range_m = 0.5;      ///< range limits

  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// A radar scan against its sensor's configured geometry: the mounting within the tolerance,
/// the FOV at most the configured one and the range limits within the configured ones (plus the
/// tolerance). A scan may claim less than its sensor (a narrower mode, a shorter range costs less
/// and clears less); it may never claim more, nor another mounting, since the geometry decides
/// where and how much free space it clears. kGeometryMismatch or kNone; O(1).
SampleError check_radar_geometry(const RadarScan& scan, const RadarGeometry& geometry,
                                 const GeometryTolerance& tolerance);

/// Value checks of a radar scan: finiteness, FOV, range limits, each detection inside the FOV
/// and the range limits. Stamps are checked against the ego-motion history by the mapper.
SampleError validate_radar_scan(const RadarScan& scan, const SampleLimits& limits);

/// Value checks of a laser scan: finite parameters and mounting, 1..max_laser_beams beams, a
/// non-zero angle increment, all beams within one turn ((n - 1) |increment| <= 2 pi + the FOV
/// tolerance), 0 <= range_min_m < range_max_m <= max_laser_range_m. Individual readings are not
/// rejected: NaN, +-inf, negative and out-of-range readings are the model's no-return and
/// discarded beams (REP 117 and the message's own rule). O(1): no loop over the beams.
SampleError validate_laser_scan(const LaserScan& scan, const SampleLimits& limits);

/// The size checks of a disparity image alone (kEmptyImage, kImageTooLarge), for callers that
/// must refuse an image before they copy it (the daemon's admission on the DDS thread).
SampleError validate_image_size(std::uint32_t width, std::uint32_t height,
                                const SampleLimits& limits);

/// Value checks of a disparity image: size (validate_image_size), buffer size, intrinsics,
/// baseline, scale, mounting.
SampleError validate_disparity_image(const DisparityImage& image, const SampleLimits& limits);

/// Value checks of an ego-motion sample: finiteness and |values| <= the limits. Stamps are the
/// ego-motion buffer's job (EgoMotionBuffer::add).
SampleError validate_ego_motion(const EgoMotion& sample, double max_speed_mps,
                                double max_yaw_rate_radps);

}  // namespace pfs
