// Real data: 500 laser scans and the odometry of the Freiburg building 079 log (CC BY 3.0, see
// tests/fixtures/fr079/ATTRIBUTION.md), replayed through the mapper with ego-motion, once as
// 180-degree detection lists through the radar model and once as LaserScans through the laser
// model. The grid it builds must be consistent with the scans: walls stay where they were seen,
// corridors stay free, the robot's own path is free. The log is read by pfsd's CARMEN reader
// (service/src/formats/carmen.cpp), so this test of core's mapper lives with the service tests.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "pfs/mapping/grid_mapper.hpp"
#include "pfsd/formats/carmen.hpp"

namespace pfs {
namespace {

using pfsd::carmen::LaserLine;
using pfsd::carmen::Log;

// The log as pfsd's CARMEN reader reads it (pfs convert, pfs replay).
const Log& fixture() {
  static const Log log =
      pfsd::carmen::read_log(std::string(PFS_FIXTURE_DIR) + "/fr079/fr079_excerpt.clf.bz2");
  return log;
}

// Speed and yaw rate from consecutive odometry poses (the exact inverse of one CTRV arc). The
// log's own rv field disagrees with its theta by a factor of ~400 and its tv reads ~20 % above
// the pose increments, so the pose increments are the odometry's motion here.
std::vector<EgoMotion> ego_samples(const Log& log, double yaw_sign) {
  std::vector<EgoMotion> out;
  for (std::size_t k = 0; k < log.odom.size(); ++k) {
    EgoMotion m;
    m.stamp_ns = log.odom[k].stamp_ns;
    if (k > 0) {
      const Pose2& a = log.odom[k - 1].pose;
      const Pose2& b = log.odom[k].pose;
      const double dt = static_cast<double>(log.odom[k].stamp_ns - log.odom[k - 1].stamp_ns) * 1e-9;
      const double phi = Pose2::wrap_angle(b.yaw_rad - a.yaw_rad);
      const double half = 0.5 * phi;
      const double sinc = std::abs(half) < 1e-6 ? 1.0 : std::sin(half) / half;
      const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m;
      const double forward = dx * std::cos(a.yaw_rad + half) + dy * std::sin(a.yaw_rad + half);
      const double chord = std::hypot(dx, dy) * (forward < 0.0 ? -1.0 : 1.0);
      m.speed_mps = chord / sinc / dt;
      m.yaw_rate_radps = yaw_sign * phi / dt;
    }
    out.push_back(m);
  }
  return out;
}

constexpr double kLaserOffsetM = -0.04;  // PARAM robot_frontlaser_offset
constexpr double kNoReturnM = 80.99;     // PARAM robot_front_laser_max
constexpr double kRangeMaxM = 30.0;      // longer readings are not used (indoors, few)

GridMapperOptions indoor_options() {
  GridMapperOptions o;
  o.grid.resolution_m = 0.05;  // indoor robot: 5 cm cells
  o.grid.size_x_m = 40.0;
  o.grid.size_y_m = 40.0;
  o.ego_motion.interval_rule = EgoIntervalRule::kHoldNewer;  // samples describe the last period
  o.radar.min_range_sigma_m = 0.03;
  o.radar.moving_range_rate_threshold_mps = 0.0;  // a laser has no Doppler
  o.laser.max_range_m = kRangeMaxM;
  return o;
}

RadarScan to_scan(const LaserLine& l, int& omitted) {
  RadarScan s;
  s.stamp_ns = l.stamp_ns;
  s.mounting.x_m = kLaserOffsetM;
  s.fov_azimuth_rad = M_PI;
  s.range_min_m = 0.0;
  s.range_max_m = kRangeMaxM;
  s.range_accuracy_m = 0.02;
  s.azimuth_accuracy_rad = 0.25 * M_PI / 180.0;
  const std::size_t n = l.ranges_m.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double r = l.ranges_m[i];
    if (r >= kNoReturnM || r > kRangeMaxM || r <= 0.0) {
      ++omitted;
      continue;
    }
    RadarDetection d;
    d.range_m = r;
    d.azimuth_rad = -0.5 * M_PI + static_cast<double>(i) * M_PI / static_cast<double>(n - 1);
    s.detections.push_back(d);
  }
  return s;
}

// The scan as the laser model takes it: the log's readings unchanged. 80.99 m (the log's "no
// return") is range_max; readings beyond 30 m are free up to 30 m (LaserModelOptions::
// max_range_m) instead of being omitted.
LaserScan to_laser_scan(const LaserLine& l) {
  LaserScan s;
  s.stamp_ns = l.stamp_ns;
  s.mounting.x_m = kLaserOffsetM;
  const std::size_t n = l.ranges_m.size();
  s.angle_min_rad = -0.5 * M_PI;
  s.angle_increment_rad = M_PI / static_cast<double>(n - 1);
  s.range_min_m = 0.0;
  s.range_max_m = kNoReturnM;
  s.ranges_m.assign(l.ranges_m.begin(), l.ranges_m.end());
  return s;
}

enum class Model { kRadar, kLaser };

// Consistency of each new scan with the grid built from the scans before it ("predictive"
// consistency): a wall seen again must land on cells already occupied, a beam must cross cells
// already free. Only cells the grid already knows count. Measured from scan kWarmupScans on.
struct Consistency {
  int endpoints = 0, walls = 0;          ///< known endpoint cells, of them occupied
  int corridor_points = 0, corridor_free = 0, corridor_occupied = 0;
  double walls_occupied() const { return static_cast<double>(walls) / std::max(1, endpoints); }
  double corridor_free_fraction() const {
    return static_cast<double>(corridor_free) / std::max(1, corridor_points);
  }
  double corridor_occupied_fraction() const {
    return static_cast<double>(corridor_occupied) / std::max(1, corridor_points);
  }
};
constexpr int kWarmupScans = 50;

void measure_scan(const OccupancyGrid& g, const Pose2& sensor, const LaserLine& l,
                  Consistency& c) {
  const std::size_t n = l.ranges_m.size();
  for (std::size_t i = 0; i < n; i += 2) {
    const double range = l.ranges_m[i];
    if (range >= kNoReturnM || range > kRangeMaxM) continue;
    const double az = -0.5 * M_PI + static_cast<double>(i) * M_PI / static_cast<double>(n - 1);
    const Vec2 dir(std::cos(sensor.yaw_rad + az), std::sin(sensor.yaw_rad + az));
    const Vec2 end = sensor.position() + range * dir;
    int col, row;
    if (g.world_to_cell(end, col, row) && col >= 1 && row >= 1 && col < g.width() - 1 &&
        row < g.height() - 1) {
      LogOdds best = -32767;
      bool known = false;
      for (int dr = -1; dr <= 1; ++dr) {
        for (int dc = -1; dc <= 1; ++dc) {
          const LogOdds v = g.log_odds(col + dc, row + dr);
          known = known || v != 0;
          best = std::max(best, v);
        }
      }
      if (known) {
        ++c.endpoints;
        if (best > 0) ++c.walls;
      }
    }
    // The corridor: along the beam, from 0.3 m to 0.3 m before the wall.
    for (double t = 0.3; t < range - 0.3; t += 0.25) {
      if (!g.world_to_cell(sensor.position() + t * dir, col, row)) continue;
      const LogOdds v = g.log_odds(col, row);
      if (v == 0) continue;
      ++c.corridor_points;
      if (v < 0) ++c.corridor_free;
      if (v > 0) ++c.corridor_occupied;
    }
  }
}

struct Replay {
  std::unique_ptr<GridMapper> mapper;
  std::vector<Pose2> robot_poses;  ///< integrated pose at each odometry sample
  int scans_inserted = 0;
  int ranges_omitted = 0;
  std::vector<double> odom_error_m;  ///< integrated pose vs the pose logged with each scan
  Consistency consistency;
};

Replay replay(const Log& log, double yaw_sign, Model model = Model::kRadar) {
  Replay out;
  out.mapper = std::make_unique<GridMapper>(indoor_options(), log.odom.front().pose);
  GridMapper& m = *out.mapper;
  const std::vector<EgoMotion> ego = ego_samples(log, yaw_sign);
  std::size_t next = 0;
  for (const LaserLine& l : log.scans) {
    // Ego-motion until it covers the scan's stamp (the daemon's time-ordered queue does this).
    while (next < ego.size() && (next == 0 || ego[next - 1].stamp_ns < l.stamp_ns)) {
      EXPECT_EQ(m.add_ego_motion(ego[next]), SampleError::kNone);
      out.robot_poses.push_back(m.ego_motion().latest_pose());
      ++next;
    }
    const EgoPoseResult pose = m.ego_motion().pose_at(l.stamp_ns);
    if (!pose.ok()) continue;  // scans before the first odometry sample
    out.odom_error_m.push_back((pose.pose_in_world.position() - l.odom_pose.position()).norm());
    const Pose2 sensor = pose.pose_in_world.compose({kLaserOffsetM, 0.0, 0.0});
    if (out.scans_inserted >= kWarmupScans) measure_scan(m.grid(), sensor, l, out.consistency);
    const MapperUpdate u = model == Model::kRadar
                               ? m.insert_radar(to_scan(l, out.ranges_omitted))
                               : m.insert_laser(to_laser_scan(l));
    EXPECT_TRUE(u.ok()) << to_string(u.error);
    if (u.ok()) ++out.scans_inserted;
  }
  return out;
}

struct PathCheck {
  int points = 0;          ///< robot positions 0.1 m apart, after the first metre
  double free = 0.0;       ///< of them on a free cell
  double occupied = 0.0;   ///< cells of the robot's core (radius kRobotCoreM) that are occupied
};
constexpr double kRobotCoreM = 0.1;

PathCheck check_path(const Replay& r) {
  PathCheck c;
  const OccupancyGrid& g = r.mapper->grid();
  const int rad = static_cast<int>(kRobotCoreM / g.resolution_m());
  int free = 0, cells = 0, occ = 0;
  double travelled = 0.0, since = 0.0;
  for (std::size_t i = 1; i < r.robot_poses.size(); ++i) {
    const double step = (r.robot_poses[i].position() - r.robot_poses[i - 1].position()).norm();
    travelled += step;
    since += step;
    // The start position is behind the laser (180 deg forward FOV): never seen, skip it.
    if (travelled < 1.0 || since < 0.1) continue;
    since = 0.0;
    int col, row;
    if (!g.world_to_cell(r.robot_poses[i].position(), col, row) || col < rad || row < rad ||
        col >= g.width() - rad || row >= g.height() - rad) {
      continue;
    }
    ++c.points;
    if (g.log_odds(col, row) < 0) ++free;
    for (int dr = -rad; dr <= rad; ++dr) {
      for (int dc = -rad; dc <= rad; ++dc) {
        if (dr * dr + dc * dc > rad * rad) continue;
        ++cells;
        if (g.log_odds(col + dc, row + dr) > 0) ++occ;
      }
    }
  }
  c.free = static_cast<double>(free) / std::max(1, c.points);
  c.occupied = static_cast<double>(occ) / std::max(1, cells);
  return c;
}

TEST(Fr079Test, FixtureIsTheExpectedExcerpt) {
  const Log& log = fixture();
  ASSERT_EQ(log.scans.size(), 500u);
  ASSERT_EQ(log.odom.size(), 908u);
  for (const LaserLine& l : log.scans) ASSERT_EQ(l.ranges_m.size(), 360u);
}

TEST(Fr079Test, GridBuiltFromLaserAndOdometryIsConsistent) {
  const Log& log = fixture();
  ASSERT_FALSE(log.odom.empty());
  Replay r = replay(log, 1.0);
  EXPECT_GE(r.scans_inserted, 495);
  // Integrated from speed and yaw rate alone (no lateral motion), the CTRV pose at each scan
  // stays close to the odometry pose CARMEN logged with it, over ~36 m of driving.
  std::sort(r.odom_error_m.begin(), r.odom_error_m.end());
  const double median = r.odom_error_m[r.odom_error_m.size() / 2];
  const double p99 = r.odom_error_m[r.odom_error_m.size() * 99 / 100];
  EXPECT_LT(median, 0.05);
  EXPECT_LT(p99, 0.10);
  const Consistency& c = r.consistency;
  const PathCheck path = check_path(r);
  std::printf("fr079: %d scans, pose vs logged odometry median %.4f m p99 %.4f m; walls seen "
              "again on occupied cells %.3f (%d), corridor free %.3f occupied %.3f (%d), path "
              "free %.3f (%d), core occupied %.4f\n",
              r.scans_inserted, median, p99, c.walls_occupied(), c.endpoints,
              c.corridor_free_fraction(), c.corridor_occupied_fraction(), c.corridor_points,
              path.free, path.points, path.occupied);
  EXPECT_GT(c.endpoints, 20000);
  EXPECT_GT(c.walls_occupied(), 0.90);  // walls stay where they were seen
  EXPECT_GT(c.corridor_free_fraction(), 0.95);  // corridors stay free
  EXPECT_LT(c.corridor_occupied_fraction(), 0.03);
  EXPECT_GT(path.points, 100);
  EXPECT_GT(path.free, 0.98);  // the robot's own path is free
  EXPECT_LT(path.occupied, 0.01);
}

TEST(Fr079Test, LaserModelBuildsAConsistentGrid) {
  // The same replay through insert_laser: one occupied cell per return instead of a Gaussian
  // footprint, so a wall seen again lands on an occupied cell (+-1 cell) a little less often,
  // and the corridors are freer (no footprint tails veto their free evidence).
  const Log& log = fixture();
  ASSERT_FALSE(log.odom.empty());
  const Replay radar = replay(log, 1.0, Model::kRadar);
  const Replay laser = replay(log, 1.0, Model::kLaser);
  EXPECT_GE(laser.scans_inserted, 495);
  const Consistency& c = laser.consistency;
  const PathCheck path = check_path(laser);
  const PathCheck radar_path = check_path(radar);
  std::printf("fr079 laser model: walls seen again on occupied cells %.3f (%d), corridor free "
              "%.3f occupied %.3f (%d), path free %.3f (%d), core occupied %.4f\n"
              "fr079 radar model: walls %.3f (%d), corridor free %.3f occupied %.3f (%d), path "
              "free %.3f, core occupied %.4f\n",
              c.walls_occupied(), c.endpoints, c.corridor_free_fraction(),
              c.corridor_occupied_fraction(), c.corridor_points, path.free, path.points,
              path.occupied, radar.consistency.walls_occupied(), radar.consistency.endpoints,
              radar.consistency.corridor_free_fraction(),
              radar.consistency.corridor_occupied_fraction(), radar.consistency.corridor_points,
              radar_path.free, radar_path.occupied);
  EXPECT_GT(c.endpoints, 20000);
  EXPECT_GT(c.walls_occupied(), 0.90);
  EXPECT_GT(c.corridor_free_fraction(), 0.95);
  EXPECT_LT(c.corridor_occupied_fraction(), 0.03);
  EXPECT_GT(path.points, 100);
  EXPECT_GT(path.free, 0.98);
  EXPECT_LT(path.occupied, 0.01);
}

TEST(Fr079Test, WrongYawSignBreaksTheLaserModelConsistencyToo) {
  const Log& log = fixture();
  ASSERT_FALSE(log.odom.empty());
  const Replay bad = replay(log, -1.0, Model::kLaser);
  std::printf("fr079 laser model, mirrored yaw: walls %.3f\n", bad.consistency.walls_occupied());
  EXPECT_LT(bad.consistency.walls_occupied(), 0.85);
}

TEST(Fr079Test, WrongYawSignBreaksTheConsistency) {
  // Negative control: the same replay with mirrored yaw rates must fail the wall check, so the
  // check above measures the placement by the ego-motion and not just each scan's footprint.
  const Log& log = fixture();
  ASSERT_FALSE(log.odom.empty());
  const Replay bad = replay(log, -1.0);
  std::printf("fr079 mirrored yaw: walls seen again on occupied cells %.3f\n",
              bad.consistency.walls_occupied());
  EXPECT_LT(bad.consistency.walls_occupied(), 0.85);  // correct yaw: > 0.90
}

}  // namespace
}  // namespace pfs
