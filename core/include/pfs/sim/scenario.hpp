// A complete simulation scene: world, ego trajectory, sensors. service/ builds it from YAML
// (pfsd/scenario_loader.hpp); tests build it in code.
#pragma once

#include <string>
#include <vector>

#include "pfs/sim/sensor_options.hpp"
#include "pfs/sim/trajectory.hpp"
#include "pfs/sim/world.hpp"

namespace pfs::sim {

/// The ego vehicle's outline in its own frame (x forward from the rear axle).
struct VehicleFootprint {
  double length_m = 4.6;
  double width_m = 1.85;
  double rear_overhang_m = 1.0;  ///< from the rear axle back to the rear bumper
};

struct Scenario {
  std::string name;
  std::string description;
  double duration_s = 30.0;       ///< simulated time; after the ego profile ends the car stands
  StampNs start_stamp_ns = 0;     ///< stamp of t = 0
  World world;
  EgoTrajectorySpec ego;
  VehicleFootprint vehicle;
  EgoMotionSimOptions ego_motion;
  std::vector<RadarSimOptions> radars;
  std::vector<StereoSimOptions> cameras;
};

/// Throws std::invalid_argument naming the first offending field (e.g. "radars[1].period_ns:
/// must be > 0") when the scenario cannot be simulated: non-finite numbers, empty shapes,
/// non-positive sizes or periods, an opening angle outside (0, 360) deg, image sizes outside
/// [8, 4096], more than 64 sensors, a duration outside (0, 3600] s.
void validate(const Scenario& scenario);

}  // namespace pfs::sim
