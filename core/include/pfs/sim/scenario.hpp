// A complete simulation scene: world, ego trajectory, sensors. service/ builds it from YAML
// (pfsd/scenario_loader.hpp); tests build it in code.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "pfs/sim/sensor_options.hpp"
#include "pfs/sim/trajectory.hpp"
#include "pfs/sim/world.hpp"

namespace pfs::sim {

/// One vehicle of a scene: what it drives and what it carries.
struct VehicleSpec {
  std::string name = "ego";
  std::uint32_t vehicle_id = 1;  ///< its V2V station id; unique in a scene
  EgoTrajectorySpec trajectory;
  VehicleFootprint footprint;
  double body_height_m = 1.5;  ///< how the others' sensors see it (a box of this height)
  double rcs_dbsm = 10.0;
  EgoMotionSimOptions ego_motion;
  std::vector<RadarSimOptions> radars;
  std::vector<StereoSimOptions> cameras;
  GlobalPoseSimOptions global_pose;
};

/// WGS84 position of the world frame's origin: the world frame is the shared ENU frame (x east,
/// y north) around it, so that pfsd's shared-frame configuration can name the same origin.
struct GeodeticOrigin {
  double latitude_deg = 0.0;
  double longitude_deg = 0.0;
  double altitude_m = 0.0;
};

/// A scene. The top-level ego fields (vehicle_name .. global_pose) describe the simulated
/// vehicle. A multi-vehicle scene lists every vehicle in `vehicles`, vehicle 0 first (the ego of
/// single-vehicle tools); its top-level ego fields are then vehicle 0's (as_seen_by(s, 0)) and
/// Simulator(s, options, k) replaces them with vehicle k's. A scenario with an empty `vehicles`
/// is one vehicle, the top-level one.
struct Scenario {
  std::string name;
  std::string description;
  double duration_s = 30.0;       ///< simulated time; after the ego profile ends the car stands
  StampNs start_stamp_ns = 0;     ///< stamp of t = 0
  World world;
  std::string vehicle_name = "ego";
  std::uint32_t vehicle_id = 1;
  EgoTrajectorySpec ego;
  VehicleFootprint vehicle;
  EgoMotionSimOptions ego_motion;
  std::vector<RadarSimOptions> radars;
  std::vector<StereoSimOptions> cameras;
  GlobalPoseSimOptions global_pose;
  double body_height_m = 1.5;
  double rcs_dbsm = 10.0;
  std::vector<VehicleSpec> vehicles;  ///< empty: a single-vehicle scene
  std::optional<GeodeticOrigin> shared_frame_origin;
};

/// Number of vehicles: vehicles.size(), or 1 when that is empty.
std::size_t vehicle_count(const Scenario& scenario);
/// The top-level ego fields as a VehicleSpec (to start a `vehicles` list from an existing scene).
VehicleSpec ego_vehicle(const Scenario& scenario);
/// Vehicle k (k < vehicle_count). Throws std::out_of_range otherwise.
VehicleSpec vehicle_spec(const Scenario& scenario, std::size_t k);
/// The scenario with its top-level ego fields replaced by vehicle k's (`vehicles` kept). Throws
/// std::out_of_range for k >= vehicle_count.
Scenario as_seen_by(const Scenario& scenario, std::size_t k);
/// Index of the vehicle named `name_or_index` (a name, or a decimal index); std::nullopt when
/// there is none.
std::optional<std::size_t> find_vehicle(const Scenario& scenario, const std::string& name_or_index);

/// Throws std::invalid_argument naming the first offending field (e.g. "radars[1].period_ns:
/// must be > 0") when the scenario cannot be simulated: non-finite numbers, empty shapes,
/// non-positive sizes or periods, an opening angle outside (0, 360) deg, image sizes outside
/// [8, 4096], more than 64 sensors, a duration outside (0, 3600] s; for a multi-vehicle scene also
/// each vehicle (fields under "vehicles[k]."), more than 16 vehicles, and repeated names or ids.
void validate(const Scenario& scenario);

}  // namespace pfs::sim
