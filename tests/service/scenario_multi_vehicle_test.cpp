// Multi-vehicle scene files: the three shipped V2V scenes load with their vehicles, every
// vehicle drives its whole scene without touching an object or another vehicle, the left-turn
// scene's hidden plaza is seen by the car from the right and not by the ego, bad files name the
// field, and `pfs sim --vehicle` picks a vehicle or says which ones there are.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <opencv2/core.hpp>

#include <cstdlib>
#include <set>
#include <string>

#include "pfs/sim/ground_truth.hpp"
#include "pfs/sim/simulator.hpp"
#include "pfsd/config/yaml_reader.hpp"
#include "pfsd/formats/scenario_loader.hpp"
#include "test_files.hpp"

namespace pfsd {
namespace {

using pfs::Vec2;
using pfsd::testing::TempDir;

TEST(MultiVehicleScenes, ShippedScenesHaveTheirVehicles) {
  const struct {
    const char* name;
    std::size_t vehicles;
  } expected[] = {{"left_turn_v2v", 2}, {"country_road_platoon", 3}, {"four_way_intersection", 4}};
  for (const auto& x : expected) {
    SCOPED_TRACE(x.name);
    const auto sc = load_scenario(resolve_scenario(x.name));
    ASSERT_EQ(pfs::sim::vehicle_count(sc), x.vehicles);
    ASSERT_TRUE(sc.shared_frame_origin.has_value());
    std::set<std::uint32_t> ids;
    for (const auto& v : sc.vehicles) {
      ids.insert(v.vehicle_id);
      EXPECT_TRUE(v.global_pose.enabled) << v.name;  // default on in a multi-vehicle scene
      EXPECT_DOUBLE_EQ(v.global_pose.sigma_xy_m, 0.5) << v.name;
      EXPECT_NE(v.ego_motion.speed_scale_error, 0.0) << v.name;  // every odometry drifts
      EXPECT_NE(v.ego_motion.yaw_drift_rad_per_m, 0.0) << v.name;
      EXPECT_FALSE(v.radars.empty()) << v.name;
    }
    EXPECT_EQ(ids.size(), x.vehicles);
    // The top-level ego fields are vehicle 0's.
    EXPECT_EQ(sc.vehicle_name, sc.vehicles[0].name);
    EXPECT_EQ(sc.ego.segments.size(), sc.vehicles[0].trajectory.segments.size());
  }
  // The ego of left_turn_v2v drives and carries what left_turn's does.
  const auto lt = load_scenario(resolve_scenario("left_turn"));
  const auto v2v = load_scenario(resolve_scenario("left_turn_v2v"));
  EXPECT_EQ(lt.ego.start_pose_in_world.x_m, v2v.ego.start_pose_in_world.x_m);
  ASSERT_EQ(lt.ego.segments.size(), v2v.ego.segments.size());
  for (std::size_t i = 0; i < lt.ego.segments.size(); ++i)
    EXPECT_EQ(lt.ego.segments[i].yaw_rate_radps, v2v.ego.segments[i].yaw_rate_radps);
  EXPECT_EQ(lt.radars.size(), v2v.radars.size());
  EXPECT_EQ(lt.cameras.size(), v2v.cameras.size());
  EXPECT_NEAR(v2v.ego_motion.yaw_drift_rad_per_m, 0.5 * pfs::sim::kDegToRad / 100.0, 1e-15);
}

// Cells of vehicle k's footprint (shrunk by 5 cm) covered by an object or another vehicle.
int worst_overlap_cells(const pfs::sim::Scenario& sc, std::size_t k, double* when_s) {
  pfs::sim::SimulatorOptions opt;
  opt.track_coverage = false;
  const pfs::sim::Simulator sim(sc, opt, k);
  pfs::sim::SceneGeometry g = sim.geometry();
  const auto& v = sim.scenario().vehicle;
  pfs::sim::GridGeometry grid;
  grid.width = grid.height = 70;
  grid.resolution_m = 0.1;
  grid.origin_m = Vec2(-1.5, -3.5);
  cv::Mat occ;
  int worst = 0;
  for (double t = 0.0; t <= sc.duration_s; t += 0.1) {
    g.set_time(t);
    grid.frame_in_world = sim.trajectory().state_at(t).pose_in_world;
    pfs::sim::occupancy_mask(g, grid, occ);
    int hit = 0;
    for (int row = 0; row < grid.height; ++row)
      for (int col = 0; col < grid.width; ++col) {
        const Vec2 p = grid.origin_m + Vec2((col + 0.5) * grid.resolution_m, (row + 0.5) * grid.resolution_m);
        const bool in_car = p.x() > -v.rear_overhang_m + 0.05 && p.x() < v.length_m - v.rear_overhang_m - 0.05 &&
                            std::abs(p.y()) < 0.5 * v.width_m - 0.05;
        if (in_car && occ.at<std::uint8_t>(row, col) != 0) ++hit;
      }
    if (hit > worst) {
      worst = hit;
      *when_s = t;
    }
  }
  return worst;
}

TEST(MultiVehicleScenes, EveryVehicleDrivesItsSceneWithoutTouchingAnything) {
  for (const char* name : {"left_turn_v2v", "country_road_platoon", "four_way_intersection"}) {
    const auto sc = load_scenario(resolve_scenario(name));
    for (std::size_t k = 0; k < pfs::sim::vehicle_count(sc); ++k) {
      SCOPED_TRACE(std::string(name) + " vehicle " + sc.vehicles[k].name);
      const pfs::sim::EgoTrajectory traj(sc.vehicles[k].trajectory);
      EXPECT_GE(traj.duration_s(), sc.duration_s - 1e-9);
      double when_s = 0.0;
      EXPECT_EQ(worst_overlap_cells(sc, k, &when_s), 0) << "at t = " << when_s << " s";
    }
  }
}

// The plaza of left_turn_v2v (x 6..40, y -70..-30), 0.5 m inside its walls.
bool on_plaza(const Vec2& p) { return p.x() > 6.5 && p.x() < 39.5 && p.y() > -69.5 && p.y() < -30.5; }

// Seen area of the plaza [m^2] after vehicle k's drive up to `until_s` (radars and stereo; the
// stereo at a quarter of its resolution and rate and the radar rays 1.5x as far apart to keep
// the test quick under ASan), and its reachable free space in k's truth [m^2].
std::pair<double, double> plaza_seen_and_reachable(std::size_t k, double until_s) {
  auto sc = load_scenario(resolve_scenario("left_turn_v2v"));
  for (auto& v : sc.vehicles) {
    for (auto& c : v.cameras) {
      c.width_px /= 4;
      c.height_px /= 4;
      c.fx_px /= 4;
      c.fy_px /= 4;
      c.cx_px = 0.5 * (c.width_px - 1.0);
      c.cy_px = 0.5 * (c.height_px - 1.0);
      c.period_ns *= 4;
    }
    for (auto& r : v.radars) r.ray_spacing_rad *= 1.5;
  }
  pfs::sim::Simulator sim(sc, pfs::sim::SimulatorOptions{}, k);
  pfs::sim::SimEvent e;
  while (sim.time_s() < until_s && sim.next(e)) {
  }
  const double res = 0.25;
  double seen = 0.0;
  for (double x = 6.5 + 0.5 * res; x < 39.5; x += res)
    for (double y = -69.5 + 0.5 * res; y < -30.5; y += res) seen += sim.coverage()->covered(Vec2(x, y)) ? res * res : 0.0;
  const pfs::sim::GridGeometry grid = pfs::sim::world_grid(Vec2(-20, -80), Vec2(45, 40), res);
  cv::Mat truth;
  sim.ground_truth(grid, truth);
  double reachable = 0.0;
  for (int row = 0; row < grid.height; ++row)
    for (int col = 0; col < grid.width; ++col)
      if (truth.at<std::uint8_t>(row, col) != 0 &&
          on_plaza(grid.origin_m + Vec2((col + 0.5) * res, (row + 0.5) * res)))
        reachable += res * res;
  return {seen, reachable};
}

TEST(MultiVehicleScenes, LeftTurnPlazaIsSeenByTheCarFromTheRightOnly) {
  // The ego's whole drive; the car from the right until it stands at the crossing (13 s).
  const auto [ego_seen, ego_reachable] = plaza_seen_and_reachable(0, 100.0);
  const auto [right_seen, right_reachable] = plaza_seen_and_reachable(1, 13.0);
  std::printf("plaza (1 287 m^2): ego seen %.0f m^2, reachable %.0f m^2; right seen %.0f m^2, reachable %.0f m^2\n",
              ego_seen, ego_reachable, right_seen, right_reachable);
  EXPECT_LT(ego_seen, 30.0);
  EXPECT_LT(ego_reachable, 30.0);
  EXPECT_GT(right_seen, 300.0);
  EXPECT_GT(right_reachable, 250.0);  // reachable: the plaza is drivable space, not behind bollards
}

class MultiVehicleFile : public ::testing::Test {
 protected:
  static std::string base(const std::string& vehicles, const std::string& extra = "") {
    return "duration_s: 5\n" + extra +
           "sensors: {radars: [{name: r, fov_azimuth_deg: 20, range_max_m: 50}]}\n"
           "vehicles:\n" +
           vehicles;
  }
  static std::string car(const std::string& name, int id, const std::string& extra = "") {
    return "  - name: " + name + "\n    vehicle_id: " + std::to_string(id) +
           "\n    ego: {start: {x_m: 0, y_m: " + std::to_string(4 * id) + "}, initial_speed_mps: 5, profile: [{duration_s: 5}]}\n" +
           extra;
  }
  ConfigError load_error(const std::string& text) {
    const std::string f = dir_.write("scene.yaml", text);
    try {
      load_scenario(f);
    } catch (const ConfigError& e) {
      return e;
    }
    ADD_FAILURE() << "no error for:\n" << text;
    return ConfigError(f, 0, "", "none");
  }
  TempDir dir_;
};

TEST_F(MultiVehicleFile, GoodFileLoadsWithDefaultsAndOverrides) {
  const std::string f = dir_.write(
      "scene.yaml",
      base(car("a", 7) + car("b", 9, "    odometry: {speed_scale_error: 0.01, yaw_drift_deg_per_100m: 0.5}\n"
                                     "    global_pose: {enabled: false}\n"),
           "shared_frame: {origin: {latitude_deg: 48.4, longitude_deg: 9.99}}\n"));
  const auto sc = load_scenario(f);
  ASSERT_EQ(sc.vehicles.size(), 2u);
  EXPECT_EQ(sc.vehicles[0].vehicle_id, 7u);
  EXPECT_EQ(sc.vehicles[1].radars.size(), 1u);  // the shared sensors
  EXPECT_TRUE(sc.vehicles[0].global_pose.enabled);
  EXPECT_FALSE(sc.vehicles[1].global_pose.enabled);
  EXPECT_EQ(sc.vehicles[0].ego_motion.speed_scale_error, 0.0);
  EXPECT_DOUBLE_EQ(sc.vehicles[1].ego_motion.speed_scale_error, 0.01);
  EXPECT_DOUBLE_EQ(sc.shared_frame_origin->latitude_deg, 48.4);
  EXPECT_DOUBLE_EQ(sc.shared_frame_origin->altitude_m, 0.0);
}

TEST_F(MultiVehicleFile, ErrorsNameTheField) {
  EXPECT_EQ(load_error(base(car("a", 1) + car("b", 1))).key(), "vehicles[1].vehicle_id");
  EXPECT_EQ(load_error(base(car("a", 1) + car("a", 2))).key(), "vehicles[1].name");
  EXPECT_EQ(load_error(base(car("a", 1, "    odometry: {speed_scale: 0.01}\n"))).key(),
            "vehicles[0].odometry.speed_scale");
  EXPECT_EQ(load_error(base(car("a", 1, "    odometry: {speed_scale_error: 0.5}\n"))).key(),
            "vehicles[0].odometry.speed_scale_error");
  EXPECT_EQ(load_error(base(car("a", 1), "global_pose: {sigma_xy_m: -1}\n")).key(), "global_pose.sigma_xy_m");
  EXPECT_EQ(load_error(base("  - {name: a, vehicle_id: 1}\n")).key(), "vehicles[0].ego");
  EXPECT_EQ(load_error(base(car("a", 1), "ego: {profile: [{duration_s: 1}]}\n")).key(), "ego");
  EXPECT_EQ(load_error(base(car("a", 1), "shared_frame: {origin: {latitude_deg: 95, longitude_deg: 0}}\n")).key(),
            "shared_frame.origin.latitude_deg");
  EXPECT_EQ(load_error(base(car("a", 1), "shared_frame: {}\n")).key(), "shared_frame.origin");
  EXPECT_EQ(load_error(base(car("a", 1, "    sensors: {radars: [{period_s: 0}]}\n"))).key(),
            "vehicles[0].sensors.radars[0].period_s");
  // The profile's own check names the vehicle.
  const ConfigError e = load_error(base(car("a", 1) + "  - name: b\n    ego: {profile: [{duration_s: 1, speed_mps: 5}], initial_speed_mps: 200}\n"));
  EXPECT_NE(std::string(e.what()).find("vehicles[1].ego.initial_speed_mps"), std::string::npos) << e.what();
}

struct PfsRun {
  int status = -1;
  std::string out, err;
};

PfsRun pfs(const TempDir& dir, const std::string& args) {
  const std::string out = dir.file("stdout.txt"), err = dir.file("stderr.txt");
  const std::string cmd = "'" PFS_BINARY_DIR "/service/pfs' " + args + " >'" + out + "' 2>'" + err + "'";
  const int rc = std::system(cmd.c_str());
  PfsRun r;
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.out = pfsd::testing::read_file(out);
  r.err = pfsd::testing::read_file(err);
  return r;
}

TEST(PfsSimVehicle, PicksAVehicleOrAllAndNamesTheChoicesOtherwise) {
  TempDir dir;
  PfsRun r = pfs(dir, "sim left_turn_v2v --vehicle nobody --dry-run");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("--vehicle"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("no vehicle 'nobody'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("0 = ego, 1 = right"), std::string::npos) << r.err;
  EXPECT_NE(pfs(dir, "sim left_turn --vehicle 1 --dry-run").status, 0);  // one vehicle only

  r = pfs(dir, "sim left_turn_v2v --vehicle right --dry-run --duration 0.2");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("vehicle 1 'right' (vehicle_id 2)"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("[right]"), std::string::npos);
  EXPECT_EQ(r.out.find("[ego]"), std::string::npos);
  EXPECT_NE(r.out.find("rt/vehicle/global_pose"), std::string::npos);

  r = pfs(dir, "sim left_turn_v2v --vehicle all --dry-run --duration 0.2");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("[right]"), std::string::npos);
  EXPECT_NE(r.out.find("[ego]"), std::string::npos);
  EXPECT_NE(r.out.find("2 vehicle(s)"), std::string::npos) << r.out;

  r = pfs(dir, "sim --list");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("vehicles"), std::string::npos);
}

}  // namespace
}  // namespace pfsd
