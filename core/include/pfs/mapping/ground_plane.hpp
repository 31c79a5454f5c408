// The road plane under a stereo camera, measured from its disparity image. A camera pitched by
// 0.58 deg more than its configured mounting (load, braking, a lens mount) turned the road
// beyond about 24 m into obstacles on a real KITTI pair (issue #24): the stereo model compares
// every point's height with a plane it does not know. The estimator fits the road plane to
// each image's road pixels, bounded around the image's own mounting, smooths it over images,
// and gives the mounting (pitch, roll and height above the road) the stereo model should use.
//
// The fit: a road point seen at pixel (u, v) with disparity d satisfies, for the ground's unit
// normal n (pointing up) in the camera's body frame (x forward, y left, z up) and camera height
// h above the road, d = (fx b / h) (-n0 + n1 (u - cx) / fx + n2 (v - cy) / fy): disparity is a
// plane in (u, v). Road pixels are those within what the bounds allow of the plane the
// mounting predicts; a least-squares fit of d = A (u - cx) + B (v - cy) + C on them is
// repeated with a shrinking inlier band (obstacles' pixels, whose disparity stays constant up a
// column, leave it). Pitch, roll and height follow from (A, B, C) in closed form.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "pfs/sensor_data.hpp"

namespace pfs {

struct GroundPlaneOptions {
  bool enabled = false;                   ///< false: the images' mountings are used as they are
  double max_pitch_deviation_rad = 0.035; ///< |estimate - mounting| above: implausible (2 deg)
  double max_roll_deviation_rad = 0.035;
  double max_height_deviation_m = 0.25;
  double min_depth_m = 4.0;               ///< road pixels nearer or farther are not used
  double max_depth_m = 30.0;
  double inlier_tolerance_px = 0.75;      ///< the last iteration's inlier band (|residual|)
  int pixel_step = 4;                     ///< every n-th pixel in u and v
  int min_inliers = 300;                  ///< fewer road pixels: no estimate from this image
  /// Weight of a new image's estimate in the smoothed one (exponential smoothing per image);
  /// 1 = no smoothing. The first accepted estimate is taken as it is.
  double smoothing_weight = 0.3;

  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// The camera's pose relative to the road plane.
struct GroundPlane {
  double pitch_rad = 0.0;   ///< about the body y axis, positive nose-down (MountingPose's sign)
  double roll_rad = 0.0;    ///< about the optical axis, positive left side up
  double height_m = 0.0;    ///< of the optical centre above the road
  int inliers = 0;          ///< road pixels of the last fit
  double rms_px = 0.0;      ///< their disparity residual
};

enum class GroundPlaneOutcome {
  kAccepted,     ///< the image's estimate went into the smoothed one
  kTooFewPoints, ///< not enough road pixels (a wall ahead, a dark image): the old one stays
  kImplausible,  ///< beyond the bounds around the mounting: rejected and counted
};

/// Thread-compatible. Buffers are sized at construction for `max_pixels` (SampleLimits'
/// max_image_pixels): update() allocates nothing.
class GroundPlaneEstimator {
 public:
  GroundPlaneEstimator(const GroundPlaneOptions& options, std::size_t max_pixels);

  /// The fit of one image alone, with nothing checked against the bounds but the road band
  /// (for tests and evaluation). nullopt when too few road pixels.
  std::optional<GroundPlane> fit(const DisparityImage& image);

  /// One image: fits, checks against the image's mounting, smooths. Returns the mounting the
  /// stereo model should use for this image: the image's own with pitch, roll and height (z_m)
  /// from the smoothed estimate, or unchanged when disabled or nothing has been accepted yet.
  MountingPose update(const DisparityImage& image, GroundPlaneOutcome* outcome = nullptr);

  /// The smoothed estimate (nullopt before the first accepted image).
  const std::optional<GroundPlane>& current() const { return smoothed_; }
  std::uint64_t accepted() const { return accepted_; }
  std::uint64_t rejected() const { return rejected_; }   ///< implausible
  std::uint64_t too_few_points() const { return too_few_; }
  const GroundPlaneOptions& options() const { return options_; }

 private:
  struct Point {
    float x, y, d;  ///< u - cx, v - cy, disparity in pixels
  };
  GroundPlaneOptions options_;
  std::vector<Point> points_;
  std::optional<GroundPlane> smoothed_;
  std::uint64_t accepted_ = 0, rejected_ = 0, too_few_ = 0;
};

}  // namespace pfs
