#include "pfs/mapping/shared_frame.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "pfs/mapping/ego_motion.hpp"

namespace pfs {

namespace {
void require(bool ok, const char* field, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("shared_frame.") + field + ": " + what);
}
bool positive_finite(double v) { return std::isfinite(v) && v > 0.0; }

/// A GNSS yaw gate tighter than this would refuse real samples on the fit's model error
/// (odometry yaw drift within the window, a heading taken from a short baseline).
constexpr double kYawGateFloorRad = 0.05;
}  // namespace

const char* to_string(SharedFrameState state) {
  switch (state) {
    case SharedFrameState::kNone: return "none";
    case SharedFrameState::kOk: return "ok";
    case SharedFrameState::kStale: return "stale";
  }
  return "unknown";
}

void SharedFrameOptions::validate() const {
  require(positive_finite(window_s), "window_s", "must be finite and > 0");
  require(max_pairs >= 1 && max_pairs <= 100000, "max_pairs", "must be within 1..100000");
  require(positive_finite(max_sigma_m), "max_sigma_m", "must be finite and > 0");
  require(positive_finite(max_age_s), "max_age_s", "must be finite and > 0");
  require(positive_finite(gate_sigma), "gate_sigma", "must be finite and > 0");
  require(std::isfinite(gate_floor_m) && gate_floor_m >= 0.0, "gate_floor_m",
          "must be finite and >= 0");
  require(restart_confirm_samples >= 1 && restart_confirm_samples <= max_pairs,
          "restart_confirm_samples", "must be within 1..max_pairs");
  require(std::isfinite(drift_fraction) && drift_fraction >= 0.0, "drift_fraction",
          "must be finite and >= 0");
  require(std::isfinite(yaw_drift_rad_per_m) && yaw_drift_rad_per_m >= 0.0,
          "yaw_drift_rad_per_m", "must be finite and >= 0");
  require(positive_finite(min_sigma_m), "min_sigma_m", "must be finite and > 0");
  require(positive_finite(min_sigma_yaw_rad), "min_sigma_yaw_rad", "must be finite and > 0");
}

namespace {
const SharedFrameOptions& validated(const SharedFrameOptions& o) {
  o.validate();
  return o;
}
}  // namespace

SharedFrameEstimator::SharedFrameEstimator(const SharedFrameOptions& options)
    : options_(validated(options)), ring_(options_.max_pairs) {
  candidates_.reserve(options_.restart_confirm_samples);
}

void SharedFrameEstimator::reset() {
  head_ = count_ = 0;
  candidates_.clear();
  estimate_.reset();
}

const SharedFrameEstimator::Pair& SharedFrameEstimator::at(std::size_t i) const {
  return ring_[(head_ + i) % ring_.size()];
}

void SharedFrameEstimator::push(const Pair& p) {
  if (count_ == ring_.size()) {
    head_ = (head_ + 1) % ring_.size();
    --count_;
  }
  ring_[(head_ + count_) % ring_.size()] = p;
  ++count_;
  // The window by stamp: pairs long before the newest describe odometry that has drifted since.
  const auto window_ns = static_cast<std::int64_t>(options_.window_s * 1e9);
  while (count_ > 1 && seconds_between(at(0).stamp_ns, p.stamp_ns) * 1e9 >
                           static_cast<double>(window_ns)) {
    head_ = (head_ + 1) % ring_.size();
    --count_;
  }
}

SampleError SharedFrameEstimator::add(const GlobalPose& sample, const Pose2& odom_pose) {
  if (!is_finite(sample.pose_in_shared) || !is_finite(odom_pose) ||
      !std::isfinite(sample.var_x_m2) || !std::isfinite(sample.var_y_m2) ||
      !std::isfinite(sample.cov_xy_m2) || !std::isfinite(sample.var_yaw_rad2)) {
    return SampleError::kNonFiniteValue;
  }
  // The larger eigenvalue of the (x, y) covariance: the sample's worst direction.
  const double half_sum = 0.5 * (sample.var_x_m2 + sample.var_y_m2);
  const double half_diff = 0.5 * (sample.var_x_m2 - sample.var_y_m2);
  const double var_max = half_sum + std::hypot(half_diff, sample.cov_xy_m2);
  if (!(var_max >= 0.0) || std::sqrt(var_max) > options_.max_sigma_m) return SampleError::kUncertain;
  if (count_ > 0 && sample.stamp_ns <= at(count_ - 1).stamp_ns) return SampleError::kStampBackwards;
  if (!candidates_.empty() && sample.stamp_ns <= candidates_.back().stamp_ns)
    return SampleError::kStampBackwards;

  Pair p;
  p.stamp_ns = sample.stamp_ns;
  p.odom = odom_pose;
  p.shared = sample.pose_in_shared;
  p.var_position_m2 = std::max(var_max, options_.min_sigma_m * options_.min_sigma_m);
  p.var_yaw_rad2 =
      std::max(sample.var_yaw_rad2, options_.min_sigma_yaw_rad * options_.min_sigma_yaw_rad);
  if (last_odom_) path_m_ += (odom_pose.position() - last_odom_->position()).norm();
  last_odom_ = odom_pose;
  p.path_m = path_m_;

  if (estimate_) {
    const Pose2& t = estimate_->shared_from_odom;
    const double fit_sigma = sigma_position_at(p.odom.position());
    const double residual_m = (t.transform(p.odom.position()) - p.shared.position()).norm();
    const double gate_m =
        options_.gate_sigma * std::sqrt(p.var_position_m2 + fit_sigma * fit_sigma) +
        options_.gate_floor_m;
    const double yaw_residual = std::abs(Pose2::wrap_angle(p.shared.yaw_rad - p.odom.yaw_rad -
                                                           t.yaw_rad));
    const double yaw_gate =
        options_.gate_sigma * std::sqrt(p.var_yaw_rad2 + var_yaw_rad2_) + kYawGateFloorRad;
    if (residual_m > gate_m || yaw_residual > yaw_gate) {
      if (!consistent_with_candidates(p)) candidates_.clear();
      candidates_.push_back(p);
      if (candidates_.size() < options_.restart_confirm_samples) return SampleError::kOutlier;
      // They agree with one another and not with the fit: the fit was wrong (or the solution
      // jumped for good). Start again from them.
      head_ = count_ = 0;
      for (const Pair& c : candidates_) push(c);
      candidates_.clear();
      ++restarts_;
      fit();
      return SampleError::kNone;
    }
  }
  candidates_.clear();
  push(p);
  fit();
  return SampleError::kNone;
}

bool SharedFrameEstimator::consistent_with_candidates(const Pair& p) const {
  if (candidates_.empty()) return true;
  // Rigid motions keep distances: the GNSS displacement since the first candidate must match
  // the odometry's, whatever the yaw between the frames.
  const Pair& c = candidates_.front();
  const double d_shared = (p.shared.position() - c.shared.position()).norm();
  const double d_odom = (p.odom.position() - c.odom.position()).norm();
  const double tol = options_.gate_sigma * std::sqrt(p.var_position_m2 + c.var_position_m2) +
                     options_.gate_floor_m;
  return std::abs(d_shared - d_odom) <= tol;
}

void SharedFrameEstimator::fit() {
  const Pair& newest = at(count_ - 1);
  // Weights: the sample's variance plus the odometry drift accumulated since the pair.
  double w_sum = 0.0;
  Vec2 o_bar = Vec2::Zero(), s_bar = Vec2::Zero();
  for (std::size_t i = 0; i < count_; ++i) {
    const Pair& q = at(i);
    const double drift = options_.drift_fraction * (newest.path_m - q.path_m);
    const double w = 1.0 / (q.var_position_m2 + drift * drift);
    w_sum += w;
    o_bar += w * q.odom.position();
    s_bar += w * q.shared.position();
  }
  o_bar /= w_sum;
  s_bar /= w_sum;
  // Procrustes: maximise sum w s'.R o' = A cos + B sin; the yaw's information is hypot(A, B).
  double a = 0.0, b = 0.0, v_sum = 0.0;
  double prior_c = 0.0, prior_s = 0.0;
  for (std::size_t i = 0; i < count_; ++i) {
    const Pair& q = at(i);
    const double drift = options_.drift_fraction * (newest.path_m - q.path_m);
    const double w = 1.0 / (q.var_position_m2 + drift * drift);
    const Vec2 o = q.odom.position() - o_bar, s = q.shared.position() - s_bar;
    a += w * (o.x() * s.x() + o.y() * s.y());
    b += w * (o.x() * s.y() - o.y() * s.x());
    const double yaw_drift = options_.yaw_drift_rad_per_m * (newest.path_m - q.path_m);
    const double v = 1.0 / (q.var_yaw_rad2 + yaw_drift * yaw_drift);
    v_sum += v;
    const double prior = q.shared.yaw_rad - q.odom.yaw_rad;
    prior_c += v * std::cos(prior);
    prior_s += v * std::sin(prior);
  }
  const double info_track = std::hypot(a, b);
  // Linearise around the better-informed of the two answers, then combine them.
  const double yaw_track = std::atan2(b, a);
  const double yaw_prior = std::atan2(prior_s, prior_c);
  const double ref = info_track >= v_sum ? yaw_track : yaw_prior;
  double num = v_sum * Pose2::wrap_angle(yaw_prior - ref);
  if (info_track > 0.0) num += info_track * Pose2::wrap_angle(yaw_track - ref);
  const double info = info_track + v_sum;
  const double yaw = Pose2::wrap_angle(ref + num / info);
  var_yaw_rad2_ = 1.0 / info;
  var_translation_m2_ = 1.0 / w_sum;
  centroid_odom_ = o_bar;

  const double c = std::cos(yaw), s = std::sin(yaw);
  const Vec2 t = s_bar - Vec2(c * o_bar.x() - s * o_bar.y(), s * o_bar.x() + c * o_bar.y());
  SharedFrameEstimate e;
  e.shared_from_odom = {t.x(), t.y(), yaw};
  e.stamp_ns = newest.stamp_ns;
  e.pairs = count_;
  estimate_ = e;
  estimate_->sigma_position_m = sigma_position_at(newest.odom.position());
  estimate_->sigma_yaw_rad = std::sqrt(var_yaw_rad2_);
}

double SharedFrameEstimator::sigma_position_at(const Vec2& odom_position) const {
  if (!estimate_) return std::numeric_limits<double>::infinity();
  const double lever2 = (odom_position - centroid_odom_).squaredNorm();
  return std::sqrt(var_translation_m2_ + lever2 * var_yaw_rad2_);
}

double SharedFrameEstimator::age_s(StampNs now_ns) const {
  if (!estimate_) return std::numeric_limits<double>::infinity();
  return std::max(0.0, seconds_between(estimate_->stamp_ns, now_ns));
}

SharedFrameState SharedFrameEstimator::state(StampNs now_ns) const {
  if (!estimate_) return SharedFrameState::kNone;
  return age_s(now_ns) <= options_.max_age_s ? SharedFrameState::kOk : SharedFrameState::kStale;
}

}  // namespace pfs
