#include "pfs/sim/simulator.hpp"

#include <cmath>
#include <stdexcept>

namespace pfs::sim {

namespace {

const Scenario& validated(const Scenario& s) {
  validate(s);
  return s;
}

// Seed streams: 0 ego-motion, 1.. radars, 1001.. cameras (independent of each other's count).
constexpr std::uint64_t kRadarStream = 1;
constexpr std::uint64_t kCameraStream = 1001;

std::unique_ptr<CoverageMap> make_coverage(const Scenario& sc, const EgoTrajectory& traj,
                                           const SimulatorOptions& opt) {
  if (!opt.track_coverage) return nullptr;
  double reach_m = sc.vehicle.length_m + 2.0;
  for (const auto& r : sc.radars)
    reach_m = std::max(reach_m, r.range_max_m + std::hypot(r.mounting.x_m, r.mounting.y_m));
  for (const auto& c : sc.cameras)
    reach_m = std::max(reach_m, c.max_range_m * 1.5 + std::hypot(c.mounting.x_m, c.mounting.y_m));
  const auto [lo, hi] = traj.bounds();
  const Vec2 margin(reach_m + 1.0, reach_m + 1.0);
  return std::make_unique<CoverageMap>(lo - margin, hi + margin, opt.coverage_resolution_m);
}

}  // namespace

Simulator::Simulator(Scenario scenario, const SimulatorOptions& options)
    : scenario_(validated(scenario)),
      trajectory_(scenario_.ego),
      geometry_(scenario_.world),
      coverage_(make_coverage(scenario_, trajectory_, options)),
      ego_model_(scenario_.ego_motion, SimRandom::derive_seed(options.seed, 0)) {
  for (std::size_t i = 0; i < scenario_.radars.size(); ++i)
    radar_models_.emplace_back(scenario_.radars[i], SimRandom::derive_seed(options.seed, kRadarStream + i));
  for (std::size_t i = 0; i < scenario_.cameras.size(); ++i)
    stereo_models_.emplace_back(scenario_.cameras[i], SimRandom::derive_seed(options.seed, kCameraStream + i));
  radar_out_.resize(radar_models_.size());
  stereo_out_.resize(stereo_models_.size());
  next_rel_ns_.push_back(scenario_.ego_motion.phase_ns);
  for (const auto& r : scenario_.radars) next_rel_ns_.push_back(r.phase_ns);
  for (const auto& c : scenario_.cameras) next_rel_ns_.push_back(c.phase_ns);
  end_rel_ns_ = static_cast<std::int64_t>(std::llround(scenario_.duration_s * 1e9));
}

StampNs Simulator::stamp_at(double t_s) const {
  return scenario_.start_stamp_ns + static_cast<StampNs>(std::llround(t_s * 1e9));
}

bool Simulator::next(SimEvent& event) {
  std::size_t k = 0;
  for (std::size_t i = 1; i < next_rel_ns_.size(); ++i)
    if (next_rel_ns_[i] < next_rel_ns_[k]) k = i;  // strict: ties keep the earlier stream
  const std::int64_t rel_ns = next_rel_ns_[k];
  if (rel_ns > end_rel_ns_) return false;
  time_s_ = static_cast<double>(rel_ns) * 1e-9;
  const StampNs stamp_ns = scenario_.start_stamp_ns + rel_ns;
  const EgoState ego = trajectory_.state_at(time_s_);
  event = SimEvent{};
  event.stamp_ns = stamp_ns;
  if (k == 0) {
    ego_model_.simulate(ego, stamp_ns, ego_out_);
    event.kind = SimEventKind::kEgoMotion;
    event.ego_motion = &ego_out_;
    next_rel_ns_[k] += scenario_.ego_motion.period_ns;
    return true;
  }
  geometry_.set_time(time_s_);
  if (k <= radar_models_.size()) {
    const std::size_t i = k - 1;
    radar_models_[i].simulate(geometry_, ego, stamp_ns, radar_out_[i], coverage_.get());
    event.kind = SimEventKind::kRadarScan;
    event.sensor_index = i;
    event.radar_scan = &radar_out_[i];
    next_rel_ns_[k] += scenario_.radars[i].period_ns;
    return true;
  }
  const std::size_t i = k - 1 - radar_models_.size();
  stereo_models_[i].simulate(geometry_, ego, stamp_ns, stereo_out_[i], coverage_.get());
  event.kind = SimEventKind::kDisparityImage;
  event.sensor_index = i;
  event.disparity = &stereo_out_[i];
  next_rel_ns_[k] += scenario_.cameras[i].period_ns;
  return true;
}

void Simulator::ground_truth(const GridGeometry& grid, cv::Mat& mask,
                             const GroundTruthOptions& options) const {
  if (!coverage_) throw std::logic_error("Simulator::ground_truth: coverage tracking is off");
  SceneGeometry at_t = geometry_;
  at_t.set_time(time_s_);  // movers may be stale after an ego-motion event
  reachable_free_space(at_t, *coverage_, trajectory_.state_at(time_s_).pose_in_world, scenario_.vehicle,
                       options, grid, mask);
}

void Simulator::ground_truth(const GridGeometry& grid, cv::Mat& mask) const {
  GroundTruthOptions options;
  options.vehicle_half_width_m = 0.5 * scenario_.vehicle.width_m;
  ground_truth(grid, mask, options);
}

}  // namespace pfs::sim
