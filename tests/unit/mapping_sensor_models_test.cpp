// Radar and stereo inverse sensor models and their fusion, on synthetic scenes with a known
// answer: a wall at a known range, a box on a flat ground plane rendered analytically.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "pfs/mapping/grid_mapper.hpp"

namespace pfs {
namespace {

constexpr StampNs kMs = 1'000'000;
constexpr double kDeg = M_PI / 180.0;

EgoMotion ego(StampNs t, double v, double w = 0.0) {
  EgoMotion m;
  m.stamp_ns = t;
  m.speed_mps = v;
  m.yaw_rate_radps = w;
  return m;
}

// A mapper with ego-motion at 100 Hz over [0, 1 s] at constant speed / yaw rate.
GridMapper make_mapper(const GridMapperOptions& o, const Pose2& start, double v = 0.0,
                       double w = 0.0) {
  GridMapper m(o, start);
  for (int i = 0; i <= 100; ++i) EXPECT_EQ(m.add_ego_motion(ego(i * 10 * kMs, v, w)), SampleError::kNone);
  return m;
}

RadarScan narrow_radar() {
  RadarScan s;
  s.mounting = {3.5, 0.0, 0.5, 0.0, 0.0, 0.0};  // front bumper
  s.fov_azimuth_rad = 17.0 * kDeg;
  s.fov_elevation_rad = 0.0;
  s.range_min_m = 0.5;
  s.range_max_m = 200.0;
  s.range_accuracy_m = 0.25;
  s.azimuth_accuracy_rad = 0.5 * kDeg;
  return s;
}

// Detections of the line x = wall_x (in the sensor frame) across the FOV, every `step` rad.
void add_wall(RadarScan& s, double wall_x_m, double step_rad, double range_rate_mps = 0.0) {
  const double half = 0.5 * s.fov_azimuth_rad;
  for (double az = -half; az <= half + 1e-12; az += step_rad) {
    RadarDetection d;
    d.azimuth_rad = az;
    d.range_m = wall_x_m / std::cos(az);
    d.range_rate_mps = range_rate_mps * std::cos(az);
    if (d.range_m <= s.range_max_m) s.detections.push_back(d);
  }
}

double p_occ(const GridMapper& m, const Vec2& p_world) {
  return probability_from_log_odds(m.grid().log_odds_at(p_world));
}

TEST(RadarModelTest, WallAtKnownRangeIsOccupiedWithFreeBeforeAndUnknownBehind) {
  const Pose2 start{10.0, -5.0, 0.7};  // not at the origin, not axis-aligned
  GridMapper m = make_mapper({}, start);
  RadarScan s = narrow_radar();
  s.stamp_ns = 500 * kMs;
  add_wall(s, 20.0, 0.25 * kDeg);
  const MapperUpdate u = m.insert_radar(s);
  ASSERT_TRUE(u.ok()) << to_string(u.error);
  const Pose2 sensor = start.compose({3.5, 0.0, 0.0});
  const auto at = [&](double x, double y) { return sensor.transform({x, y}); };
  // On the wall, across the FOV (but inside its edges).
  for (double y = -2.5; y <= 2.5; y += 0.25) {
    EXPECT_GT(p_occ(m, at(20.0, y)), 0.65) << "wall at y=" << y;
  }
  // Free before it along the boresight and off-axis, stopping before the occupied footprint.
  for (double x = 1.0; x <= 19.0; x += 0.2) {
    EXPECT_LT(p_occ(m, at(x, 0.0)), 0.45) << "free at x=" << x;
    EXPECT_LT(p_occ(m, at(x, 0.1 * x)), 0.45) << "free at x=" << x;
  }
  // Free right up to the occupied footprint (2.25 sigma of 0.25 m, 0.57 m before the wall), no
  // strip of neither in between; occupied at the wall.
  EXPECT_LT(p_occ(m, at(19.3, 0.0)), 0.45);
  EXPECT_GT(p_occ(m, at(19.9, 0.0)), 0.5);
  // Unknown behind: nothing beyond the occupied footprint (2.25 sigma of 0.25 m + a cell).
  for (double x = 21.0; x <= 40.0; x += 0.2) EXPECT_EQ(m.grid().log_odds_at(at(x, 0.0)), 0) << x;
  // Unknown outside the FOV.
  EXPECT_EQ(m.grid().log_odds_at(at(10.0, 5.0)), 0);
  EXPECT_EQ(m.grid().log_odds_at(at(10.0, -5.0)), 0);
  // Unknown before the minimum range: the sensor's own cell.
  EXPECT_EQ(m.grid().log_odds_at(at(0.2, 0.0)), 0);
}

TEST(RadarModelTest, WideShortRangeRadarMountedSideways) {
  GridMapper m = make_mapper({}, {});
  RadarScan s = narrow_radar();
  s.stamp_ns = 500 * kMs;
  s.mounting = {2.0, 0.9, 0.5, 0.0, 0.0, M_PI / 2};  // left side, looking left
  s.fov_azimuth_rad = 150.0 * kDeg;
  s.range_max_m = 30.0;
  add_wall(s, 8.0, 0.5 * kDeg);  // a wall 8 m to the left: y = 8.9 in the vehicle frame
  ASSERT_TRUE(m.insert_radar(s).ok());
  // Detections 0.5 deg apart are up to 0.2 m apart on the wall: a little weaker between them.
  for (double x = -10.0; x <= 14.0; x += 1.0) EXPECT_GT(p_occ(m, {2.0 + x, 8.9}), 0.6) << x;
  for (double y = 1.5; y <= 8.0; y += 0.3) EXPECT_LT(p_occ(m, {2.0, y}), 0.45) << y;
  for (double y = 9.8; y <= 20.0; y += 0.3) EXPECT_EQ(m.grid().log_odds_at({2.0, y}), 0) << y;
  EXPECT_EQ(m.grid().log_odds_at({2.0, -3.0}), 0);  // the right side is not seen
}

TEST(RadarModelTest, FreeToMaxRangeOnlyWhenTheOptionsSaySo) {
  for (bool option : {false, true}) {
    GridMapperOptions o;
    o.radar.free_when_no_detection = option;
    o.radar.no_detection_free_range_m = 15.0;
    GridMapper m = make_mapper(o, {});
    RadarScan s = narrow_radar();
    s.stamp_ns = 500 * kMs;  // no detections at all
    ASSERT_TRUE(m.insert_radar(s).ok());
    const LogOdds l = m.grid().log_odds_at({3.5 + 10.0, 0.0});
    if (option) {
      EXPECT_LT(l, 0);
      EXPECT_EQ(m.grid().log_odds_at({3.5 + 16.0, 0.0}), 0);  // capped at 15 m
    } else {
      EXPECT_EQ(l, 0);
    }
  }
}

TEST(RadarModelTest, AFullDetectionListSaysNothingBeyondItsFarthestDetection) {
  // Two detections near the left edge of the FOV at 10 m; the beams at the boresight saw
  // nothing. With a list capacity of 2 the list is full, so the sensor may have dropped a target
  // beyond 10 m: the boresight is free to 10 m only. With room in the list (capacity 3, or 0 =
  // never truncated) it is free to the range cap.
  for (const int capacity : {2, 3, 0}) {
    GridMapperOptions o;
    o.radar.no_detection_free_range_m = 30.0;
    o.radar.detection_list_capacity = capacity;
    GridMapper m = make_mapper(o, {});
    RadarScan s = narrow_radar();
    s.stamp_ns = 500 * kMs;
    for (const double az : {-7.0 * kDeg, -6.0 * kDeg}) {
      RadarDetection d;
      d.azimuth_rad = az;
      d.range_m = 10.0;
      s.detections.push_back(d);
    }
    ASSERT_TRUE(m.insert_radar(s).ok());
    EXPECT_LT(m.grid().log_odds_at({3.5 + 8.0, 0.0}), 0) << capacity;
    if (capacity == 2) {
      EXPECT_EQ(m.grid().log_odds_at({3.5 + 12.0, 0.0}), 0) << capacity;
      EXPECT_EQ(m.grid().log_odds_at({3.5 + 25.0, 0.0}), 0) << capacity;
    } else {
      EXPECT_LT(m.grid().log_odds_at({3.5 + 12.0, 0.0}), 0) << capacity;
      EXPECT_LT(m.grid().log_odds_at({3.5 + 25.0, 0.0}), 0) << capacity;
    }
  }
}

TEST(RadarModelTest, ADetectionShadowsTheBeamWidthSoMissedRaysDoNotSeeThroughAWall) {
  // A wall 20 m ahead, detections every 0.25 deg except two missed rays at the boresight.
  RadarScan s = narrow_radar();
  s.stamp_ns = 500 * kMs;
  s.azimuth_accuracy_rad = 0.1 * kDeg;
  add_wall(s, 20.0, 0.25 * kDeg);
  std::erase_if(s.detections, [](const RadarDetection& d) { return std::abs(d.azimuth_rad) < 0.3 * kDeg; });
  const Vec2 sensor(3.5, 0.0);
  for (double width : {1.0 * kDeg, 0.0}) {
    GridMapperOptions o;
    o.radar.beam_half_width_rad = width;
    GridMapper m = make_mapper(o, {});
    ASSERT_TRUE(m.insert_radar(s).ok());
    const LogOdds behind = m.grid().log_odds_at(sensor + Vec2(30.0, 0.0));
    if (width > 0.0) {
      EXPECT_EQ(behind, 0) << "the neighbours' beams hide what is behind the gap";
      for (double x = 2.0; x <= 18.0; x += 0.5) EXPECT_LT(m.grid().log_odds_at(sensor + Vec2(x, 0.0)), 0) << x;
    } else {
      // Only the detections' azimuth sigma: the beams of the gap run on through the wall.
      EXPECT_LT(behind, 0);
    }
  }
}

TEST(RadarModelTest, BeamsThatSawNothingAreWeaklyFreeAndAWallMissedNowAndThenStays) {
  GridMapperOptions o;
  o.radar.no_detection_miss_probability = 0.45;
  GridMapper m = make_mapper(o, {});
  RadarScan wall = narrow_radar();
  add_wall(wall, 20.0, 0.25 * kDeg);
  RadarScan empty = narrow_radar();
  // One scan that saw nothing: exactly one weak free update on the boresight, to the range limit.
  empty.stamp_ns = 10 * kMs;
  ASSERT_TRUE(m.insert_radar(empty).ok());
  const Vec2 sensor(3.5, 0.0);
  EXPECT_EQ(m.grid().log_odds_at(sensor + Vec2(10.0, 0.0)), log_odds_from_probability(0.45));
  EXPECT_EQ(m.grid().log_odds_at(sensor + Vec2(21.0, 0.0)), log_odds_from_probability(0.45));
  // Weaker than the free evidence before a detection.
  GridMapper d = make_mapper(o, {});
  wall.stamp_ns = 10 * kMs;
  ASSERT_TRUE(d.insert_radar(wall).ok());
  EXPECT_LT(d.grid().log_odds_at(sensor + Vec2(10.0, 0.0)), m.grid().log_odds_at(sensor + Vec2(10.0, 0.0)));
  // The wall is seen in one scan of four: it stays occupied, and more so over time.
  const Vec2 on_wall = sensor + Vec2(20.0, 0.0);
  double p_prev = 0.5;
  for (int cycle = 0; cycle < 5; ++cycle) {
    for (int k = 0; k < 4; ++k) {
      RadarScan& scan = k == 0 ? wall : empty;
      scan.stamp_ns = (20 + 40 * cycle + 10 * k) * kMs;
      ASSERT_TRUE(m.insert_radar(scan).ok());
    }
    const double p = p_occ(m, on_wall);
    EXPECT_GT(p, p_prev) << "cycle " << cycle;
    p_prev = p;
  }
  EXPECT_GT(p_prev, 0.65);
}

TEST(RadarModelTest, AWideFanIsFreeEverywhereInsideAlthoughNearBeamsStartLate) {
  // Near the sensor only every 2^k-th beam is cast; no cell inside the fan may be left out.
  GridMapper m = make_mapper({}, {});
  RadarScan s = narrow_radar();
  s.stamp_ns = 500 * kMs;
  s.fov_azimuth_rad = 150.0 * kDeg;
  s.range_max_m = 35.0;
  RadarDetection d;  // one detection on the boresight: stronger free before it, shadow behind
  d.range_m = 10.0;
  s.detections.push_back(d);
  RadarDetection near;  // a near one whose short beams the beams beside it cannot lean on
  near.range_m = 3.0;
  near.azimuth_rad = 30.0 * kDeg;
  s.detections.push_back(near);
  ASSERT_TRUE(m.insert_radar(s).ok());
  const Vec2 sensor(3.5, 0.0);
  const LogOdds weak = log_odds_from_probability(0.45);
  const LogOdds strong = log_odds_from_probability(0.4);
  const OccupancyGrid& g = m.grid();
  const auto l_of = [&](int c, int r) { return g.log_odds(c, r); };
  int checked = 0;
  for (int r = 0; r < g.height(); ++r) {
    for (int c = 0; c < g.width(); ++c) {
      const Vec2 p = g.cell_center_in_world(c, r) - sensor;
      const double range = p.norm(), az = std::atan2(p.y(), p.x());
      const double margin_rad = 0.2 / std::max(range, 0.2);  // a cell's half diagonal
      if (range < 1.0 || range > 34.5 || std::abs(az) > 75.0 * kDeg - margin_rad) continue;
      const bool shadow = std::abs(az) < 1.0 * kDeg + margin_rad;  // beam width of the detection
      if (shadow && range > 9.0) continue;  // footprint and what it hides
      const bool near_shadow = std::abs(az - 30.0 * kDeg) < 1.0 * kDeg + margin_rad;
      if (near_shadow && range > 2.0) continue;
      if (near_shadow) {  // before the near detection: free, the beam's or the neighbours'
        EXPECT_LE(l_of(c, r), weak);
        ++checked;
        continue;
      }
      const LogOdds l = g.log_odds(c, r);
      if (std::abs(az) < 1.0 * kDeg - margin_rad && range < 9.0) {
        EXPECT_EQ(l, strong) << "az " << az / kDeg << " r " << range;
      } else if (!shadow) {
        EXPECT_EQ(l, weak) << "az " << az / kDeg << " r " << range;
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 50000);
  for (double x = 11.0; x <= 30.0; x += 0.5) EXPECT_EQ(m.grid().log_odds_at(sensor + Vec2(x, 0.0)), 0);
}

TEST(RadarModelTest, StaticRangeRateOfARigidBody) {
  // Forward radar, straight driving: a static target ahead approaches at the speed.
  EXPECT_NEAR(static_range_rate_mps({3.5, 0, 0.5, 0, 0, 0}, {10.0, 0.0}, 0.0, 0.0), -10.0, 1e-12);
  EXPECT_NEAR(static_range_rate_mps({3.5, 0, 0.5, 0, 0, 0}, {10.0, 0.0}, 0.3, 0.0),
              -10.0 * std::cos(0.3), 1e-12);
  // Side radar at (2, 0.8) looking left while turning: v_sensor = (v - w y, w x) = (9.6, 1.0).
  EXPECT_NEAR(static_range_rate_mps({2.0, 0.8, 0.5, 0, 0, M_PI / 2}, {10.0, 0.5}, 0.0, 0.0), -1.0,
              1e-12);
}

TEST(RadarModelTest, MovingTargetIsRemovedStaticWorldKept) {
  // Driving at 10 m/s; a car 15 m ahead drives at the same speed (raw range rate 0), a wall at
  // 30 m ahead is static (raw range rate -10 m/s).
  GridMapper m = make_mapper({}, {}, 10.0);
  RadarScan s = narrow_radar();
  s.stamp_ns = 500 * kMs;
  s.detections.push_back({15.0, 0.0, 0.0, 0.0, 5.0});    // moving car
  s.detections.push_back({30.0, 0.05, 0.0, -10.0 * std::cos(0.05), 10.0});  // wall
  const MapperUpdate u = m.insert_radar(s);
  ASSERT_TRUE(u.ok());
  EXPECT_EQ(u.detections_moving, 1);
  const Pose2 sensor = Pose2{5.0, 0.0, 0.0}.compose({3.5, 0.0, 0.0});  // pose at 0.5 s
  EXPECT_GT(p_occ(m, sensor.transform({30.0 * std::cos(0.05), 30.0 * std::sin(0.05)})), 0.65);
  EXPECT_LE(m.grid().log_odds_at(sensor.transform({15.0, 0.0})), 0);  // not occupied
  // ... but it hides what is behind it.
  EXPECT_EQ(m.grid().log_odds_at(sensor.transform({22.0, 0.0})), 0);
  // With removal off the car is mapped.
  GridMapperOptions keep;
  keep.radar.moving_range_rate_threshold_mps = 0.0;
  GridMapper k = make_mapper(keep, {}, 10.0);
  ASSERT_TRUE(k.insert_radar(s).ok());
  EXPECT_GT(p_occ(k, sensor.transform({15.0, 0.0})), 0.65);
}

TEST(RadarModelTest, EachScanIsPlacedWithTheEgoPoseAtItsOwnStamp) {
  // Driving at 10 m/s while turning gently; two scans at different stamps see the same static
  // point; both must land on the same cell although the ego-motion ran ahead to 1 s.
  const double v = 10.0, w = 0.2;
  GridMapper m = make_mapper({}, {}, v, w);
  const Vec2 target(30.0, 3.0);
  double single = 0.0;
  for (StampNs t : {300 * kMs, 700 * kMs}) {
    const Pose2 ego_pose = integrate_ctrv({}, v, w, static_cast<double>(t) * 1e-9);
    const Pose2 sensor = ego_pose.compose({3.5, 0.0, 0.0});
    const Vec2 p = sensor.inverse_transform(target);
    RadarScan s = narrow_radar();
    s.stamp_ns = t;
    RadarDetection d;
    d.range_m = p.norm();
    d.azimuth_rad = std::atan2(p.y(), p.x());
    d.range_rate_mps = static_range_rate_mps(s.mounting, {v, w}, d.azimuth_rad, 0.0);
    s.detections.push_back(d);
    ASSERT_TRUE(m.insert_radar(s).ok());
    if (single == 0.0) single = p_occ(m, target);
  }
  EXPECT_GT(single, 0.65);
  EXPECT_GT(p_occ(m, target), single + 0.1);  // the second scan agreed, on the same cell
}

TEST(RadarModelTest, EvidenceDecaysTowardUnknownWithTheConfiguredTimeConstant) {
  GridMapperOptions o;
  o.grid.decay_time_constant_s = 0.5;
  // Empty scans here only advance time: no free evidence from beams that saw nothing.
  o.radar.free_when_no_detection = false;
  GridMapper m = make_mapper(o, {});
  RadarScan s = narrow_radar();
  s.stamp_ns = 0;
  add_wall(s, 20.0, 0.25 * kDeg);
  ASSERT_TRUE(m.insert_radar(s).ok());
  const Vec2 wall(23.5, 0.0);
  const LogOdds l0 = m.grid().log_odds_at(wall);
  ASSERT_GT(l0, 0);
  // Scans with no detections only advance time; 0.5 s later the evidence is ~exp(-1) of it.
  RadarScan empty = narrow_radar();
  for (StampNs t = 100 * kMs; t <= 500 * kMs; t += 100 * kMs) {
    empty.stamp_ns = t;
    ASSERT_TRUE(m.insert_radar(empty).ok());
  }
  const double ratio = static_cast<double>(m.grid().log_odds_at(wall)) / l0;
  EXPECT_NEAR(ratio, std::exp(-1.0), 0.02);
  // Without decay it stays.
  GridMapperOptions no_decay;
  no_decay.radar.free_when_no_detection = false;
  GridMapper keep = make_mapper(no_decay, {});
  ASSERT_TRUE(keep.insert_radar(s).ok());
  empty.stamp_ns = 900 * kMs;
  ASSERT_TRUE(keep.insert_radar(empty).ok());
  EXPECT_EQ(keep.grid().log_odds_at(wall), l0);
}

// ---------------------------------------------------------------------------------------------
// Stereo: a box on a flat ground plane, rendered analytically.

struct Box {
  double x0, x1, y0, y1, z0, z1;  // vehicle frame
};

DisparityImage render(const MountingPose& cam, const Box& box, int width = 640, int height = 480,
                      double max_depth_m = 60.0) {
  DisparityImage img;
  img.width = static_cast<std::uint32_t>(width);
  img.height = static_cast<std::uint32_t>(height);
  img.fx_px = img.fy_px = 500.0;
  img.cx_px = 0.5 * (width - 1);
  img.cy_px = 0.5 * (height - 1);
  img.baseline_m = 0.3;
  img.mounting = cam;
  img.data.assign(static_cast<std::size_t>(width * height), img.invalid_value);
  const double cr = std::cos(cam.roll_rad), sr = std::sin(cam.roll_rad);
  const double cp = std::cos(cam.pitch_rad), sp = std::sin(cam.pitch_rad);
  const double cy = std::cos(cam.yaw_rad), sy = std::sin(cam.yaw_rad);
  const double r[3][3] = {{cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr},
                          {sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr},
                          {-sp, cp * sr, cp * cr}};
  const double t[3] = {cam.x_m, cam.y_m, cam.z_m};
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      // Ray at unit depth along the optical axis (body x = 1).
      const double b[3] = {1.0, -(u - img.cx_px) / img.fx_px, -(v - img.cy_px) / img.fy_px};
      double d[3];
      for (int i = 0; i < 3; ++i) d[i] = r[i][0] * b[0] + r[i][1] * b[1] + r[i][2] * b[2];
      double s_hit = std::numeric_limits<double>::infinity();
      if (d[2] < 0.0) s_hit = -t[2] / d[2];  // ground plane z = 0
      // Slab intersection with the box.
      double s0 = 0.0, s1 = std::numeric_limits<double>::infinity();
      const double lo[3] = {box.x0, box.y0, box.z0}, hi[3] = {box.x1, box.y1, box.z1};
      bool hit = true;
      for (int i = 0; i < 3 && hit; ++i) {
        if (std::abs(d[i]) < 1e-12) {
          hit = t[i] >= lo[i] && t[i] <= hi[i];
        } else {
          double a = (lo[i] - t[i]) / d[i], c = (hi[i] - t[i]) / d[i];
          if (a > c) std::swap(a, c);
          s0 = std::max(s0, a);
          s1 = std::min(s1, c);
          hit = s0 <= s1;
        }
      }
      if (hit && s0 > 0.0) s_hit = std::min(s_hit, s0);
      if (s_hit > max_depth_m) continue;  // sky or too far: no disparity
      const double disparity_px = img.fx_px * img.baseline_m / s_hit;
      img.data[static_cast<std::size_t>(v * width + u)] =
          static_cast<std::uint16_t>(std::lround(disparity_px / img.disparity_scale));
    }
  }
  return img;
}

const Box kBox{12.0, 14.0, -1.0, 1.0, 0.0, 1.2};

class StereoBoxTest : public ::testing::TestWithParam<double> {};

TEST_P(StereoBoxTest, BoxIsObstacleGroundIsFreeBehindIsUnknown) {
  const double pitch = GetParam();
  GridMapper m = make_mapper({}, {});
  DisparityImage img = render({1.5, 0.0, 1.4, 0.0, pitch, 0.0}, kBox);
  img.stamp_ns = 500 * kMs;
  ASSERT_TRUE(m.insert_disparity(img).ok());
  // The front face and the top of the box are obstacles.
  for (double y = -0.8; y <= 0.8; y += 0.16) {
    EXPECT_GT(p_occ(m, {12.05, y}), 0.55) << "box front at y=" << y;
  }
  // Ground in front of the box and beside it is free.
  for (double x = 6.0; x <= 11.0; x += 0.16) {
    EXPECT_LT(p_occ(m, {x, 0.0}), 0.45) << "ground at x=" << x;
    EXPECT_LT(p_occ(m, {x, 2.0}), 0.45) << "ground at x=" << x;
  }
  EXPECT_LT(p_occ(m, {13.0, 4.0}), 0.45);
  EXPECT_LT(p_occ(m, {20.0, 3.0}), 0.45);
  // No obstacle evidence on the ground, none anywhere away from the box.
  for (double x = 5.0; x <= 30.0; x += 0.5) {
    for (double y = -8.0; y <= 8.0; y += 0.5) {
      const bool near_box = x > 11.0 && x < 15.0 && std::abs(y) < 2.0;
      if (!near_box) {
        EXPECT_LE(m.grid().log_odds_at({x, y}), 0) << x << "," << y;
      }
    }
  }
  // Behind the box: occluded, unknown.
  for (double x = 15.0; x <= 30.0; x += 0.5) EXPECT_EQ(m.grid().log_odds_at({x, 0.0}), 0) << x;
  // Outside the camera's FOV (half opening atan(320/500) = 32.6 deg): unknown.
  EXPECT_EQ(m.grid().log_odds_at({5.0, 6.0}), 0);
  EXPECT_EQ(m.grid().log_odds_at({-5.0, 0.0}), 0);
}

INSTANTIATE_TEST_SUITE_P(Pitch, StereoBoxTest, ::testing::Values(0.0, 3.0 * kDeg));

TEST(StereoModelTest, DepthUncertaintyWeakensFarObstacles) {
  // The same box at 10 m and at 30 m: the far one's cells get less evidence (sigma_z ~ z^2).
  double p_near = 0.0, p_far = 0.0;
  for (double x0 : {10.0, 30.0}) {
    GridMapper m = make_mapper({}, {});
    DisparityImage img = render({1.5, 0.0, 1.4, 0.0, 0.0, 0.0}, {x0, x0 + 2.0, -1.5, 1.5, 0.0, 2.0});
    img.stamp_ns = 500 * kMs;
    ASSERT_TRUE(m.insert_disparity(img).ok());
    double best = 0.0;
    for (double dx = -0.6; dx <= 0.6; dx += 0.08) best = std::max(best, p_occ(m, {x0 + dx, 0.0}));
    (x0 < 20.0 ? p_near : p_far) = best;
  }
  EXPECT_GT(p_near, 0.55);
  EXPECT_GT(p_far, 0.5);
  EXPECT_LT(p_far, p_near);
}

TEST(StereoModelTest, InvalidDisparitiesAreSkipped) {
  GridMapper m = make_mapper({}, {});
  DisparityImage img = render({1.5, 0.0, 1.4, 0.0, 0.0, 0.0}, kBox);
  img.stamp_ns = 500 * kMs;
  std::fill(img.data.begin(), img.data.end(), img.invalid_value);
  const MapperUpdate u = m.insert_disparity(img);
  ASSERT_TRUE(u.ok());
  EXPECT_EQ(u.cells_changed, 0);
  // A different invalid marker is honoured too.
  DisparityImage img2 = render({1.5, 0.0, 1.4, 0.0, 0.0, 0.0}, kBox);
  img2.stamp_ns = 500 * kMs;
  img2.invalid_value = 0xFFFF;
  std::fill(img2.data.begin(), img2.data.end(), std::uint16_t{0xFFFF});
  EXPECT_EQ(m.insert_disparity(img2).cells_changed, 0);
}

// ---------------------------------------------------------------------------------------------
// Fusion: radar and stereo into one grid.

struct FusionGrids {
  GridMapper radar_only, stereo_only, both, both_reversed;
};

// Radar sees the box front (x = 12) and, as a low reflector the camera takes for ground, a
// manhole cover at (9, 0.6); the radar also sees a pole at (8, -6), outside the camera's view
// (camera half opening 32.6 deg, radar 60 deg).
RadarScan fusion_scan() {
  RadarScan s = narrow_radar();
  s.stamp_ns = 400 * kMs;
  s.fov_azimuth_rad = 120.0 * kDeg;
  s.range_max_m = 60.0;
  const auto add = [&](double x, double y) {
    const double dx = x - 3.5, dy = y;
    s.detections.push_back({std::hypot(dx, dy), std::atan2(dy, dx), 0.0, 0.0, 0.0});
  };
  for (double y = -0.9; y <= 0.9; y += 0.15) add(12.0, y);
  add(9.0, 0.6);
  add(8.0, -6.0);
  return s;
}

TEST(FusionTest, AgreeOneUnknownAndConflict) {
  // Beams that saw nothing give no free evidence here, so the radar leaves the side unknown.
  GridMapperOptions o;
  o.radar.free_when_no_detection = false;
  GridMapper radar_only = make_mapper(o, {});
  GridMapper stereo_only = make_mapper(o, {});
  GridMapper both = make_mapper(o, {});
  GridMapper both_reversed = make_mapper(o, {});
  const RadarScan scan = fusion_scan();
  DisparityImage img = render({1.5, 0.0, 1.4, 0.0, 0.0, 0.0}, kBox);
  img.stamp_ns = 600 * kMs;
  ASSERT_TRUE(radar_only.insert_radar(scan).ok());
  ASSERT_TRUE(stereo_only.insert_disparity(img).ok());
  ASSERT_TRUE(both.insert_radar(scan).ok());
  ASSERT_TRUE(both.insert_disparity(img).ok());
  ASSERT_TRUE(both_reversed.insert_disparity(img).ok());
  ASSERT_TRUE(both_reversed.insert_radar(scan).ok());

  const auto l = [](const GridMapper& m, const Vec2& p) { return m.grid().log_odds_at(p); };
  // Agree (occupied): the box front, both say occupied; fused evidence is their sum.
  const Vec2 front(12.05, 0.0);
  ASSERT_GT(l(radar_only, front), 0);
  ASSERT_GT(l(stereo_only, front), 0);
  EXPECT_EQ(l(both, front), l(radar_only, front) + l(stereo_only, front));
  EXPECT_GT(p_occ(both, front), std::max(p_occ(radar_only, front), p_occ(stereo_only, front)));
  // Agree (free): ground between the vehicle and the box.
  const Vec2 ground(8.0, 0.0);
  ASSERT_LT(l(radar_only, ground), 0);
  ASSERT_LT(l(stereo_only, ground), 0);
  EXPECT_LT(p_occ(both, ground), std::min(p_occ(radar_only, ground), p_occ(stereo_only, ground)));
  // One unknown: the pole is outside the camera's view; the ground at (8, 2.5) is in no radar
  // beam (no detection near that azimuth, and beams without one are not free in this setup).
  const Vec2 pole(8.0, -6.0), side(8.0, 2.5);
  ASSERT_EQ(l(stereo_only, pole), 0);
  ASSERT_GT(l(radar_only, pole), 0);
  EXPECT_EQ(l(both, pole), l(radar_only, pole));
  ASSERT_EQ(l(radar_only, side), 0);
  ASSERT_LT(l(stereo_only, side), 0);
  EXPECT_EQ(l(both, side), l(stereo_only, side));
  // Conflict: the manhole cover, occupied for the radar, ground (free) for the camera. The fused
  // belief lies between the two and is their sum.
  const Vec2 manhole(9.0, 0.6);
  ASSERT_GT(l(radar_only, manhole), 0);
  ASSERT_LT(l(stereo_only, manhole), 0);
  EXPECT_EQ(l(both, manhole), l(radar_only, manhole) + l(stereo_only, manhole));
  EXPECT_LT(p_occ(both, manhole), p_occ(radar_only, manhole));
  EXPECT_GT(p_occ(both, manhole), p_occ(stereo_only, manhole));
  // Order does not matter (no clamp reached).
  cv::Mat a, b;
  both.grid().to_free_probability(a);
  both_reversed.grid().to_free_probability(b);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace pfs
