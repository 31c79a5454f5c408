// Ego-motion integration: speed and yaw-rate samples -> vehicle pose in the world (odometry)
// frame with the constant-turn-rate-and-velocity (CTRV) model, integrated on exact arcs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "pfs/mapping/sample_validation.hpp"
#include "pfs/sensor_data.hpp"
#include "pfs/types.hpp"

namespace pfs {

/// Which rates drive the arc between two consecutive samples k-1 and k.
enum class EgoIntervalRule : std::uint8_t {
  kMean = 0,   ///< mean of both samples' speed and yaw rate (second order for smooth signals)
  kHoldNewer,  ///< sample k's rates over (t_{k-1}, t_k] (odometry that reports the last period)
};

struct EgoMotionOptions {
  std::size_t history_size_samples = 1024;  ///< bounded history (1024 = ~10 s at 100 Hz)
  double max_gap_s = 0.5;        ///< a larger gap is reported and not integrated
  /// A forward gap up to this restarts the history at once (the source was silent, kStampGap).
  /// A larger jump, or any stamp before the history's newest, is believed only when
  /// restart_confirm_samples consecutive samples continue it (each within max_gap_s of the
  /// last): until then each is kStampJump / kStampBackwards and the history goes on, so one
  /// sample stamped in 2037 cannot replace it. A looped replay or a restarted source confirms
  /// itself within those samples. Must be >= max_gap_s (equal: every restart is confirmed).
  double max_jump_s = 2.0;
  /// Consecutive consistent samples that confirm a jump or a step back as a restart of the
  /// source; 1 = the first one does (no protection).
  std::size_t restart_confirm_samples = 5;
  double max_future_s = 0.05;    ///< tolerance for stamps ahead of the caller's clock
  /// A query up to this far after the newest sample is answered by CTRV extrapolation with that
  /// sample's rates, so a measurement need not wait for the next ego-motion sample (one period,
  /// 10 ms at 100 Hz, of latency). Farther: kStampAfterEgoMotion. 0 = never extrapolate.
  double max_extrapolation_s = 0.05;
  EgoIntervalRule interval_rule = EgoIntervalRule::kMean;
  double max_speed_mps = 100.0;      ///< |speed| above: sample rejected
  double max_yaw_rate_radps = 10.0;  ///< |yaw rate| above: sample rejected

  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// Speed and yaw rate in effect at a stamp (for Doppler compensation).
struct EgoRates {
  double speed_mps = 0.0;
  double yaw_rate_radps = 0.0;
};

/// A pose query's answer.
struct EgoPoseResult {
  SampleError error = SampleError::kNone;  ///< kNone, kNoEgoMotion, kStampBeforeHistory,
                                           ///< kStampAfterEgoMotion
  Pose2 pose_in_world;
  EgoRates rates;
  /// > 0: the stamp was this far after the newest sample and the pose is extrapolated.
  double extrapolated_s = 0.0;
  bool ok() const { return error == SampleError::kNone; }
};

/// (to - from) in seconds, exact in the difference and free of signed overflow for any two
/// stamps (outside input may carry any int64).
inline double seconds_between(StampNs from, StampNs to) {
  const auto ufrom = static_cast<std::uint64_t>(from), uto = static_cast<std::uint64_t>(to);
  return to >= from ? static_cast<double>(uto - ufrom) * 1e-9
                    : -static_cast<double>(ufrom - uto) * 1e-9;
}

/// Exact CTRV arc: the pose reached from `start` after `dt_s` at constant speed and yaw rate.
/// Uses the sinc form, so it is exact and stable for yaw rates down to zero.
Pose2 integrate_ctrv(const Pose2& start, double speed_mps, double yaw_rate_radps, double dt_s);

/// Ring buffer of integrated poses. Samples must arrive in stamp order; a sample that goes
/// backwards, comes from the future or follows a gap is reported, not integrated. After a gap the
/// integration restarts from the last pose (no motion is invented across the gap) and the
/// history before the gap is dropped, so no query interpolates across it. A jump beyond
/// max_jump_s or a step back restarts the history only once restart_confirm_samples consecutive
/// samples agree with it (EgoMotionOptions::max_jump_s); then, too, from the last pose.
/// Allocates only in the constructor. Thread-compatible.
class EgoMotionBuffer {
 public:
  explicit EgoMotionBuffer(const EgoMotionOptions& options, const Pose2& start_pose = {});

  /// Adds one sample. `now_ns` is the caller's clock for the future check (none: no check).
  /// Returns kNone when integrated, else the reason it was not (the history is unchanged, except
  /// for kStampGap: the history restarted, at this sample after a gap, or at the first of the
  /// samples that confirmed a jump or a step back). kStampJump and kStampBackwards samples are
  /// kept aside as a possible restart until a sample continues the history instead.
  SampleError add(const EgoMotion& sample, std::optional<StampNs> now_ns = std::nullopt);

  /// The pose at any stamp within the history, interpolated on the CTRV arc; up to
  /// options().max_extrapolation_s after the newest sample, extrapolated on the arc of the
  /// newest sample's speed and yaw rate (they are what is in effect now).
  EgoPoseResult pose_at(StampNs stamp_ns) const;

  /// True when pose_at(stamp_ns) can be answered now (inside the history or the horizon).
  bool covers(StampNs stamp_ns) const;

  bool empty() const { return count_ == 0; }
  std::size_t size() const { return count_; }
  StampNs oldest_stamp_ns() const;
  StampNs latest_stamp_ns() const;
  Pose2 latest_pose() const;
  const EgoMotionOptions& options() const { return options_; }

  /// Forgets the history, keeps the latest pose as the start of the next sample.
  void reset();

 private:
  struct Entry {
    StampNs stamp_ns = 0;
    Pose2 pose;
    double speed_mps = 0.0;
    double yaw_rate_radps = 0.0;
  };
  const Entry& at(std::size_t i) const;  ///< i = 0 oldest
  /// stamp_ns - latest within [0, horizon]: compared in whole nanoseconds so a horizon of
  /// 0.03 s admits exactly 30'000'000 ns (0.03 * 1e9 is not exact in double).
  bool within_horizon(StampNs latest_ns, StampNs stamp_ns) const;
  EgoRates interval_rates(const Entry& older, const Entry& newer) const;
  void push(const Entry& e);
  /// A sample that neither continues the history nor follows a short gap: it starts or extends
  /// the candidate restart, which replaces the history once it is long enough.
  SampleError add_candidate(const Entry& e, SampleError reason);

  EgoMotionOptions options_;
  std::vector<Entry> ring_;
  std::size_t head_ = 0;  ///< index of the oldest entry
  std::size_t count_ = 0;
  Pose2 restart_pose_;
  std::vector<Entry> candidate_;  ///< consecutive samples of a possible restart (rates, stamps)
  std::size_t candidate_count_ = 0;
  std::uint64_t max_extrapolation_ns_ = 0;
};

}  // namespace pfs
