// The simulator as a whole: stamp order and rates, determinism from the seed, the ego
// trajectory, validation, and the reachable-free-space ground truth.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "pfs/sim/ground_truth.hpp"
#include "pfs/sim/random.hpp"
#include "pfs/sim/simulator.hpp"

namespace pfs::sim {
namespace {

// A street: house fronts at y = +-8, parked cars on the right, a car coming the other way.
Scenario street(double duration_s = 3.0) {
  Scenario s;
  s.name = "test_street";
  s.duration_s = duration_s;
  s.start_stamp_ns = 1'000'000'000;
  s.world.polylines.push_back({{Vec2(-20, 8), Vec2(200, 8)}, false, 10.0, 0.3, 20.0});
  s.world.polylines.push_back({{Vec2(-20, -8), Vec2(200, -8)}, false, 10.0, 0.3, 20.0});
  for (int i = 0; i < 8; ++i) s.world.boxes.push_back({Vec2(15.0 + 7.0 * i, -5.0), 4.5, 1.8, 0.0, 1.5, 10.0});
  s.world.circles.push_back({Vec2(30, 6), 0.3, 6.0, 5.0});
  MovingObject oncoming;
  oncoming.path_m = {Vec2(150, 2), Vec2(-50, 2)};
  oncoming.speed_mps = 10.0;
  s.world.movers.push_back(oncoming);
  s.ego.initial_speed_mps = 8.0;
  s.ego.segments = {{duration_s, 8.0, 0.0}};
  s.radars.push_back(RadarSimOptions{});
  RadarSimOptions wide;
  wide.name = "near";
  wide.fov_azimuth_rad = 56.0 * kDegToRad;
  wide.range_max_m = 60.0;
  wide.period_ns = 65'000'000;
  wide.phase_ns = 30'000'000;
  s.radars.push_back(wide);
  StereoSimOptions cam;
  cam.width_px = 160;
  cam.height_px = 120;
  cam.fx_px = cam.fy_px = 175.0;
  cam.cx_px = 79.5;
  cam.cy_px = 59.5;
  s.cameras.push_back(cam);
  return s;
}

// Everything a stream carries, flattened, so two runs can be compared exactly.
std::vector<double> record(Simulator& sim) {
  std::vector<double> out;
  SimEvent e;
  while (sim.next(e)) {
    out.push_back(static_cast<double>(e.kind));
    out.push_back(static_cast<double>(e.stamp_ns));
    if (e.ego_motion) {
      out.push_back(e.ego_motion->speed_mps);
      out.push_back(e.ego_motion->yaw_rate_radps);
      out.push_back(e.ego_motion->acceleration_mps2);
    } else if (e.radar_scan) {
      for (const auto& d : e.radar_scan->detections) {
        out.push_back(d.range_m);
        out.push_back(d.azimuth_rad);
        out.push_back(d.elevation_rad);
        out.push_back(d.range_rate_mps);
        out.push_back(d.rcs_dbsm);
      }
    } else {
      for (auto v : e.disparity->data) out.push_back(v);
    }
  }
  return out;
}

TEST(SimSimulator, SameSeedSameStreamsOtherSeedOtherStreams) {
  SimulatorOptions a;
  a.seed = 77;
  Simulator s1(street(), a), s2(street(), a);
  const auto r1 = record(s1), r2 = record(s2);
  ASSERT_GT(r1.size(), 1000u);
  EXPECT_EQ(r1, r2);
  SimulatorOptions b = a;
  b.seed = 78;
  Simulator s3(street(), b);
  EXPECT_NE(r1, record(s3));
}

TEST(SimRandomStream, IsFixedForAGivenSeed) {
  // The generator and its transforms are the project's own: these values must never change,
  // or recorded test scenes would drift (std::mt19937_64's 10000th output is standardised).
  std::mt19937_64 ref(5489u);
  ref.discard(9999);
  EXPECT_EQ(ref(), 9981545732273789042ULL);
  SimRandom r(1);
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < 20000; ++i) {
    const double x = r.normal();
    sum += x;
    sum2 += x * x;
  }
  EXPECT_NEAR(sum / 20000, 0.0, 0.03);
  EXPECT_NEAR(sum2 / 20000, 1.0, 0.04);
  SimRandom p(2);
  double ps = 0.0;
  for (int i = 0; i < 5000; ++i) ps += p.poisson(3.0);
  EXPECT_NEAR(ps / 5000, 3.0, 0.1);
  EXPECT_NE(SimRandom::derive_seed(1, 0), SimRandom::derive_seed(1, 1));
}

TEST(SimSimulator, EventsComeInStampOrderAtTheConfiguredRates) {
  Simulator sim(street(2.0), SimulatorOptions{});
  SimEvent e;
  StampNs last = 0;
  std::map<std::pair<int, std::size_t>, int> counts;
  while (sim.next(e)) {
    EXPECT_GE(e.stamp_ns, last);
    last = e.stamp_ns;
    counts[{static_cast<int>(e.kind), e.sensor_index}]++;
    switch (e.kind) {
      case SimEventKind::kEgoMotion:
        ASSERT_NE(e.ego_motion, nullptr);
        EXPECT_EQ(e.ego_motion->stamp_ns, e.stamp_ns);
        EXPECT_NEAR(e.ego_motion->speed_mps, 8.0, 0.1);
        break;
      case SimEventKind::kRadarScan:
        ASSERT_NE(e.radar_scan, nullptr);
        EXPECT_EQ(e.radar_scan->stamp_ns, e.stamp_ns);
        break;
      case SimEventKind::kDisparityImage:
        ASSERT_NE(e.disparity, nullptr);
        EXPECT_EQ(e.disparity->stamp_ns, e.stamp_ns);
        break;
      case SimEventKind::kGlobalPose:
        ADD_FAILURE() << "a scene without global_pose.enabled produced a global pose";
        break;
    }
  }
  EXPECT_EQ(last, StampNs{3'000'000'000});  // the ego stream hits the end exactly
  EXPECT_EQ((counts[{0, 0}]), 201);                // 0, 10 ms, ..., 2 s
  EXPECT_EQ((counts[{1, 0}]), 31);                 // 0, 65 ms, ..., 1.95 s
  EXPECT_EQ((counts[{1, 1}]), 31);                 // 30 ms, 95 ms, ..., 1.98 s
  EXPECT_EQ((counts[{2, 0}]), 41);                 // 20 Hz
}

TEST(SimTrajectory, ConstantYawRateDrivesACircle) {
  EgoTrajectorySpec spec;
  const double v = 10.0, r = 25.0;
  spec.initial_speed_mps = v;
  const double half_circle_s = M_PI * r / v;
  spec.segments = {{half_circle_s, v, v / r}, {2.0, 0.0, 0.0}};
  EgoTrajectory t(spec);
  EXPECT_NEAR(t.duration_s(), half_circle_s + 2.0, 1e-12);
  const EgoState half = t.state_at(half_circle_s);
  EXPECT_NEAR(half.pose_in_world.x_m, 0.0, 1e-3);
  EXPECT_NEAR(half.pose_in_world.y_m, 2.0 * r, 1e-3);
  EXPECT_NEAR(std::abs(half.pose_in_world.yaw_rad), M_PI, 1e-3);
  // Braking from 10 to 0 m/s over 2 s covers 10 m.
  const EgoState end = t.state_at(t.duration_s());
  EXPECT_NEAR(end.pose_in_world.x_m, -10.0, 1e-3);
  EXPECT_NEAR(t.state_at(half_circle_s + 1.0).acceleration_mps2, -5.0, 1e-9);
  EXPECT_NEAR(t.state_at(half_circle_s + 1.0).speed_mps, 5.0, 1e-9);
  EXPECT_EQ(t.state_at(1e6).speed_mps, 0.0);
}

TEST(SimScenario, ValidationNamesTheField) {
  Scenario s = street();
  s.radars[1].period_ns = 0;
  try {
    validate(s);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sensors.radars[1].period_ns"), std::string::npos) << e.what();
  }
  s = street();
  s.world.circles[0].radius_m = std::nan("");
  EXPECT_THROW(Simulator(s, SimulatorOptions{}), std::invalid_argument);
  s = street();
  s.ego.segments.clear();
  EXPECT_THROW(Simulator(s, SimulatorOptions{}), std::invalid_argument);
}

TEST(SimMovers, FollowTheirPathAndStopAtTheEnd) {
  MovingObject m;
  m.path_m = {Vec2(0, 0), Vec2(10, 0), Vec2(10, 10)};
  m.speed_mps = 2.0;
  m.start_time_s = 1.0;
  EXPECT_NEAR(moving_state_at(m, 0.0).pose.x_m, 0.0, 1e-12);
  EXPECT_EQ(moving_state_at(m, 0.5).velocity_mps.norm(), 0.0);
  const MovingState s = moving_state_at(m, 8.5);  // 15 m along: on the second leg
  EXPECT_NEAR(s.pose.x_m, 10.0, 1e-9);
  EXPECT_NEAR(s.pose.y_m, 5.0, 1e-9);
  EXPECT_NEAR(s.pose.yaw_rad, M_PI / 2, 1e-9);
  EXPECT_NEAR(s.velocity_mps.y(), 2.0, 1e-9);
  EXPECT_EQ(moving_state_at(m, 100.0).velocity_mps.norm(), 0.0);
  EXPECT_NEAR(moving_state_at(m, 100.0).pose.y_m, 10.0, 1e-9);
  m.loop = true;  // 10 + 10 + 14.14 m round
  EXPECT_NEAR(moving_state_at(m, 1.0 + (20.0 + std::sqrt(200.0)) / 2.0).pose.x_m, 0.0, 1e-6);
}

GridGeometry window_around(const Pose2& ego, double size_m, double res_m) {
  GridGeometry g;
  g.width = g.height = static_cast<int>(size_m / res_m);
  g.resolution_m = res_m;
  g.origin_m = Vec2(-size_m / 2, -size_m / 2);
  g.frame_in_world = Pose2{ego.x_m, ego.y_m, 0.0};
  return g;
}

TEST(SimGroundTruth, ReachableFreeSpaceStopsAtWallsAndNarrowGaps) {
  // Everything seen; a corridor between walls at y = +-4, a room on the left behind a wall at
  // y = 4 whose door is narrower than the car, and a room on the right with a wide door.
  World w;
  w.polylines.push_back({{Vec2(-40, 4), Vec2(10, 4)}, false, 2.0, 0.2, 0.0});
  w.polylines.push_back({{Vec2(11, 4), Vec2(40, 4)}, false, 2.0, 0.2, 0.0});  // 1 m door
  w.polylines.push_back({{Vec2(-40, -4), Vec2(10, -4)}, false, 2.0, 0.2, 0.0});
  w.polylines.push_back({{Vec2(14, -4), Vec2(40, -4)}, false, 2.0, 0.2, 0.0});  // 4 m door
  w.polylines.push_back({{Vec2(-40, 12), Vec2(40, 12)}, false, 2.0, 0.2, 0.0});
  w.polylines.push_back({{Vec2(-40, -12), Vec2(40, -12)}, false, 2.0, 0.2, 0.0});
  SceneGeometry g(w);
  CoverageMap cov(Vec2(-50, -50), Vec2(50, 50), 0.1);
  const Vec2 fan[] = {Vec2(45, -45), Vec2(45, 45), Vec2(-45, 45), Vec2(-45, -45), Vec2(45, -45)};
  cov.mark_fan(Vec2(0, 0), fan);
  const GridGeometry grid = window_around(Pose2{}, 60.0, 0.2);
  cv::Mat mask;
  reachable_free_space(g, cov, Pose2{}, VehicleFootprint{}, GroundTruthOptions{}, grid, mask);
  ASSERT_EQ(mask.rows, grid.height);
  ASSERT_EQ(mask.cols, grid.width);
  const auto at = [&](double x, double y) {
    const int col = static_cast<int>((x - grid.origin_m.x()) / grid.resolution_m);
    const int row = static_cast<int>((y - grid.origin_m.y()) / grid.resolution_m);
    return mask.at<std::uint8_t>(row, col) != 0;
  };
  EXPECT_TRUE(at(0.0, 0.0));
  EXPECT_TRUE(at(25.0, 3.5));   // corridor, near the wall: reachable by the disc's edge
  EXPECT_FALSE(at(25.0, 4.0));  // the wall itself
  EXPECT_FALSE(at(0.0, 8.0));   // room behind the narrow door
  EXPECT_TRUE(at(0.0, -8.0));   // room behind the wide door
  EXPECT_FALSE(at(0.0, 20.0));  // outside everything
}

TEST(SimGroundTruth, OnlySeenAreaCountsAndGrowsAsTheCarDrives) {
  Simulator sim(street(3.0), SimulatorOptions{});
  SimEvent e;
  double area_1s = 0.0;
  cv::Mat mask;
  while (sim.next(e)) {
    if (area_1s == 0.0 && sim.time_s() >= 1.0) area_1s = sim.coverage()->covered_area_m2();
  }
  EXPECT_GT(sim.coverage()->covered_area_m2(), area_1s);
  const Pose2 ego = sim.true_ego_state().pose_in_world;
  EXPECT_NEAR(ego.x_m, 24.0, 0.01);
  const GridGeometry grid = window_around(ego, 80.0, 0.16);
  sim.ground_truth(grid, mask);
  const auto at = [&](double x_world, double y_world) {
    const int col = static_cast<int>((x_world - ego.x_m - grid.origin_m.x()) / grid.resolution_m);
    const int row = static_cast<int>((y_world - ego.y_m - grid.origin_m.y()) / grid.resolution_m);
    return mask.at<std::uint8_t>(row, col) != 0;
  };
  EXPECT_TRUE(at(ego.x_m + 10.0, 0.0));   // straight ahead, seen by all sensors
  EXPECT_FALSE(at(ego.x_m - 30.0, 0.0));  // behind the start: never seen
  EXPECT_FALSE(at(ego.x_m + 10.0, 9.0));  // behind the house front
  EXPECT_FALSE(at(30.0, -5.0));           // a parked car
  const double free_m2 = cv::countNonZero(mask) * 0.16 * 0.16;
  EXPECT_GT(free_m2, 200.0);
  EXPECT_LT(free_m2, 80.0 * 16.0);  // bounded by the street
}

}  // namespace
}  // namespace pfs::sim
