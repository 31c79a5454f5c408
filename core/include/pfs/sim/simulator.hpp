// The scenario simulator: steps simulated time and yields the sensor measurements in stamp
// order, as `pfs sim` publishes them and tests consume them.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "pfs/sensor_data.hpp"
#include "pfs/sim/ground_truth.hpp"
#include "pfs/sim/scenario.hpp"
#include "pfs/sim/scene_geometry.hpp"
#include "pfs/sim/sensor_models.hpp"
#include "pfs/sim/trajectory.hpp"

namespace pfs::sim {

struct SimulatorOptions {
  std::uint64_t seed = 1;          ///< every random draw derives from it
  bool track_coverage = true;      ///< keep the seen-area raster needed for ground truth
  double coverage_resolution_m = 0.2;
};

enum class SimEventKind : std::uint8_t { kEgoMotion = 0, kRadarScan = 1, kDisparityImage = 2 };

/// One measurement. Exactly the pointer matching `kind` is set; it points into the simulator
/// and stays valid until the next call of Simulator::next().
struct SimEvent {
  SimEventKind kind = SimEventKind::kEgoMotion;
  StampNs stamp_ns = 0;
  std::size_t sensor_index = 0;  ///< index into Scenario::radars or ::cameras
  const EgoMotion* ego_motion = nullptr;
  const RadarScan* radar_scan = nullptr;
  const DisparityImage* disparity = nullptr;
};

/// Thread-compatible. Once each sensor has produced one measurement, next() allocates nothing.
class Simulator {
 public:
  /// Validates the scenario (std::invalid_argument on error).
  Simulator(Scenario scenario, const SimulatorOptions& options);

  /// Produces the next measurement; false once every stream has passed the scenario's end.
  /// Ties in stamp go ego-motion first, then radars, then cameras, each by index.
  bool next(SimEvent& event);

  /// Scenario time of the last event [s] (0 before the first).
  double time_s() const { return time_s_; }
  double duration_s() const { return scenario_.duration_s; }
  const Scenario& scenario() const { return scenario_; }
  const EgoTrajectory& trajectory() const { return trajectory_; }
  /// True vehicle state at the last event's time.
  EgoState true_ego_state() const { return trajectory_.state_at(time_s_); }
  /// The world with moving objects at the last event's time.
  const SceneGeometry& geometry() const { return geometry_; }
  /// nullptr when coverage tracking is off.
  const CoverageMap* coverage() const { return coverage_.get(); }

  /// Ground truth at the last event's time (see reachable_free_space). Throws std::logic_error
  /// when coverage tracking is off.
  void ground_truth(const GridGeometry& grid, cv::Mat& mask,
                    const GroundTruthOptions& options) const;
  /// Same with the vehicle's half width from the scenario.
  void ground_truth(const GridGeometry& grid, cv::Mat& mask) const;

 private:
  StampNs stamp_at(double t_s) const;

  Scenario scenario_;
  EgoTrajectory trajectory_;
  SceneGeometry geometry_;
  std::unique_ptr<CoverageMap> coverage_;
  EgoMotionModel ego_model_;
  std::vector<RadarModel> radar_models_;
  std::vector<StereoModel> stereo_models_;
  EgoMotion ego_out_;
  std::vector<RadarScan> radar_out_;
  std::vector<DisparityImage> stereo_out_;
  // Next stamp (relative to the start, ns) per stream: [ego, radars..., cameras...].
  std::vector<std::int64_t> next_rel_ns_;
  std::int64_t end_rel_ns_ = 0;
  double time_s_ = 0.0;
};

}  // namespace pfs::sim
