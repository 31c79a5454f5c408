// The simulated radar: walls at the right range and angle, mounting and vehicle pose applied,
// Doppler of static and moving targets, misses and clutter.
#include <gtest/gtest.h>

#include <cmath>

#include "pfs/sim/scene_geometry.hpp"
#include "pfs/sim/sensor_models.hpp"

namespace pfs::sim {
namespace {

RadarSimOptions quiet_radar() {
  RadarSimOptions o;
  o.clutter_per_scan = 0.0;
  o.detection_probability = 1.0;
  return o;
}

World wall_at_x(double x_m) {
  World w;
  w.polylines.push_back({{Vec2(x_m, -40.0), Vec2(x_m, 40.0)}, false, 2.0, 0.2, 10.0});
  return w;
}

EgoState at_origin(double speed_mps = 0.0) {
  EgoState e;
  e.speed_mps = speed_mps;
  return e;
}

TEST(SimRadar, SeesWallAheadAtRightRangeAndAngle) {
  const RadarSimOptions o = quiet_radar();
  SceneGeometry g(wall_at_x(50.0));
  RadarModel radar(o, 7);
  RadarScan scan;
  radar.simulate(g, at_origin(), 123, scan, nullptr);
  EXPECT_EQ(scan.stamp_ns, 123);
  const double expected_x = 50.0 - o.mounting.x_m;  // perpendicular distance from the sensor
  ASSERT_EQ(scan.detections.size(), static_cast<std::size_t>(std::ceil(o.fov_azimuth_rad / o.ray_spacing_rad)));
  double mean_err = 0.0;
  for (const auto& d : scan.detections) {
    EXPECT_LE(std::abs(d.azimuth_rad), 0.5 * o.fov_azimuth_rad + 5 * o.azimuth_sigma_rad);
    // range * cos(azimuth) is the perpendicular distance to the wall.
    const double err = d.range_m * std::cos(d.azimuth_rad) - expected_x;
    EXPECT_LT(std::abs(err), 5.0 * o.range_sigma_m + expected_x * 5.0 * o.azimuth_sigma_rad * 0.2);
    mean_err += err;
  }
  mean_err /= static_cast<double>(scan.detections.size());
  EXPECT_LT(std::abs(mean_err), 0.1);
}

TEST(SimRadar, MountingYawAndVehiclePoseAreApplied) {
  // A post 20 m from the sensor along the direction the radar looks, with the radar turned
  // 30 deg left on a vehicle heading 90 deg (north): the post must show up at azimuth ~0.
  RadarSimOptions o = quiet_radar();
  o.mounting = MountingPose{2.0, 0.5, 0.5, 0.0, 0.0, 30.0 * kDegToRad};
  o.azimuth_sigma_rad = 0.0;
  o.range_sigma_m = 0.0;
  EgoState ego;
  ego.pose_in_world = Pose2{10.0, -5.0, M_PI / 2};
  const Vec2 sensor = ego.pose_in_world.transform(Vec2(2.0, 0.5));
  const double look = M_PI / 2 + 30.0 * kDegToRad;
  World w;
  const double radius = 0.3;
  w.circles.push_back({sensor + 20.0 * Vec2(std::cos(look), std::sin(look)), radius, 1.0, 5.0});
  SceneGeometry g(w);
  RadarModel radar(o, 1);
  RadarScan scan;
  radar.simulate(g, ego, 0, scan, nullptr);
  ASSERT_FALSE(scan.detections.empty());
  for (const auto& d : scan.detections) {
    EXPECT_LT(std::abs(d.azimuth_rad), std::asin(radius / 19.7) + o.ray_spacing_rad);
    // Noise-free: the ray at this azimuth meets the circle at d cos(az) - sqrt(r^2 - d^2 sin^2(az)).
    const double sa = 20.0 * std::sin(d.azimuth_rad);
    EXPECT_NEAR(d.range_m, 20.0 * std::cos(d.azimuth_rad) - std::sqrt(radius * radius - sa * sa), 1e-6);
  }
  // Nothing is detected when the post is placed on the other side of the vehicle.
  World behind;
  behind.circles.push_back({sensor - 20.0 * Vec2(std::cos(look), std::sin(look)), radius, 1.0, 5.0});
  SceneGeometry g2(behind);
  radar.simulate(g2, ego, 0, scan, nullptr);
  EXPECT_TRUE(scan.detections.empty());
}

TEST(SimRadar, StaticTargetsHaveZeroCompensatedDopplerMovingOnesNot) {
  RadarSimOptions o = quiet_radar();
  o.fov_azimuth_rad = 30.0 * kDegToRad;
  const double v_ego = 10.0, v_car = 15.0;
  World w = wall_at_x(80.0);
  MovingObject car;
  car.path_m = {Vec2(20.0, 0.0), Vec2(500.0, 0.0)};
  car.speed_mps = v_car;
  w.movers.push_back(car);
  SceneGeometry g(w);
  g.set_time(0.0);
  RadarModel radar(o, 3);
  RadarScan scan;
  radar.simulate(g, at_origin(v_ego), 0, scan, nullptr);
  int n_car = 0, n_wall = 0;
  for (const auto& d : scan.detections) {
    // Ego compensation by hand: add the sensor's own speed along the line of sight.
    const double compensated = d.range_rate_mps + v_ego * std::cos(d.azimuth_rad);
    if (d.range_m < 30.0) {
      ++n_car;  // the car's rear at x = 20 - 2.25
      EXPECT_NEAR(d.range_rate_mps, (v_car - v_ego) * std::cos(d.azimuth_rad), 5 * o.range_rate_sigma_mps);
      EXPECT_NEAR(compensated, v_car * std::cos(d.azimuth_rad), 5 * o.range_rate_sigma_mps);
    } else {
      ++n_wall;
      EXPECT_NEAR(d.range_rate_mps, -v_ego * std::cos(d.azimuth_rad), 5 * o.range_rate_sigma_mps);
      EXPECT_NEAR(compensated, 0.0, 5 * o.range_rate_sigma_mps);
    }
  }
  EXPECT_GT(n_car, 3);
  EXPECT_GT(n_wall, 10);
}

TEST(SimRadar, MissesAndClutterFollowTheirRates) {
  RadarSimOptions o;
  o.detection_probability = 0.6;
  o.clutter_per_scan = 4.0;
  SceneGeometry g(wall_at_x(50.0));
  RadarModel radar(o, 11);
  RadarScan scan;
  const double n_rays = std::ceil(o.fov_azimuth_rad / o.ray_spacing_rad);
  double wall = 0.0, clutter = 0.0;
  const int n_scans = 400;
  for (int i = 0; i < n_scans; ++i) {
    radar.simulate(g, at_origin(), i, scan, nullptr);
    for (const auto& d : scan.detections) {
      if (std::abs(d.range_m * std::cos(d.azimuth_rad) - 46.3) < 2.0) wall += 1;
      else clutter += 1;
    }
  }
  EXPECT_NEAR(wall / (n_scans * n_rays), 0.6, 0.03);
  // Clutter lands anywhere in [range_min, range_max]; about 2.7% of it near the wall.
  EXPECT_NEAR(clutter / n_scans, 4.0 * (1.0 - 4.0 / 149.5), 0.3);
}

TEST(SimRadar, LowObjectsAreInvisibleAndDoNotOcclude) {
  RadarSimOptions o = quiet_radar();
  o.min_object_height_m = 0.3;
  World w = wall_at_x(50.0);
  w.polylines.push_back({{Vec2(20.0, -40.0), Vec2(20.0, 40.0)}, false, 0.15, 0.2, 0.0});  // a curb
  SceneGeometry g(w);
  RadarModel radar(o, 5);
  RadarScan scan;
  radar.simulate(g, at_origin(), 0, scan, nullptr);
  ASSERT_FALSE(scan.detections.empty());
  for (const auto& d : scan.detections) EXPECT_GT(d.range_m, 40.0);
}

TEST(SimRadar, DetectionListIsCappedToNearest) {
  RadarSimOptions o = quiet_radar();
  o.max_detections = 10;
  World w = wall_at_x(50.0);
  w.circles.push_back({Vec2(20.0, 0.0), 0.5, 1.0, 0.0});
  SceneGeometry g(w);
  RadarModel radar(o, 5);
  RadarScan scan;
  radar.simulate(g, at_origin(), 0, scan, nullptr);
  ASSERT_EQ(scan.detections.size(), 10u);
  int near = 0;
  for (const auto& d : scan.detections) near += d.range_m < 20.0 ? 1 : 0;
  EXPECT_GE(near, 5);  // the post's echoes survive the cap before the far wall's
}

TEST(SimRadar, DetectionProbabilityFallsWithRangeAsTheRadarEquation) {
  RadarSimOptions o;  // 150 m, full detection of a -10 dBsm target to 45 m
  EXPECT_DOUBLE_EQ(radar_detection_probability(o, 10.0, -10.0), 0.9);
  EXPECT_DOUBLE_EQ(radar_detection_probability(o, 45.0, -10.0), 0.9);
  EXPECT_NEAR(radar_detection_probability(o, std::sqrt(45.0 * 150.0), -10.0), 0.45, 1e-9);
  EXPECT_DOUBLE_EQ(radar_detection_probability(o, 150.0, -10.0), 0.0);
  // 40 dB more RCS is a target 10 times nearer: 150 m then counts as 15 m.
  EXPECT_DOUBLE_EQ(radar_detection_probability(o, 150.0, 30.0), 0.9);
  EXPECT_NEAR(radar_detection_probability(o, 100.0, 30.0),
              radar_detection_probability(o, 10.0, -10.0), 1e-12);
  // No-return beams vouch for free space only as far as P_d >= 0.9.
  EXPECT_DOUBLE_EQ(radar_free_evidence_range_m(o), 45.0);
  o.detection_probability = 1.0;
  EXPECT_NEAR(radar_detection_probability(o, radar_free_evidence_range_m(o), -10.0), 0.9, 1e-9);
  o.full_detection_range_fraction = 1.0;
  EXPECT_DOUBLE_EQ(radar_free_evidence_range_m(o), 150.0);
}

TEST(SimRadar, FarWeakTargetsAreMissedMoreOften) {
  RadarSimOptions o = quiet_radar();
  World w;  // a -10 dBsm wall: the reference target
  w.polylines.push_back({{Vec2(100.0, -40.0), Vec2(100.0, 40.0)}, false, 2.0, 0.2, -10.0});
  SceneGeometry g(w);
  RadarModel radar(o, 3);
  RadarScan scan;
  const double n_rays = std::ceil(o.fov_azimuth_rad / o.ray_spacing_rad);
  double hits = 0.0;
  for (int i = 0; i < 200; ++i) {
    radar.simulate(g, at_origin(), i, scan, nullptr);
    hits += static_cast<double>(scan.detections.size());
  }
  const double expected = radar_detection_probability(o, 100.0 - o.mounting.x_m, -10.0);
  EXPECT_LT(expected, 0.6);
  EXPECT_NEAR(hits / (200 * n_rays), expected, 0.05);
}

TEST(SimRadar, GroundTruthCoverageOfANoReturnBeamEndsWhereDetectionIsNoLongerSure) {
  RadarSimOptions o = quiet_radar();  // detection_probability 1: vouches to about 60 m
  SceneGeometry empty(World{});
  RadarModel radar(o, 1);
  RadarScan scan;
  CoverageMap coverage(Vec2(-10.0, -40.0), Vec2(200.0, 40.0), 0.5);
  radar.simulate(empty, at_origin(), 0, scan, &coverage);
  const double vouched_m = radar_free_evidence_range_m(o);
  ASSERT_GT(vouched_m, 45.0);
  ASSERT_LT(vouched_m, 70.0);
  const double sensor_x = o.mounting.x_m;
  EXPECT_TRUE(coverage.covered(Vec2(sensor_x + vouched_m - 2.0, 0.0)));
  EXPECT_FALSE(coverage.covered(Vec2(sensor_x + vouched_m + 2.0, 0.0)));
  EXPECT_FALSE(coverage.covered(Vec2(140.0, 0.0)));
  // A detected wall beyond that range: seen up to it.
  SceneGeometry wall(wall_at_x(100.0));
  coverage.clear();
  for (int i = 0; i < 20; ++i) radar.simulate(wall, at_origin(), i, scan, &coverage);
  EXPECT_TRUE(coverage.covered(Vec2(95.0, 0.0)));
  EXPECT_FALSE(coverage.covered(Vec2(102.0, 0.0)));
}

TEST(SimGeometry, RaySegmentAndCircleIntersections) {
  EXPECT_NEAR(intersect_segment(Vec2(0, 0), Vec2(1, 0), Vec2(5, -1), Vec2(5, 1)), 5.0, 1e-12);
  EXPECT_TRUE(std::isinf(intersect_segment(Vec2(0, 0), Vec2(-1, 0), Vec2(5, -1), Vec2(5, 1))));
  EXPECT_TRUE(std::isinf(intersect_segment(Vec2(0, 0), Vec2(1, 0), Vec2(5, 1), Vec2(5, 2))));
  EXPECT_NEAR(intersect_circle(Vec2(0, 0), Vec2(1, 0), Vec2(10, 0), 2.0), 8.0, 1e-12);
  EXPECT_NEAR(intersect_circle(Vec2(10, 0), Vec2(1, 0), Vec2(10, 0), 2.0), 2.0, 1e-12);
  EXPECT_TRUE(std::isinf(intersect_circle(Vec2(0, 0), Vec2(0, 1), Vec2(10, 0), 2.0)));
}

}  // namespace
}  // namespace pfs::sim
