// The shared frame: the transform T_shared_odom that carries the vehicle's private odometry
// (world) frame into the frame every vehicle knows (a local ENU plane around a configured WGS84
// origin), estimated from global pose samples (GNSS/INS) paired with the odometry pose at their
// stamps.
//
// Why a fit and not the last GNSS sample: a plain GNSS position is noisy (sigma 0.5 m) and its
// heading is poor or absent at low speed, while odometry is smooth but drifts slowly (about 1 %
// of distance, 0.5 deg per 100 m). Over a sliding window of pairs (odometry pose, shared pose)
// the rigid 2-D transform that best maps the odometry track onto the GNSS track (weighted
// Procrustes / Umeyama, without scale) averages the GNSS noise down with the number of pairs
// and gets its yaw from the track's shape; each pair's GNSS yaw enters as a weak prior, which is
// all there is while the track is short, straight or stationary. Pairs far back along the
// track are weighted down by the odometry drift accumulated since (drift_fraction and
// yaw_drift_rad_per_m), and leave the window after window_s.
//
// Outside input is never trusted: a sample beyond max_sigma_m is refused (kUncertain), one that
// disagrees with the fit by more than gate_sigma (its and the fit's uncertainty together) is
// refused (kOutlier) and moves nothing. Should the fit itself be wrong (it started on a bad
// sample), restart_confirm_samples consecutive outliers that agree with one another restart it
// from them. Allocates only in the constructor. Thread-compatible.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "pfs/mapping/sample_validation.hpp"
#include "pfs/sensor_data.hpp"
#include "pfs/types.hpp"

namespace pfs {

struct SharedFrameOptions {
  /// Pairs whose stamp is more than this before the newest pair leave the fit [s].
  double window_s = 60.0;
  /// At most this many pairs in the window (the oldest go first).
  std::size_t max_pairs = 256;
  /// A sample whose position sigma (sqrt of the larger eigenvalue of its x, y covariance)
  /// exceeds this is refused as kUncertain [m]: a receiver that says 1e6 m knows nothing.
  double max_sigma_m = 10.0;
  /// The fit is stale once its newest pair is older than this on the caller's clock [s].
  double max_age_s = 2.0;
  /// A sample is an outlier when its residual exceeds gate_sigma times the combined sigma
  /// (sample and fit) plus gate_floor_m (the fit's own model error: odometry drift).
  double gate_sigma = 4.0;
  double gate_floor_m = 1.0;
  /// Consecutive mutually consistent outliers that restart the fit (a fit started on a bad
  /// sample, or a real jump of the GNSS solution).
  std::size_t restart_confirm_samples = 10;
  /// Odometry drift that weights older pairs down: position error per metre travelled, and
  /// yaw error per metre travelled [rad/m]. Set well above an odometry's nominal drift (1 %,
  /// 0.5 deg / 100 m = 8.7e-5): a rigid fit cannot follow a drifting track, so pairs further back
  /// must count less than the drift alone says. At 0.01 / 8.7e-5 the placement error of received
  /// maps on left_turn_v2v (where these were tuned) was p50 0.84 m, p95 1.15 m; at 0.05 / 1e-3
  /// 0.38 / 0.70 m, and on the held-out country_road_platoon 0.39 / 2.58 -> 0.43 / 1.08 m and
  /// four_way_intersection 0.50 / 0.94 -> 0.28 / 0.51 m (docs/v2v.md).
  double drift_fraction = 0.05;
  double yaw_drift_rad_per_m = 1e-3;
  /// Floors of a sample's variances (a GNSS that claims 0 m is not believed exactly) [m], [rad].
  double min_sigma_m = 0.02;
  double min_sigma_yaw_rad = 1e-3;

  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// The fit: T_shared_odom with its uncertainty at the newest pair.
struct SharedFrameEstimate {
  /// Maps a point in the odometry frame into the shared frame (pose of the odometry frame in
  /// the shared frame).
  Pose2 shared_from_odom;
  /// 1-sigma of the position of the vehicle (at the newest pair) mapped through the fit [m],
  /// and of the fit's yaw [rad].
  double sigma_position_m = 0.0;
  double sigma_yaw_rad = 0.0;
  StampNs stamp_ns = 0;    ///< of the newest pair
  std::size_t pairs = 0;   ///< in the fit
};

enum class SharedFrameState : std::uint8_t {
  kNone = 0,  ///< no global pose accepted yet (or shared_frame not configured)
  kOk,        ///< a fit whose newest pair is within max_age_s
  kStale,     ///< a fit, but its newest pair is older than max_age_s
};
const char* to_string(SharedFrameState state);

class SharedFrameEstimator {
 public:
  /// Throws std::invalid_argument for invalid options.
  explicit SharedFrameEstimator(const SharedFrameOptions& options);

  /// One global pose sample with the odometry pose at its stamp. Returns kNone when it entered
  /// the fit, else why not: kStampBackwards (not after the newest pair), kUncertain, kOutlier,
  /// kNonFiniteValue. The sample's finiteness and covariance shape are the caller's check too.
  SampleError add(const GlobalPose& sample, const Pose2& odom_pose);

  /// The current fit (none before the first accepted sample).
  const std::optional<SharedFrameEstimate>& estimate() const { return estimate_; }
  SharedFrameState state(StampNs now_ns) const;
  /// Seconds from the newest pair to `now_ns` (infinity without a fit).
  double age_s(StampNs now_ns) const;
  /// The fit's position sigma at an odometry position other than the newest pair's: the yaw
  /// uncertainty acts over the lever from the fit's centroid.
  double sigma_position_at(const Vec2& odom_position) const;
  std::uint64_t restarts() const { return restarts_; }
  const SharedFrameOptions& options() const { return options_; }
  void reset();

 private:
  struct Pair {
    StampNs stamp_ns = 0;
    Pose2 odom;
    Pose2 shared;
    double var_position_m2 = 0.0;  ///< per axis (the larger eigenvalue)
    double var_yaw_rad2 = 0.0;
    double path_m = 0.0;           ///< odometry path length from the first pair ever
  };
  const Pair& at(std::size_t i) const;  ///< 0 = oldest
  void push(const Pair& p);
  void fit();
  bool consistent_with_candidates(const Pair& p) const;

  SharedFrameOptions options_;
  std::vector<Pair> ring_;
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  std::vector<Pair> candidates_;  ///< consecutive outliers: a possible restart
  double path_m_ = 0.0;
  std::optional<Pose2> last_odom_;
  std::optional<SharedFrameEstimate> estimate_;
  Vec2 centroid_odom_ = Vec2::Zero();
  double var_translation_m2_ = 0.0;
  double var_yaw_rad2_ = 0.0;
  std::uint64_t restarts_ = 0;
};

}  // namespace pfs
