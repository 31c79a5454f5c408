#include "pfs/sim/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pfs::sim {

namespace {
constexpr double kIntegrationStepS = 0.001;
constexpr int kStepsPerSample = 5;  // samples every 5 ms: interpolation error << 1 mm
constexpr double kSampleStepS = kIntegrationStepS * kStepsPerSample;
constexpr double kMaxDurationS = 3600.0;
}  // namespace

EgoTrajectory::EgoTrajectory(const EgoTrajectorySpec& spec) : spec_(spec) {
  if (!is_finite(spec.start_pose_in_world) || !std::isfinite(spec.initial_speed_mps) ||
      spec.initial_speed_mps < 0.0)
    throw std::invalid_argument("ego: start pose and initial speed must be finite, speed >= 0");
  if (spec.segments.empty()) throw std::invalid_argument("ego.profile: needs at least one segment");
  double t = 0.0, v = spec.initial_speed_mps;
  for (std::size_t i = 0; i < spec.segments.size(); ++i) {
    const auto& s = spec.segments[i];
    const std::string where = "ego.profile[" + std::to_string(i) + "]";
    if (!std::isfinite(s.duration_s) || s.duration_s <= 0.0)
      throw std::invalid_argument(where + ".duration_s: must be finite and > 0");
    if (!std::isfinite(s.speed_mps) || s.speed_mps < 0.0)
      throw std::invalid_argument(where + ".speed_mps: must be finite and >= 0");
    if (!std::isfinite(s.yaw_rate_radps))
      throw std::invalid_argument(where + ".yaw_rate: must be finite");
    segment_start_s_.push_back(t);
    segment_start_speed_mps_.push_back(v);
    t += s.duration_s;
    v = s.speed_mps;
  }
  duration_s_ = t;
  if (duration_s_ > kMaxDurationS) throw std::invalid_argument("ego.profile: longer than one hour");

  const auto n_samples = static_cast<std::size_t>(std::ceil(duration_s_ / kSampleStepS)) + 1;
  samples_.reserve(n_samples);
  Sample cur{spec.start_pose_in_world.x_m, spec.start_pose_in_world.y_m,
             spec.start_pose_in_world.yaw_rad};
  samples_.push_back(cur);
  min_m_ = max_m_ = Vec2(cur.x_m, cur.y_m);
  std::size_t seg = 0;
  for (std::size_t k = 1; k < n_samples; ++k) {
    for (int j = 0; j < kStepsPerSample; ++j) {
      // Midpoint rule: speed and yaw at the middle of the 1 ms step.
      const double t_mid = ((static_cast<double>(k - 1) * kStepsPerSample + j) + 0.5) * kIntegrationStepS;
      while (seg + 1 < spec.segments.size() && t_mid >= segment_start_s_[seg + 1]) ++seg;
      double speed = 0.0, yaw_rate = 0.0;
      if (t_mid < duration_s_) {
        const auto& s = spec.segments[seg];
        const double f = (t_mid - segment_start_s_[seg]) / s.duration_s;
        speed = segment_start_speed_mps_[seg] + f * (s.speed_mps - segment_start_speed_mps_[seg]);
        yaw_rate = s.yaw_rate_radps;
      }
      const double yaw_mid = cur.yaw_rad + 0.5 * yaw_rate * kIntegrationStepS;
      cur.x_m += speed * std::cos(yaw_mid) * kIntegrationStepS;
      cur.y_m += speed * std::sin(yaw_mid) * kIntegrationStepS;
      cur.yaw_rad += yaw_rate * kIntegrationStepS;
    }
    samples_.push_back(cur);
    min_m_ = min_m_.cwiseMin(Vec2(cur.x_m, cur.y_m));
    max_m_ = max_m_.cwiseMax(Vec2(cur.x_m, cur.y_m));
  }
}

EgoState EgoTrajectory::state_at(double t_s) const {
  EgoState st;
  if (!(t_s > 0.0)) t_s = 0.0;
  const bool after_end = t_s > duration_s_;
  if (after_end) t_s = duration_s_;
  const double fk = t_s / kSampleStepS;
  auto k = static_cast<std::size_t>(fk);
  if (k + 1 >= samples_.size()) k = samples_.size() - 2;
  const double f = std::clamp(fk - static_cast<double>(k), 0.0, 1.0);
  const Sample& a = samples_[k];
  const Sample& b = samples_[k + 1];
  st.pose_in_world = Pose2{a.x_m + f * (b.x_m - a.x_m), a.y_m + f * (b.y_m - a.y_m),
                           Pose2::wrap_angle(a.yaw_rad + f * (b.yaw_rad - a.yaw_rad))};
  if (after_end) return st;  // stands still
  const auto it = std::upper_bound(segment_start_s_.begin(), segment_start_s_.end(), t_s);
  const auto seg = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, it - segment_start_s_.begin() - 1));
  const auto& s = spec_.segments[seg];
  const double v0 = segment_start_speed_mps_[seg];
  const double fr = (t_s - segment_start_s_[seg]) / s.duration_s;
  st.speed_mps = v0 + fr * (s.speed_mps - v0);
  st.yaw_rate_radps = s.yaw_rate_radps;
  st.acceleration_mps2 = (s.speed_mps - v0) / s.duration_s;
  return st;
}

}  // namespace pfs::sim
