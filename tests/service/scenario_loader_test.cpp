// Scenario files: every shipped scene loads, is plausible (length, sensors, the car never drives
// through an object), simulates; a malformed file gets an error naming file, line and key.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>

#include "pfs/sim/ground_truth.hpp"
#include "pfs/sim/simulator.hpp"
#include "pfsd/formats/scenario_loader.hpp"
#include "pfsd/config/yaml_reader.hpp"

namespace pfsd {
namespace {

namespace fs = std::filesystem;
using pfs::Vec2;

std::vector<fs::path> shipped() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(fs::path(PFS_SOURCE_DIR) / "config" / "scenarios"))
    if (e.path().extension() == ".yaml") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// Cells of the car's footprint (shrunk by 5 cm) that some object covers, worst over the run.
int worst_collision_cells(const pfs::sim::Scenario& sc, double* when_s) {
  pfs::sim::SceneGeometry g(sc.world);
  pfs::sim::EgoTrajectory traj(sc.ego);
  int worst = 0;
  cv::Mat occ;
  pfs::sim::GridGeometry grid;
  grid.width = grid.height = 120;
  grid.resolution_m = 0.1;
  grid.origin_m = Vec2(-6.0, -6.0);
  const auto& v = sc.vehicle;
  for (double t = 0.0; t <= sc.duration_s; t += 0.1) {
    g.set_time(t);
    grid.frame_in_world = traj.state_at(t).pose_in_world;  // the grid's axes are the car's
    pfs::sim::occupancy_mask(g, grid, occ);
    int hit = 0;
    for (int row = 0; row < grid.height; ++row) {
      for (int col = 0; col < grid.width; ++col) {
        const Vec2 p = grid.origin_m + Vec2((col + 0.5) * grid.resolution_m, (row + 0.5) * grid.resolution_m);
        const bool in_car = p.x() > -v.rear_overhang_m + 0.05 && p.x() < v.length_m - v.rear_overhang_m - 0.05 &&
                            std::abs(p.y()) < 0.5 * v.width_m - 0.05;
        if (in_car && occ.at<std::uint8_t>(row, col) != 0) ++hit;
      }
    }
    if (hit > worst) {
      worst = hit;
      *when_s = t;
    }
  }
  return worst;
}

TEST(ScenarioLoader, EveryShippedSceneLoadsAndIsDrivable) {
  const auto files = shipped();
  std::set<std::string> names;
  for (const auto& f : files) {
    SCOPED_TRACE(f.string());
    pfs::sim::Scenario sc;
    ASSERT_NO_THROW(sc = load_scenario(f.string()));
    names.insert(sc.name);
    EXPECT_EQ(sc.name, f.stem().string());
    EXPECT_FALSE(sc.description.empty());
    EXPECT_GE(sc.duration_s, 20.0);
    EXPECT_LE(sc.duration_s, 60.0);
    EXPECT_FALSE(sc.radars.empty());
    pfs::sim::EgoTrajectory traj(sc.ego);
    EXPECT_GE(traj.duration_s(), sc.duration_s);  // the car drives the whole scene
    double when_s = 0.0;
    EXPECT_EQ(worst_collision_cells(sc, &when_s), 0) << "the car hits an object at t = " << when_s << " s";
  }
  for (const char* n : {"country_road", "construction_site", "inner_city", "inner_city_stereo", "left_turn", "roundabout"})
    EXPECT_EQ(names.count(n), 1u) << n;
}

TEST(ScenarioLoader, ScenesHaveTheSensorsOfThePaper) {
  const auto country = load_scenario(resolve_scenario("country_road"));
  ASSERT_EQ(country.radars.size(), 1u);
  EXPECT_NEAR(country.radars[0].fov_azimuth_rad, 17.0 * pfs::sim::kDegToRad, 1e-12);
  EXPECT_EQ(country.radars[0].period_ns, 65'000'000);
  EXPECT_TRUE(country.cameras.empty());
  EXPECT_TRUE(load_scenario(resolve_scenario("inner_city")).cameras.empty());
  for (const char* n : {"inner_city_stereo", "left_turn", "roundabout"}) {
    const auto sc = load_scenario(resolve_scenario(n));
    ASSERT_EQ(sc.cameras.size(), 1u) << n;
    EXPECT_GE(sc.cameras[0].period_ns, 33'000'000) << n;  // 15..30 Hz
    EXPECT_LE(sc.cameras[0].period_ns, 67'000'000) << n;
  }
  // The roundabout is driven all the way round: one segment turns by more than 360 deg.
  const auto round = load_scenario(resolve_scenario("roundabout"));
  double ring_rad = 0.0;
  for (const auto& s : round.ego.segments) ring_rad = std::max(ring_rad, s.yaw_rate_radps * s.duration_s);
  EXPECT_GT(ring_rad, 2.0 * M_PI);
  // The inner-city scenes share one world.
  const auto a = load_scenario(resolve_scenario("inner_city"));
  const auto b = load_scenario(resolve_scenario("inner_city_stereo"));
  EXPECT_EQ(a.world.boxes.size(), b.world.boxes.size());
  EXPECT_EQ(a.world.polylines.size(), b.world.polylines.size());
  EXPECT_EQ(a.world.circles.size(), b.world.circles.size());
}

TEST(ScenarioLoader, ShippedScenesSimulate) {
  for (const auto& f : shipped()) {
    SCOPED_TRACE(f.string());
    auto sc = load_scenario(f.string());
    sc.duration_s = 1.0;
    pfs::sim::Simulator sim(sc, pfs::sim::SimulatorOptions{});
    pfs::sim::SimEvent e;
    std::size_t radar_detections = 0, events = 0;
    while (sim.next(e)) {
      ++events;
      if (e.radar_scan != nullptr) radar_detections += e.radar_scan->detections.size();
    }
    EXPECT_GT(events, 100u);
    EXPECT_GT(radar_detections, 10u);  // every scene has something in front of the radar
  }
}

TEST(ScenarioLoader, ListAndResolveFindTheShippedScenes) {
  const auto list = list_scenarios();
  std::set<std::string> names;
  for (const auto& i : list) {
    names.insert(i.name);
    EXPECT_GT(i.duration_s, 0.0) << i.name << ": " << i.description;
  }
  EXPECT_GE(names.size(), 6u);
  EXPECT_EQ(names.count("roundabout"), 1u);
  EXPECT_TRUE(fs::exists(resolve_scenario("roundabout.yaml")));
  EXPECT_THROW(resolve_scenario("no_such_scene"), ConfigError);
}

// Runs a shipped scene to `until_s` (the stereo downscaled to keep the test quick) and returns
// the ground truth on an 80 m x 80 m window around the car at 0.16 m, the paper's grid.
struct SceneTruth {
  std::unique_ptr<pfs::sim::Simulator> sim;
  pfs::sim::GridGeometry grid;
  cv::Mat mask;
  bool reachable(const Vec2& world) const {
    const Vec2 local = grid.frame_in_world.inverse_transform(world) - grid.origin_m;
    const int col = static_cast<int>(local.x() / grid.resolution_m);
    const int row = static_cast<int>(local.y() / grid.resolution_m);
    return mask.at<std::uint8_t>(row, col) != 0;
  }
  bool seen(const Vec2& world) const { return sim->coverage()->covered(world); }
};

SceneTruth run_scene(const std::string& name, double until_s) {
  auto sc = load_scenario(resolve_scenario(name));
  for (auto& c : sc.cameras) {
    c.width_px /= 2;
    c.height_px /= 2;
    c.fx_px /= 2;
    c.fy_px /= 2;
    c.cx_px = 0.5 * (c.width_px - 1.0);
    c.cy_px = 0.5 * (c.height_px - 1.0);
  }
  SceneTruth t;
  t.sim = std::make_unique<pfs::sim::Simulator>(sc, pfs::sim::SimulatorOptions{});
  pfs::sim::SimEvent e;
  while (t.sim->time_s() < until_s && t.sim->next(e)) {
  }
  const pfs::Pose2 ego = t.sim->true_ego_state().pose_in_world;
  t.grid.width = t.grid.height = 500;
  t.grid.resolution_m = 0.16;
  t.grid.origin_m = Vec2(-40.0, -40.0);
  t.grid.frame_in_world = pfs::Pose2{ego.x_m, ego.y_m, 0.0};
  t.sim->ground_truth(t.grid, t.mask);
  return t;
}

TEST(ScenarioSemantics, CountryRoadRightSideIsNeverSeen) {
  const SceneTruth t = run_scene("country_road", 30.0);
  const pfs::Pose2 ego = t.sim->true_ego_state().pose_in_world;
  for (double x : {-30.0, -10.0, 0.0, 10.0, 30.0}) {
    EXPECT_FALSE(t.seen(ego.transform(Vec2(x, -8.0)))) << x;   // right of the road
    EXPECT_TRUE(t.seen(ego.transform(Vec2(x, 3.5)))) << x;     // the oncoming lane
    EXPECT_TRUE(t.reachable(ego.transform(Vec2(x, 0.0)))) << x;
    EXPECT_FALSE(t.reachable(ego.transform(Vec2(x, -8.0)))) << x;
  }
}

TEST(ScenarioSemantics, LeftTurnPlazaIsSeenButUnreachable) {
  const SceneTruth t = run_scene("left_turn", 20.6);
  for (const Vec2& plaza : {Vec2(-12.0, 12.0), Vec2(-20.0, 10.0), Vec2(-32.0, 15.0)}) {
    EXPECT_TRUE(t.seen(plaza)) << plaza.transpose();
    EXPECT_FALSE(t.reachable(plaza)) << plaza.transpose();
  }
  EXPECT_TRUE(t.reachable(Vec2(1.75, 40.0)));   // ahead, north arm
  EXPECT_TRUE(t.reachable(Vec2(-1.75, 10.0)));  // the other lane
  EXPECT_TRUE(t.reachable(Vec2(-20.0, 0.0)));   // the road it came along
}

TEST(ScenarioSemantics, ConstructionSiteObstaclesCanBeDrivenRound) {
  const SceneTruth t = run_scene("construction_site", 6.0);  // the car is beside the barrel
  const Vec2 barrel(70.0, 3.0);
  EXPECT_FALSE(t.reachable(barrel));
  // Free on both sides and in front; the patch right behind it stays in its radar shadow.
  for (const Vec2& d : {Vec2(0.0, 1.3), Vec2(0.0, -1.3), Vec2(-1.5, 0.0)})
    EXPECT_TRUE(t.reachable(barrel + d)) << d.transpose();
  // The posts stand 5 m apart, so the strip up to the site fence is reachable; beyond is not.
  EXPECT_TRUE(t.reachable(Vec2(60.0, 7.0)));
  EXPECT_FALSE(t.reachable(Vec2(60.0, 9.5)));
}

class MalformedScene : public ::testing::Test {
 protected:
  // Writes `text` to a temporary file and returns the error loading it gives.
  ConfigError load_error(const std::string& text) {
    path_ = (fs::temp_directory_path() / ("pfs_bad_scene_" + std::to_string(::getpid()) + ".yaml")).string();
    {
      std::ofstream out(path_);
      out << text;
    }
    try {
      load_scenario(path_);
    } catch (const ConfigError& e) {
      return e;
    }
    ADD_FAILURE() << "no error for:\n" << text;
    return ConfigError("", 0, "", "");
  }
  void TearDown() override { fs::remove(path_); }
  std::string path_;
};

constexpr const char* kGood =
    "duration_s: 20\n"                                  // 1
    "ego:\n"                                            // 2
    "  initial_speed_mps: 5\n"                          // 3
    "  profile:\n"                                      // 4
    "    - {duration_s: 20, speed_mps: 5}\n"            // 5
    "sensors:\n"                                        // 6
    "  radars:\n"                                       // 7
    "    - {fov_azimuth_deg: 17}\n"                     // 8
    "world:\n"                                          // 9
    "  circles:\n"                                      // 10
    "    - {center: [10, 0], radius_m: 0.5}\n";         // 11

TEST_F(MalformedScene, GoodBaseLoads) {
  std::ofstream(fs::temp_directory_path() / "pfs_good_scene.yaml") << kGood;
  const auto sc = load_scenario((fs::temp_directory_path() / "pfs_good_scene.yaml").string());
  EXPECT_EQ(sc.name, "pfs_good_scene");
  EXPECT_EQ(sc.world.circles.size(), 1u);
  fs::remove(fs::temp_directory_path() / "pfs_good_scene.yaml");
}

TEST_F(MalformedScene, RadarDetectionFallOffKeysLoadAndAreChecked) {
  std::string text = kGood;
  text.replace(text.find("{fov_azimuth_deg: 17}"), 21,
               "{fov_azimuth_deg: 17, full_detection_range_fraction: 0.5, reference_rcs_dbsm: 5}");
  const fs::path good = fs::temp_directory_path() / "pfs_falloff_scene.yaml";
  std::ofstream(good) << text;
  const auto sc = load_scenario(good.string());
  fs::remove(good);
  ASSERT_EQ(sc.radars.size(), 1u);
  EXPECT_DOUBLE_EQ(sc.radars[0].full_detection_range_fraction, 0.5);
  EXPECT_DOUBLE_EQ(sc.radars[0].reference_rcs_dbsm, 5.0);
  text.replace(text.find("0.5,"), 3, "1.5");
  EXPECT_EQ(load_error(text).key(), "sensors.radars[0].full_detection_range_fraction");
}

TEST_F(MalformedScene, UnknownKeyNamesFileLineAndKey) {
  std::string text = kGood;
  text.replace(text.find("radius_m"), 8, "radius");
  const ConfigError e = load_error(text);
  EXPECT_EQ(e.file(), path_);
  EXPECT_EQ(e.line(), 11);
  EXPECT_EQ(e.key(), "world.circles[0].radius");
  EXPECT_NE(std::string(e.what()).find(path_ + ":11"), std::string::npos) << e.what();
}

TEST_F(MalformedScene, OutOfRangeValue) {
  std::string text = kGood;
  text.replace(text.find("17"), 2, "400");
  const ConfigError e = load_error(text);
  EXPECT_EQ(e.line(), 8);
  EXPECT_EQ(e.key(), "sensors.radars[0].fov_azimuth_deg");
}

TEST_F(MalformedScene, WrongTypeAndBadPoint) {
  std::string text = kGood;
  text.replace(text.find("duration_s: 20\n"), 15, "duration_s: long\n");
  ConfigError e = load_error(text);
  EXPECT_EQ(e.line(), 1);
  EXPECT_EQ(e.key(), "duration_s");
  text = kGood;
  text.replace(text.find("[10, 0]"), 7, "[10]");
  e = load_error(text);
  EXPECT_EQ(e.line(), 11);
  EXPECT_EQ(e.key(), "world.circles[0].center");
}

TEST_F(MalformedScene, MissingProfileAndUnparsableYaml) {
  std::string text = kGood;
  text.replace(text.find("  profile:\n"), std::string("  profile:\n    - {duration_s: 20, speed_mps: 5}\n").size(), "");
  ConfigError e = load_error(text);
  EXPECT_EQ(e.key(), "ego.profile");
  EXPECT_EQ(e.line(), 3);  // the ego mapping starts at its first key
  e = load_error("duration_s: 20\nego: {profile: [\n");
  EXPECT_EQ(e.file(), path_);
  EXPECT_GT(e.line(), 0);
}

}  // namespace
}  // namespace pfsd
