#include "pfs/mapping/ego_motion.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace pfs {

namespace {
void require(bool ok, const char* field, const char* what) {
  if (!ok) throw std::invalid_argument(std::string(field) + ": " + what);
}
}  // namespace

void EgoMotionOptions::validate() const {
  require(history_size_samples >= 2, "history_size_samples", "must be >= 2");
  require(history_size_samples <= 1'000'000, "history_size_samples", "must be <= 1000000");
  require(std::isfinite(max_gap_s) && max_gap_s > 0.0, "max_gap_s", "must be > 0");
  require(std::isfinite(max_jump_s) && max_jump_s >= max_gap_s, "max_jump_s",
          "must be >= max_gap_s");
  require(restart_confirm_samples >= 1 && restart_confirm_samples <= history_size_samples,
          "restart_confirm_samples", "must be in [1, history_size_samples]");
  require(std::isfinite(max_future_s) && max_future_s >= 0.0, "max_future_s", "must be >= 0");
  // A longer horizon would turn a lost ego-motion stream into invented motion; one second is
  // already far beyond what a 100 Hz source needs.
  require(std::isfinite(max_extrapolation_s) && max_extrapolation_s >= 0.0 &&
              max_extrapolation_s <= 1.0,
          "max_extrapolation_s", "must be in [0, 1]");
  require(interval_rule == EgoIntervalRule::kMean || interval_rule == EgoIntervalRule::kHoldNewer,
          "interval_rule", "unknown value");
  require(std::isfinite(max_speed_mps) && max_speed_mps > 0.0, "max_speed_mps", "must be > 0");
  require(std::isfinite(max_yaw_rate_radps) && max_yaw_rate_radps > 0.0, "max_yaw_rate_radps",
          "must be > 0");
}

Pose2 integrate_ctrv(const Pose2& start, double speed_mps, double yaw_rate_radps, double dt_s) {
  // Exact arc: chord length = v dt sinc(phi/2), along the mean heading theta + phi/2. Written
  // with sinc instead of v/w (sin(theta + phi) - sin(theta)) so w -> 0 needs no special case.
  const double phi = yaw_rate_radps * dt_s;
  const double half = 0.5 * phi;
  const double sinc = std::abs(half) < 1e-4 ? 1.0 - half * half / 6.0 : std::sin(half) / half;
  const double chord = speed_mps * dt_s * sinc;
  const double heading = start.yaw_rad + half;
  return {start.x_m + chord * std::cos(heading), start.y_m + chord * std::sin(heading),
          Pose2::wrap_angle(start.yaw_rad + phi)};
}

EgoMotionBuffer::EgoMotionBuffer(const EgoMotionOptions& options, const Pose2& start_pose)
    : options_(options), restart_pose_(start_pose) {
  options_.validate();
  if (!is_finite(start_pose)) throw std::invalid_argument("start_pose: must be finite");
  ring_.resize(options_.history_size_samples);
  candidate_.resize(options_.restart_confirm_samples);
  max_extrapolation_ns_ = static_cast<std::uint64_t>(std::llround(options_.max_extrapolation_s * 1e9));
}

bool EgoMotionBuffer::within_horizon(StampNs latest_ns, StampNs stamp_ns) const {
  return stamp_ns >= latest_ns && static_cast<std::uint64_t>(stamp_ns) -
                                          static_cast<std::uint64_t>(latest_ns) <=
                                      max_extrapolation_ns_;
}

const EgoMotionBuffer::Entry& EgoMotionBuffer::at(std::size_t i) const {
  return ring_[(head_ + i) % ring_.size()];
}

void EgoMotionBuffer::push(const Entry& e) {
  if (count_ < ring_.size()) {
    ring_[(head_ + count_) % ring_.size()] = e;
    ++count_;
  } else {
    ring_[head_] = e;  // overwrite the oldest
    head_ = (head_ + 1) % ring_.size();
  }
}

EgoRates EgoMotionBuffer::interval_rates(const Entry& older, const Entry& newer) const {
  if (options_.interval_rule == EgoIntervalRule::kHoldNewer) {
    return {newer.speed_mps, newer.yaw_rate_radps};
  }
  return {0.5 * (older.speed_mps + newer.speed_mps),
          0.5 * (older.yaw_rate_radps + newer.yaw_rate_radps)};
}

StampNs EgoMotionBuffer::oldest_stamp_ns() const { return count_ ? at(0).stamp_ns : 0; }
StampNs EgoMotionBuffer::latest_stamp_ns() const { return count_ ? at(count_ - 1).stamp_ns : 0; }
Pose2 EgoMotionBuffer::latest_pose() const { return count_ ? at(count_ - 1).pose : restart_pose_; }

void EgoMotionBuffer::reset() {
  restart_pose_ = latest_pose();
  head_ = 0;
  count_ = 0;
  candidate_count_ = 0;
}

SampleError EgoMotionBuffer::add_candidate(const Entry& e, SampleError reason) {
  bool continues = false;
  if (candidate_count_ > 0) {
    const StampNs prev = candidate_[candidate_count_ - 1].stamp_ns;
    continues = e.stamp_ns > prev && seconds_between(prev, e.stamp_ns) <= options_.max_gap_s;
  }
  if (!continues) candidate_count_ = 0;  // a new possible restart begins here
  candidate_[candidate_count_++] = e;
  if (candidate_count_ < candidate_.size()) return reason;
  // Confirmed: the source restarted (a looped replay, a rebooted clock). The history restarts
  // from the last pose with the candidate's samples, integrated as if they had come in order.
  const std::size_t n = candidate_count_;
  reset();
  Entry first = candidate_[0];
  first.pose = restart_pose_;
  push(first);
  for (std::size_t i = 1; i < n; ++i) {
    const Entry& last = at(count_ - 1);
    Entry next = candidate_[i];
    const EgoRates r = interval_rates(last, next);
    next.pose = integrate_ctrv(last.pose, r.speed_mps, r.yaw_rate_radps,
                               seconds_between(last.stamp_ns, next.stamp_ns));
    push(next);
  }
  return SampleError::kStampGap;
}

SampleError EgoMotionBuffer::add(const EgoMotion& sample, std::optional<StampNs> now_ns) {
  const SampleError e = validate_ego_motion(sample, options_.max_speed_mps, options_.max_yaw_rate_radps);
  if (e != SampleError::kNone) return e;
  if (now_ns.has_value() &&
      seconds_between(*now_ns, sample.stamp_ns) > options_.max_future_s) {
    return SampleError::kStampInFuture;
  }
  Entry entry{sample.stamp_ns, restart_pose_, sample.speed_mps, sample.yaw_rate_radps};
  if (count_ == 0) {
    push(entry);
    return SampleError::kNone;
  }
  const Entry& last = at(count_ - 1);
  // A stamp before the newest, or a jump no dropout explains, is one sample's word against the
  // whole history: it restarts the history only when the samples after it agree.
  if (sample.stamp_ns <= last.stamp_ns) return add_candidate(entry, SampleError::kStampBackwards);
  const double dt_s = seconds_between(last.stamp_ns, sample.stamp_ns);
  if (dt_s > options_.max_jump_s) return add_candidate(entry, SampleError::kStampJump);
  candidate_count_ = 0;  // the history goes on: what was kept aside was an outlier
  if (dt_s > options_.max_gap_s) {
    // Motion during the gap is unknown: restart from the last pose, drop the old history so
    // no query interpolates across the gap.
    entry.pose = last.pose;
    reset();
    push(entry);
    return SampleError::kStampGap;
  }
  const EgoRates r = interval_rates(last, entry);
  entry.pose = integrate_ctrv(last.pose, r.speed_mps, r.yaw_rate_radps, dt_s);
  push(entry);
  return SampleError::kNone;
}

bool EgoMotionBuffer::covers(StampNs stamp_ns) const {
  if (count_ == 0 || stamp_ns < at(0).stamp_ns) return false;
  const StampNs latest = at(count_ - 1).stamp_ns;
  return stamp_ns <= latest || within_horizon(latest, stamp_ns);
}

EgoPoseResult EgoMotionBuffer::pose_at(StampNs stamp_ns) const {
  EgoPoseResult result;
  if (count_ == 0) {
    result.error = SampleError::kNoEgoMotion;
    return result;
  }
  if (stamp_ns < at(0).stamp_ns) {
    result.error = SampleError::kStampBeforeHistory;
    return result;
  }
  const Entry& latest = at(count_ - 1);
  if (stamp_ns > latest.stamp_ns) {
    if (!within_horizon(latest.stamp_ns, stamp_ns)) {
      result.error = SampleError::kStampAfterEgoMotion;
      return result;
    }
    const double ahead_s = seconds_between(latest.stamp_ns, stamp_ns);
    // The newest sample's own rates, not the interval rule's mean: no newer sample exists to
    // average with, and these are the rates the vehicle reported last.
    result.rates = {latest.speed_mps, latest.yaw_rate_radps};
    result.pose_in_world =
        integrate_ctrv(latest.pose, latest.speed_mps, latest.yaw_rate_radps, ahead_s);
    result.extrapolated_s = ahead_s;
    return result;
  }
  // First entry with stamp >= stamp_ns.
  std::size_t lo = 0, hi = count_ - 1;
  while (lo < hi) {
    const std::size_t mid = (lo + hi) / 2;
    if (at(mid).stamp_ns < stamp_ns) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  const Entry& newer = at(lo);
  if (lo == 0) {
    result.pose_in_world = newer.pose;
    result.rates = {newer.speed_mps, newer.yaw_rate_radps};
    return result;
  }
  const Entry& older = at(lo - 1);
  result.rates = interval_rates(older, newer);
  if (newer.stamp_ns == stamp_ns) {
    result.pose_in_world = newer.pose;
  } else {
    const double dt_s = seconds_between(older.stamp_ns, stamp_ns);
    result.pose_in_world = integrate_ctrv(older.pose, result.rates.speed_mps,
                                          result.rates.yaw_rate_radps, dt_s);
  }
  return result;
}

}  // namespace pfs
