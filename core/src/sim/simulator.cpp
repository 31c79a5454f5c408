#include "pfs/sim/simulator.hpp"

#include <cmath>
#include <stdexcept>

namespace pfs::sim {

namespace {

Scenario validated(const Scenario& s, std::size_t k) {
  validate(s);
  return as_seen_by(s, k);  // std::out_of_range for a bad index
}

// Seed streams: 0 ego-motion, 1.. radars, 1001.. cameras, 2001 global pose (independent of each
// other's count); vehicle k > 0 draws from sub-stream 10000 + k of the seed.
constexpr std::uint64_t kRadarStream = 1;
constexpr std::uint64_t kCameraStream = 1001;
constexpr std::uint64_t kGlobalPoseStream = 2001;
constexpr std::uint64_t kVehicleStream = 10000;

std::uint64_t vehicle_seed(std::uint64_t seed, std::size_t k) {
  return k == 0 ? seed : SimRandom::derive_seed(seed, kVehicleStream + k);
}

std::vector<VehicleBody> other_vehicles(const Scenario& sc, std::size_t self) {
  std::vector<VehicleBody> out;
  for (std::size_t k = 0; k < sc.vehicles.size(); ++k) {
    if (k == self) continue;
    const VehicleSpec& v = sc.vehicles[k];
    out.push_back({std::make_shared<const EgoTrajectory>(v.trajectory), v.footprint, v.body_height_m,
                   v.rcs_dbsm, k});
  }
  return out;
}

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

Simulator::Simulator(Scenario scenario, const SimulatorOptions& options, std::size_t vehicle_index)
    : scenario_(validated(scenario, vehicle_index)),
      vehicle_index_(vehicle_index),
      trajectory_(scenario_.ego),
      geometry_(scenario_.world, other_vehicles(scenario_, vehicle_index)),
      coverage_(make_coverage(scenario_, trajectory_, options)),
      ego_model_(scenario_.ego_motion, SimRandom::derive_seed(vehicle_seed(options.seed, vehicle_index), 0)),
      global_pose_model_(scenario_.global_pose,
                         SimRandom::derive_seed(vehicle_seed(options.seed, vehicle_index), kGlobalPoseStream)) {
  const std::uint64_t seed = vehicle_seed(options.seed, vehicle_index);
  for (std::size_t i = 0; i < scenario_.radars.size(); ++i)
    radar_models_.emplace_back(scenario_.radars[i], SimRandom::derive_seed(seed, kRadarStream + i));
  for (std::size_t i = 0; i < scenario_.cameras.size(); ++i)
    stereo_models_.emplace_back(scenario_.cameras[i], SimRandom::derive_seed(seed, kCameraStream + i));
  radar_out_.resize(radar_models_.size());
  stereo_out_.resize(stereo_models_.size());
  next_rel_ns_.push_back(scenario_.ego_motion.phase_ns);
  for (const auto& r : scenario_.radars) next_rel_ns_.push_back(r.phase_ns);
  for (const auto& c : scenario_.cameras) next_rel_ns_.push_back(c.phase_ns);
  if (scenario_.global_pose.enabled) next_rel_ns_.push_back(scenario_.global_pose.phase_ns);
  end_rel_ns_ = static_cast<std::int64_t>(std::llround(scenario_.duration_s * 1e9));
}

int Simulator::mover_of_vehicle(std::size_t k) const {
  const auto& bodies = geometry_.vehicles();
  for (std::size_t i = 0; i < bodies.size(); ++i)
    if (bodies[i].vehicle_index == k) return geometry_.vehicle_mover(i);
  return -1;
}

GridGeometry world_grid(const Vec2& min_corner_m, const Vec2& max_corner_m, double resolution_m) {
  if (!(resolution_m > 0.0) || !min_corner_m.allFinite() || !max_corner_m.allFinite() ||
      !(max_corner_m.x() > min_corner_m.x() && max_corner_m.y() > min_corner_m.y()))
    throw std::invalid_argument("world_grid: needs a non-empty finite window and a resolution > 0");
  const double w = std::ceil((max_corner_m.x() - min_corner_m.x()) / resolution_m);
  const double h = std::ceil((max_corner_m.y() - min_corner_m.y()) / resolution_m);
  if (w * h > static_cast<double>(1 << 26)) throw std::invalid_argument("world_grid: more than 2^26 cells");
  GridGeometry g;
  g.width = static_cast<int>(w);
  g.height = static_cast<int>(h);
  g.resolution_m = resolution_m;
  g.origin_m = min_corner_m;
  return g;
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
  if (k == 1 + radar_models_.size() + stereo_models_.size()) {
    global_pose_model_.simulate(ego, stamp_ns, global_pose_out_);
    event.kind = SimEventKind::kGlobalPose;
    event.global_pose = &global_pose_out_;
    next_rel_ns_[k] += scenario_.global_pose.period_ns;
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
