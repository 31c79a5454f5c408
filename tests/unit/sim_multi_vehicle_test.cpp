// Multi-vehicle scenes: each vehicle's simulator sees the others as moving boxes with their
// Doppler, the vehicles agree on where each one is, odometry drifts by the configured amounts,
// the global pose is as noisy as configured, and a single-vehicle scene is unchanged.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "pfs/sim/ground_truth.hpp"
#include "pfs/sim/simulator.hpp"

namespace pfs::sim {
namespace {

RadarSimOptions clean_radar() {
  RadarSimOptions r;
  r.fov_azimuth_rad = 40.0 * kDegToRad;
  r.range_max_m = 100.0;
  r.ray_spacing_rad = 0.5 * kDegToRad;
  r.detection_probability = 1.0;
  r.full_detection_range_fraction = 1.0;
  r.clutter_per_scan = 0.0;
  return r;
}

VehicleSpec car(const std::string& name, std::uint32_t id, Pose2 start, double speed_mps,
                double duration_s) {
  VehicleSpec v;
  v.name = name;
  v.vehicle_id = id;
  v.trajectory.start_pose_in_world = start;
  v.trajectory.initial_speed_mps = speed_mps;
  v.trajectory.segments = {{duration_s, speed_mps, 0.0}};
  v.radars.push_back(clean_radar());
  return v;
}

// Two cars on a two-lane road, no other objects: "ego" east at 10 m/s in the right lane, "other"
// west at 8 m/s in the left lane, 40 m ahead.
Scenario two_cars(double duration_s = 1.0) {
  Scenario s;
  s.name = "two_cars";
  s.duration_s = duration_s;
  s.vehicles.push_back(car("ego", 1, Pose2{0.0, -1.75, 0.0}, 10.0, duration_s));
  s.vehicles.push_back(car("other", 2, Pose2{40.0, 1.75, M_PI}, 8.0, duration_s));
  return s;
}

TEST(SimMultiVehicle, EachSeesTheOtherAsAMovingBoxWithItsDoppler) {
  const Scenario s = two_cars();
  for (std::size_t self = 0; self < 2; ++self) {
    Simulator sim(s, SimulatorOptions{}, self);
    EXPECT_EQ(sim.scenario().vehicle_name, s.vehicles[self].name);
    ASSERT_EQ(sim.mover_of_vehicle(self), -1);
    ASSERT_GE(sim.mover_of_vehicle(1 - self), 0);
    int on_car = 0;
    SimEvent e;
    while (sim.next(e)) {
      if (e.kind != SimEventKind::kRadarScan) continue;
      const EgoState me = sim.true_ego_state();
      const MovingState& them = sim.geometry().mover_states()[static_cast<std::size_t>(sim.mover_of_vehicle(1 - self))];
      const Vec2 sensor = me.pose_in_world.transform(Vec2(3.7, 0.0));
      const Vec2 v_me(me.speed_mps * std::cos(me.pose_in_world.yaw_rad), me.speed_mps * std::sin(me.pose_in_world.yaw_rad));
      for (const RadarDetection& d : e.radar_scan->detections) {
        const double bearing = me.pose_in_world.yaw_rad + d.azimuth_rad;
        const Vec2 los(std::cos(bearing), std::sin(bearing));
        const Vec2 p = sensor + los * d.range_m;
        // Only the other car is in the world: every detection lies on its box.
        Vec2 local = p - them.pose.position();
        local = Vec2(std::cos(them.pose.yaw_rad) * local.x() + std::sin(them.pose.yaw_rad) * local.y(),
                     -std::sin(them.pose.yaw_rad) * local.x() + std::cos(them.pose.yaw_rad) * local.y());
        EXPECT_LT(std::abs(local.x()), 2.3 + 1.0) << "range " << d.range_m;
        EXPECT_LT(std::abs(local.y()), 0.925 + 1.0) << "range " << d.range_m;
        // Raw Doppler: (v_target - v_sensor) . line of sight; 8 + 10 m/s closing, projected.
        const double expected = (them.velocity_mps - v_me).dot(los);
        EXPECT_NEAR(d.range_rate_mps, expected, 0.5);
        EXPECT_LT(expected, -15.0);  // closing at nearly 18 m/s: the test would notice a static box
        ++on_car;
      }
    }
    EXPECT_GT(on_car, 50) << "vehicle " << self;
  }
}

TEST(SimMultiVehicle, VehiclesAgreeOnEachOthersPoseAndGetTheirOwnStreams) {
  Scenario s = two_cars(2.0);
  s.vehicles[1].trajectory.segments = {{1.0, 8.0, 0.2}, {1.0, 4.0, -0.1}};  // turning and braking
  Simulator a(s, SimulatorOptions{}, 0), b(s, SimulatorOptions{}, 1);
  const VehicleFootprint f = s.vehicles[1].footprint;
  SimEvent e;
  int checked = 0;
  while (a.next(e)) {
    if (e.kind != SimEventKind::kRadarScan) continue;  // geometry re-posed at sensor events
    const MovingState& box = a.geometry().mover_states()[static_cast<std::size_t>(a.mover_of_vehicle(1))];
    const EgoState truth = b.trajectory().state_at(a.time_s());
    const Vec2 center = truth.pose_in_world.transform(Vec2(0.5 * f.length_m - f.rear_overhang_m, 0.0));
    EXPECT_NEAR(box.pose.x_m, center.x(), 1e-9);
    EXPECT_NEAR(box.pose.y_m, center.y(), 1e-9);
    EXPECT_NEAR(box.pose.yaw_rad, truth.pose_in_world.yaw_rad, 1e-12);
    ++checked;
  }
  EXPECT_GT(checked, 20);

  // Same vehicle, same seed: the same stream; the other vehicle's odometry noise differs even on
  // an identical drive (its own seed).
  Scenario same = two_cars(0.5);
  same.vehicles[1].trajectory = same.vehicles[0].trajectory;
  same.vehicles[1].trajectory.start_pose_in_world.y_m = 30.0;
  const auto speeds = [&](std::size_t k) {
    Simulator sim(same, SimulatorOptions{}, k);
    std::vector<double> out;
    SimEvent ev;
    while (sim.next(ev))
      if (ev.ego_motion) out.push_back(ev.ego_motion->speed_mps);
    return out;
  };
  EXPECT_EQ(speeds(1), speeds(1));
  EXPECT_NE(speeds(0), speeds(1));
  EXPECT_THROW(Simulator(same, SimulatorOptions{}, 2), std::out_of_range);
}

TEST(SimMultiVehicle, ASceneOfOneListedVehicleIsTheSingleVehicleScene) {
  Scenario single;
  single.duration_s = 0.5;
  single.ego.initial_speed_mps = 5.0;
  single.ego.segments = {{0.5, 5.0, 0.1}};
  single.radars.push_back(clean_radar());
  single.world.polylines.push_back({{Vec2(-10, 8), Vec2(100, 8)}, false, 2.0, 0.2, 10.0});
  Scenario listed = single;
  listed.vehicles.push_back(ego_vehicle(single));
  const auto stream = [](const Scenario& s) {
    Simulator sim(s, SimulatorOptions{});
    std::vector<double> out;
    SimEvent e;
    while (sim.next(e)) {
      out.push_back(static_cast<double>(e.stamp_ns));
      if (e.ego_motion) out.push_back(e.ego_motion->yaw_rate_radps);
      if (e.radar_scan)
        for (const auto& d : e.radar_scan->detections) out.push_back(d.range_m);
    }
    return out;
  };
  EXPECT_EQ(stream(single), stream(listed));
  EXPECT_EQ(vehicle_count(single), 1u);
  EXPECT_EQ(find_vehicle(listed, "ego"), std::optional<std::size_t>(0));
  EXPECT_EQ(find_vehicle(two_cars(), "1"), std::optional<std::size_t>(1));
  EXPECT_EQ(find_vehicle(two_cars(), "other"), std::optional<std::size_t>(1));
  EXPECT_EQ(find_vehicle(two_cars(), "2"), std::nullopt);
  EXPECT_EQ(find_vehicle(two_cars(), "nobody"), std::nullopt);
}

// Dead reckoning from the odometry stream (what a receiver's odometry frame does).
Pose2 dead_reckon(Simulator& sim, double* distance_m) {
  Pose2 p = sim.scenario().ego.start_pose_in_world;
  double last_s = 0.0, dist = 0.0;
  SimEvent e;
  bool first = true;
  while (sim.next(e)) {
    if (e.kind != SimEventKind::kEgoMotion) continue;
    const double t = sim.time_s();
    if (!first) {
      const double dt = t - last_s;
      const double ds = e.ego_motion->speed_mps * dt;
      const double yaw_mid = p.yaw_rad + 0.5 * e.ego_motion->yaw_rate_radps * dt;
      p.x_m += ds * std::cos(yaw_mid);
      p.y_m += ds * std::sin(yaw_mid);
      p.yaw_rad += e.ego_motion->yaw_rate_radps * dt;
      dist += ds;
    }
    first = false;
    last_s = t;
  }
  *distance_m = dist;
  return p;
}

TEST(SimMultiVehicle, OdometryDriftsByTheConfiguredDistanceAndHeading) {
  // 200 m straight at 20 m/s, then 5 s standing: 1 % of distance, 0.5 deg per 100 m.
  Scenario s;
  s.duration_s = 15.0;
  s.ego.initial_speed_mps = 20.0;
  s.ego.segments = {{10.0, 20.0, 0.0}};
  s.ego_motion.has_acceleration = false;
  s.ego_motion.speed_scale_error = 0.01;
  s.ego_motion.yaw_drift_rad_per_m = 0.5 * kDegToRad / 100.0;
  Simulator sim(s, SimulatorOptions{});
  double dist = 0.0;
  const Pose2 end = dead_reckon(sim, &dist);
  const Pose2 truth = sim.trajectory().state_at(15.0).pose_in_world;
  ASSERT_NEAR(truth.x_m, 200.0, 1e-6);
  // Distance: 202 m (noise: speed sigma 0.02 m/s, white, ~0.01 m over the drive; standing
  // still, the clamped noise adds up to ~0.04 m).
  EXPECT_NEAR(dist, 202.0, 0.15);
  // Heading: 1.0 deg after 200 m, none accrued while standing (gyro noise ~0.04 deg).
  EXPECT_NEAR(end.yaw_rad / kDegToRad, 1.0, 0.15);
  // Position: the heading error grows linearly, so the lateral offset is ~ 200 * 0.5 deg = 1.7 m.
  EXPECT_NEAR(end.y_m, 0.5 * 200.0 * 1.0 * kDegToRad * 1.01, 0.2);

  // Without drift the same drive dead-reckons to the truth.
  s.ego_motion.speed_scale_error = 0.0;
  s.ego_motion.yaw_drift_rad_per_m = 0.0;
  Simulator clean(s, SimulatorOptions{});
  const Pose2 end0 = dead_reckon(clean, &dist);
  EXPECT_NEAR(dist, 200.0, 0.15);
  EXPECT_NEAR(end0.yaw_rad / kDegToRad, 0.0, 0.15);
}

TEST(SimMultiVehicle, GlobalPoseHasTheConfiguredNoiseAndReportsIt) {
  Scenario s;
  s.duration_s = 60.0;
  s.ego.initial_speed_mps = 5.0;
  s.ego.segments = {{60.0, 5.0, 0.05}};  // circles: x, y and yaw all vary
  s.global_pose.enabled = true;
  s.global_pose.period_ns = 10'000'000;
  s.global_pose.sigma_xy_m = 0.5;
  s.global_pose.sigma_yaw_rad = 0.5 * kDegToRad;
  Simulator sim(s, SimulatorOptions{});
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0, syaw2 = 0;
  int n = 0;
  SimEvent e;
  while (sim.next(e)) {
    if (e.kind != SimEventKind::kGlobalPose) continue;
    ASSERT_NE(e.global_pose, nullptr);
    ASSERT_EQ(e.global_pose->stamp_ns, e.stamp_ns);
    EXPECT_DOUBLE_EQ(e.global_pose->var_x_m2, 0.25);
    EXPECT_DOUBLE_EQ(e.global_pose->var_y_m2, 0.25);
    EXPECT_DOUBLE_EQ(e.global_pose->cov_xy_m2, 0.0);
    EXPECT_NEAR(e.global_pose->var_yaw_rad2, std::pow(0.5 * kDegToRad, 2), 1e-15);
    const Pose2 truth = sim.true_ego_state().pose_in_world;
    const double dx = e.global_pose->pose_in_shared.x_m - truth.x_m;
    const double dy = e.global_pose->pose_in_shared.y_m - truth.y_m;
    const double dyaw = Pose2::wrap_angle(e.global_pose->pose_in_shared.yaw_rad - truth.yaw_rad);
    sx += dx, sy += dy, sxx += dx * dx, syy += dy * dy, sxy += dx * dy, syaw2 += dyaw * dyaw;
    ++n;
  }
  ASSERT_EQ(n, 6001);  // 0, 10 ms, ..., 60 s
  // With 6000 samples the sample sigma is within ~0.5 % (1 sigma) of the truth.
  EXPECT_NEAR(std::sqrt(sxx / n), 0.5, 0.02);
  EXPECT_NEAR(std::sqrt(syy / n), 0.5, 0.02);
  EXPECT_NEAR(sx / n, 0.0, 0.03);
  EXPECT_NEAR(sy / n, 0.0, 0.03);
  EXPECT_NEAR(sxy / n, 0.0, 0.02);
  EXPECT_NEAR(std::sqrt(syaw2 / n) / kDegToRad, 0.5, 0.02);

  // A correlated bias: consecutive fixes share it, and the covariance reports the total.
  s.global_pose.sigma_xy_m = 0.1;
  s.global_pose.bias_sigma_xy_m = 1.0;
  s.global_pose.bias_correlation_time_s = 10.0;
  s.global_pose.period_ns = 100'000'000;
  s.duration_s = 600.0;
  s.ego.segments = {{1.0, 0.0, 0.0}};  // stands: the error is the fix
  Simulator biased(s, SimulatorOptions{});
  std::vector<double> ex;
  while (biased.next(e))
    if (e.kind == SimEventKind::kGlobalPose) {
      EXPECT_NEAR(e.global_pose->var_x_m2, 0.01 + 1.0, 1e-12);
      ex.push_back(e.global_pose->pose_in_shared.x_m);
    }
  double mean = 0, var = 0, lag = 0;
  for (double v : ex) mean += v;
  mean /= static_cast<double>(ex.size());
  for (std::size_t i = 0; i < ex.size(); ++i) {
    var += (ex[i] - mean) * (ex[i] - mean);
    if (i > 0) lag += (ex[i] - mean) * (ex[i - 1] - mean);
  }
  EXPECT_GT(lag / var, 0.95);  // exp(-0.1 / 10) = 0.99 for the bias, diluted by the white part
  // 600 s over a 10 s correlation time: ~30 independent values, the sigma within ~15 %.
  EXPECT_NEAR(std::sqrt(var / static_cast<double>(ex.size())), std::sqrt(1.01), 0.4);
}

TEST(SimMultiVehicle, TruthTreatsTheOthersAsObstaclesInTheWorldFrame) {
  Scenario s = two_cars(0.3);
  for (auto& v : s.vehicles) v.radars[0].fov_azimuth_rad = 170.0 * kDegToRad;  // sees beside it too
  Simulator a(s, SimulatorOptions{}, 0), b(s, SimulatorOptions{}, 1);
  SimEvent e;
  while (a.next(e)) {
  }
  while (b.next(e)) {
  }
  const GridGeometry grid = world_grid(Vec2(-10, -15), Vec2(60, 15), 0.2);
  cv::Mat ma, mb;
  a.ground_truth(grid, ma);
  b.ground_truth(grid, mb);
  const auto at = [&](const cv::Mat& m, const Vec2& p) {
    return m.at<std::uint8_t>(static_cast<int>((p.y() - grid.origin_m.y()) / grid.resolution_m),
                              static_cast<int>((p.x() - grid.origin_m.x()) / grid.resolution_m));
  };
  // The road just ahead of each car is free in its truth; each car is occupied in the other's.
  const Vec2 a_ahead = a.true_ego_state().pose_in_world.transform(Vec2(6.0, 0.0));
  const Vec2 b_ahead = b.true_ego_state().pose_in_world.transform(Vec2(6.0, 0.0));
  const Vec2 a_center = a.true_ego_state().pose_in_world.transform(Vec2(1.3, 0.0));
  const Vec2 b_center = b.true_ego_state().pose_in_world.transform(Vec2(1.3, 0.0));
  EXPECT_EQ(at(ma, a_ahead), 255);
  EXPECT_EQ(at(mb, b_ahead), 255);
  EXPECT_EQ(at(ma, b_center), 0);
  EXPECT_EQ(at(mb, a_center), 0);
  // The other car's box is an obstacle: in the occupancy and never free in the truth.
  cv::Mat occ_a;
  occupancy_mask(a.geometry(), grid, occ_a);
  EXPECT_EQ(at(occ_a, b_center), 255);
  EXPECT_EQ(at(occ_a, a_center), 0);  // a vehicle is no obstacle to itself
  int box_free = 0;
  for (double dx = -2.0; dx <= 2.0; dx += 0.5)
    for (double dy = -0.8; dy <= 0.8; dy += 0.4) {
      box_free += at(ma, b_center + Vec2(dx, dy)) != 0 ? 1 : 0;
      box_free += at(mb, a_center + Vec2(dx, dy)) != 0 ? 1 : 0;
    }
  EXPECT_EQ(box_free, 0);
  // Both looked at the road between them: the masks overlap, and each adds what the other lacks.
  const int both = cv::countNonZero(ma & mb), any = cv::countNonZero(ma | mb);
  EXPECT_GT(both, 0);
  EXPECT_GT(any, cv::countNonZero(ma));
  EXPECT_GT(any, cv::countNonZero(mb));
}

TEST(SimMultiVehicle, ValidationNamesTheVehicle) {
  Scenario s = two_cars();
  s.vehicles[1].vehicle_id = 1;
  try {
    validate(s);
    FAIL() << "a repeated vehicle id passed";
  } catch (const std::invalid_argument& ex) {
    EXPECT_NE(std::string(ex.what()).find("vehicles[1].vehicle_id"), std::string::npos) << ex.what();
  }
  s = two_cars();
  s.vehicles[1].radars[0].period_ns = 0;
  try {
    validate(s);
    FAIL() << "a zero radar period passed";
  } catch (const std::invalid_argument& ex) {
    EXPECT_NE(std::string(ex.what()).find("vehicles[1].sensors.radars[0].period_ns"), std::string::npos) << ex.what();
  }
  s = two_cars();
  s.vehicles[0].trajectory.segments[0].duration_s = -1.0;
  try {
    validate(s);
    FAIL() << "a negative segment duration passed";
  } catch (const std::invalid_argument& ex) {
    EXPECT_NE(std::string(ex.what()).find("vehicles[0].ego.profile[0].duration_s"), std::string::npos) << ex.what();
  }
  s = two_cars();
  s.vehicles[0].global_pose.bias_correlation_time_s = 0.0;
  EXPECT_THROW(validate(s), std::invalid_argument);
}

}  // namespace
}  // namespace pfs::sim
