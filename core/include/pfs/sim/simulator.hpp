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

enum class SimEventKind : std::uint8_t {
  kEgoMotion = 0,
  kRadarScan = 1,
  kDisparityImage = 2,
  kGlobalPose = 3,  ///< only when the vehicle's GlobalPoseSimOptions::enabled
};

/// One measurement. Exactly the pointer matching `kind` is set; it points into the simulator
/// and stays valid until the next call of Simulator::next().
struct SimEvent {
  SimEventKind kind = SimEventKind::kEgoMotion;
  StampNs stamp_ns = 0;
  std::size_t sensor_index = 0;  ///< index into Scenario::radars or ::cameras
  const EgoMotion* ego_motion = nullptr;
  const RadarScan* radar_scan = nullptr;
  const DisparityImage* disparity = nullptr;
  const GlobalPose* global_pose = nullptr;  ///< in the world frame = the shared ENU frame
};

/// Thread-compatible. Once each sensor has produced one measurement, next() allocates nothing.
/// A grid window in the world frame (frame_in_world = identity) covering [min, max] at
/// `resolution_m` (cells rounded up). Throws std::invalid_argument for an empty or huge window.
GridGeometry world_grid(const Vec2& min_corner_m, const Vec2& max_corner_m, double resolution_m);

class Simulator {
 public:
  /// Simulates vehicle `vehicle_index` of the scene (see Scenario): its trajectory, its sensors,
  /// the other vehicles as moving boxes in its geometry. Vehicle 0 draws from options.seed as a
  /// single-vehicle scene always has; vehicle k > 0 from a seed derived from it and k. Validates
  /// the scenario (std::invalid_argument on error; std::out_of_range for a bad vehicle_index).
  Simulator(Scenario scenario, const SimulatorOptions& options, std::size_t vehicle_index = 0);

  /// Produces the next measurement; false once every stream has passed the scenario's end.
  /// Ties in stamp go ego-motion first, then radars, then cameras, each by index, then the
  /// global pose.
  bool next(SimEvent& event);

  /// Scenario time of the last event [s] (0 before the first).
  double time_s() const { return time_s_; }
  double duration_s() const { return scenario_.duration_s; }
  /// The scene as this vehicle sees it: its top-level ego fields are this vehicle's.
  const Scenario& scenario() const { return scenario_; }
  std::size_t vehicle_index() const { return vehicle_index_; }
  /// Mover index (SceneGeometry, RayHit::mover) of vehicle k's box; -1 for this vehicle itself.
  int mover_of_vehicle(std::size_t k) const;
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
  /// Same with the vehicle's half width from the scenario. With a grid whose frame_in_world is
  /// the identity (world_grid), the mask is in the world frame = the shared frame, so masks of
  /// different vehicles on the same grid can be intersected and united directly.
  void ground_truth(const GridGeometry& grid, cv::Mat& mask) const;

 private:
  StampNs stamp_at(double t_s) const;

  Scenario scenario_;
  std::size_t vehicle_index_ = 0;
  EgoTrajectory trajectory_;
  SceneGeometry geometry_;
  std::unique_ptr<CoverageMap> coverage_;
  EgoMotionModel ego_model_;
  std::vector<RadarModel> radar_models_;
  std::vector<StereoModel> stereo_models_;
  GlobalPoseModel global_pose_model_;
  EgoMotion ego_out_;
  GlobalPose global_pose_out_;
  std::vector<RadarScan> radar_out_;
  std::vector<DisparityImage> stereo_out_;
  // Next stamp (relative to the start, ns) per stream: [ego, radars..., cameras..., gnss?].
  std::vector<std::int64_t> next_rel_ns_;
  std::int64_t end_rel_ns_ = 0;
  double time_s_ = 0.0;
};

}  // namespace pfs::sim
