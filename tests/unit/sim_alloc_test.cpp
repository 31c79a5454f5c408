// Once every sensor has produced a measurement, stepping the simulator allocates nothing: the
// global operator new of this test executable counts every allocation.
#include <gtest/gtest.h>

#include "pfs/sim/simulator.hpp"
#include "support/alloc_counter.hpp"

namespace pfs::sim {
namespace {

Scenario busy_street() {
  Scenario s;
  s.duration_s = 4.0;
  s.world.polylines.push_back({{Vec2(-20, 8), Vec2(60, 8), Vec2(200, 10)}, false, 10.0, 0.3, 20.0});
  s.world.polylines.push_back({{Vec2(-20, -8), Vec2(200, -8)}, false, 10.0, 0.3, 20.0});
  for (int i = 0; i < 10; ++i) s.world.boxes.push_back({Vec2(10.0 + 6.5 * i, -5.5), 4.5, 1.8, 0.0, 1.5, 10.0});
  for (int i = 0; i < 10; ++i) s.world.circles.push_back({Vec2(5.0 + 12.0 * i, 6.5), 0.3, 6.0, 5.0});
  MovingObject car;
  car.path_m = {Vec2(120, 2), Vec2(-50, 2)};
  car.speed_mps = 8.0;
  s.world.movers.push_back(car);
  s.ego.initial_speed_mps = 8.0;
  s.ego.segments = {{2.0, 8.0, 0.0}, {2.0, 6.0, 0.1}};
  s.radars.push_back(RadarSimOptions{});
  RadarSimOptions near;
  near.fov_azimuth_rad = 56.0 * kDegToRad;
  near.range_max_m = 60.0;
  near.clutter_per_scan = 5.0;
  s.radars.push_back(near);
  StereoSimOptions cam;
  cam.width_px = 160;
  cam.height_px = 120;
  cam.cx_px = 79.5;
  cam.cy_px = 59.5;
  cam.fx_px = cam.fy_px = 175.0;
  s.cameras.push_back(cam);
  return s;
}

void expect_no_allocation_after_warm_up(bool track_coverage) {
  SimulatorOptions opt;
  opt.track_coverage = track_coverage;
  Simulator sim(busy_street(), opt);
  SimEvent e;
  while (sim.time_s() < 0.5 && sim.next(e)) {
  }
  const long long before = pfs_test::allocation_count();
  long events = 0;
  while (sim.next(e)) ++events;
  EXPECT_GT(events, 300);
  EXPECT_EQ(pfs_test::allocation_count() - before, 0);
}

TEST(SimAllocation, SteppingAllocatesNothingAfterWarmUp) { expect_no_allocation_after_warm_up(false); }
TEST(SimAllocation, CoverageTrackingAllocatesNothingEither) { expect_no_allocation_after_warm_up(true); }

// Other vehicles re-posed at every sensor event and the GNSS stream allocate nothing either.
TEST(SimAllocation, OtherVehiclesAndTheGlobalPoseAllocateNothing) {
  Scenario s = busy_street();
  s.global_pose.enabled = true;
  VehicleSpec ego = ego_vehicle(s);
  VehicleSpec other = ego;
  other.name = "other";
  other.vehicle_id = 2;
  other.trajectory.start_pose_in_world = Pose2{40.0, 2.0, M_PI};
  other.cameras.clear();
  s.vehicles = {ego, other};
  Simulator sim(s, SimulatorOptions{}, 0);
  SimEvent e;
  while (sim.time_s() < 0.5 && sim.next(e)) {
  }
  const long long before = pfs_test::allocation_count();
  long gnss = 0;
  while (sim.next(e)) gnss += e.kind == SimEventKind::kGlobalPose ? 1 : 0;
  EXPECT_GT(gnss, 30);
  EXPECT_EQ(pfs_test::allocation_count() - before, 0);
}

}  // namespace
}  // namespace pfs::sim
