// Real data: CARMEN logs of the University of Freiburg converted to pfsd's inputs — the fr079
// excerpt in tests/fixtures/fr079 (CC BY 3.0, its ATTRIBUTION.md), and when ../shared/data/real/
// is present the whole fr079 log and the corrected Freiburg campus log (which stays there).
#include "pfsd/formats/carmen.hpp"

#include <bzlib.h>
#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "pfs/mapping/ego_motion.hpp"
#include "pfs/mapping/grid_mapper.hpp"

namespace pfsd::carmen {
namespace {

const std::string kExcerpt = std::string(PFS_FIXTURE_DIR) + "/fr079/fr079_excerpt.clf.bz2";
const std::string kShared = std::string(PFS_SOURCE_DIR) + "/../shared/data/real/";
const std::string kFr079 = kShared + "fr079.clf.bz2";
const std::string kCampus = kShared + "freiburg-campus-corrected.log.gz";

#define SKIP_WITHOUT(path) \
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent: skipped"

/// Integrates the converted ego-motion with core's buffer from the summary's start pose and
/// compares with the robot pose logged with each scan (position error, sorted).
std::vector<double> pose_errors_at_scans(const RecordedInputs& in, const Summary& s,
                                         double* max_heading_rad = nullptr) {
  pfs::EgoMotionOptions o;
  o.max_gap_s = 1e6;  // an untimed log's samples are as far apart as its scan rate says
  o.max_jump_s = 1e6;  // (the restart rule needs max_jump_s >= max_gap_s)
  o.max_speed_mps = 1000.0;
  o.max_yaw_rate_radps = 1000.0;
  pfs::EgoMotionBuffer buffer(o, s.start_pose);
  std::vector<double> errors;
  std::size_t k = 0;
  double heading = 0.0;
  for (const auto& e : in.ego) {
    EXPECT_EQ(buffer.add(e.value), pfs::SampleError::kNone);
    while (k < s.scan_poses.size() && s.scan_poses[k].first <= e.value.stamp_ns) {
      const pfs::EgoPoseResult p = buffer.pose_at(s.scan_poses[k].first);
      if (p.ok()) {
        errors.push_back((p.pose_in_world.position() - s.scan_poses[k].second.position()).norm());
        heading = std::max(heading, std::abs(pfs::Pose2::wrap_angle(
                                        p.pose_in_world.yaw_rad - s.scan_poses[k].second.yaw_rad)));
      }
      ++k;
    }
  }
  if (max_heading_rad) *max_heading_rad = heading;
  std::sort(errors.begin(), errors.end());
  return errors;
}

double quantile(const std::vector<double>& sorted, double q) {
  return sorted.empty()
             ? 0.0
             : sorted[static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1))];
}

TEST(CarmenTest, Fr079ExcerptIsConverted) {
  const Log log = read_log(kExcerpt);
  EXPECT_TRUE(log.timed());
  ASSERT_EQ(log.scans.size(), 500u);
  ASSERT_EQ(log.odom.size(), 908u);
  EXPECT_EQ(log.malformed_lines, 0u);
  // The laser's pose against the odometry's on every line: 4 cm behind, as the log's PARAM
  // robot_frontlaser_offset says (the excerpt keeps no PARAM lines).
  const LaserMountingEstimate m = estimate_laser_mounting(log);
  EXPECT_NEAR(m.mounting.x_m, -0.04, 0.002);
  EXPECT_NEAR(m.mounting.y_m, 0.0, 0.002);
  EXPECT_NEAR(m.mounting.yaw_rad, 0.0, 1e-4);
  EXPECT_LT(m.max_deviation_m, 0.005);
  RecordedInputs in;
  const Summary s = convert(log, Options{}, in);
  ASSERT_EQ(in.laser_scans.size(), 500u);
  EXPECT_EQ(s.no_return_m, 80.0);  // no PARAM in the excerpt: the default
  const pfs::LaserScan& first = in.laser_scans.front().value;
  EXPECT_EQ(first.stamp_ns, 1211'520'329'000);  // FLASER ... 1211.520329 magnum 0.015885
  ASSERT_EQ(first.ranges_m.size(), 360u);
  EXPECT_DOUBLE_EQ(first.angle_min_rad, -M_PI / 2);
  EXPECT_DOUBLE_EQ(first.angle_increment_rad, M_PI / 359);
  EXPECT_NEAR(first.mounting.x_m, -0.04, 0.002);
  int no_return = 0;
  for (const auto& l : in.laser_scans)
    for (const float r : l.value.ranges_m) no_return += std::isinf(r) ? 1 : 0;
  EXPECT_GT(no_return, 0);  // 81.91 m in the log
  // Everything in stamp order, the log time = the stamp.
  pfs::StampNs last = 0;
  std::size_t e = 0, l = 0;
  while (e < in.ego.size() || l < in.laser_scans.size()) {
    const bool ego = l >= in.laser_scans.size() ||
                     (e < in.ego.size() && in.ego[e].log_time_ns <= in.laser_scans[l].log_time_ns);
    const pfs::StampNs t = ego ? in.ego[e++].log_time_ns : in.laser_scans[l++].log_time_ns;
    ASSERT_GE(t, last);
    last = t;
  }
  for (const auto& x : in.ego) EXPECT_EQ(x.log_time_ns, x.value.stamp_ns);
  // Ego-motion at >= 50 Hz between the ~8 Hz odometry poses.
  EXPECT_GT(static_cast<double>(s.ego_samples) / s.duration_s, 50.0);
  // Integrated by core, it reproduces the odometry logged with each scan.
  const std::vector<double> err = pose_errors_at_scans(in, s);
  std::printf(
      "fr079 excerpt: %zu scans, %zu ego samples, %.1f s, %.1f m; pose at scans vs "
      "logged odometry: median %.4f m, max %.4f m\n",
      s.scans, s.ego_samples, s.duration_s, s.distance_m, quantile(err, 0.5), quantile(err, 1.0));
  // The FLASER line's odometry pose is the odometry interpolated to about the scan's stamp.
  EXPECT_LT(quantile(err, 0.5), 0.06);  // measured 0.043 m
  EXPECT_LT(quantile(err, 1.0), 0.15);  // measured 0.104 m
}

TEST(CarmenTest, Fr079WholeLog) {
  SKIP_WITHOUT(kFr079);
  const Log log = read_log(kFr079);
  EXPECT_EQ(log.scans.size(), 4934u);
  EXPECT_EQ(log.odom.size(), 8951u);
  EXPECT_EQ(log.param_front_laser_max_m, 80.99);
  RecordedInputs in;
  const Summary s = convert(log, Options{}, in);
  const LaserMountingEstimate& m = s.laser;
  // What the logged tv and rv are worth against the poses they came with.
  double pose_distance = 0.0, tv_distance = 0.0, pose_turn = 0.0, rv_turn = 0.0;
  for (std::size_t i = 1; i < log.odom.size(); ++i) {
    const double dt = pfs::seconds_between(log.odom[i - 1].stamp_ns, log.odom[i].stamp_ns);
    pose_distance += (log.odom[i].pose.position() - log.odom[i - 1].pose.position()).norm();
    tv_distance += std::abs(log.odom[i].tv_mps) * dt;
    pose_turn +=
        std::abs(pfs::Pose2::wrap_angle(log.odom[i].pose.yaw_rad - log.odom[i - 1].pose.yaw_rad));
    rv_turn += std::abs(log.odom[i].rv_radps) * dt;
  }
  const std::vector<double> err = pose_errors_at_scans(in, s);
  std::printf(
      "fr079: %zu lines, %zu scans, %zu ODOM -> %zu ego samples, %.1f s, %.1f m driven; "
      "laser at (%.4f, %.4f) m, %.5f rad (max deviation %.4f m); tv distance / pose "
      "distance %.4f, rv turn / pose turn %.5f; pose at scans vs logged odometry: median "
      "%.4f m, p99 %.4f m, max %.4f m\n",
      s.lines, s.scans, s.odom_lines, s.ego_samples, s.duration_s, s.distance_m, m.mounting.x_m,
      m.mounting.y_m, m.mounting.yaw_rad, m.max_deviation_m, tv_distance / pose_distance,
      rv_turn / pose_turn, quantile(err, 0.5), quantile(err, 0.99), quantile(err, 1.0));
  EXPECT_NEAR(s.duration_s, 1061.7, 1.0);
  EXPECT_NEAR(s.distance_m, 391.8, 2.0);
  EXPECT_NEAR(m.mounting.x_m, -0.04, 0.002);
  // tv agrees with the poses; rv is ~560 times too small for rad/s, hence EgoSource::kPoses.
  EXPECT_NEAR(tv_distance / pose_distance, 1.0, 0.01);
  EXPECT_LT(rv_turn / pose_turn, 0.01);
  // Over 392 m: the odometry's sideways steps (no CTRV arc has them) add up.
  EXPECT_LT(quantile(err, 0.5), 0.45);                  // measured 0.325 m
  EXPECT_LT(quantile(err, 1.0), 0.003 * s.distance_m);  // measured 0.67 m = 0.17 %
}

TEST(CarmenTest, FreiburgCampusWithoutTime) {
  SKIP_WITHOUT(kCampus);
  const Log log = read_log(kCampus);
  EXPECT_FALSE(log.timed());
  RecordedInputs in;
  const Summary s = convert(log, Options{}, in);
  // Robot speed at the default 0.5 Hz scan rate.
  std::vector<double> speed, yaw_rate;
  for (const auto& e : in.ego) {
    speed.push_back(std::abs(e.value.speed_mps));
    yaw_rate.push_back(std::abs(e.value.yaw_rate_radps));
  }
  std::sort(speed.begin(), speed.end());
  std::sort(yaw_rate.begin(), yaw_rate.end());
  double max_heading = 0.0;
  const std::vector<double> err = pose_errors_at_scans(in, s, &max_heading);
  std::printf(
      "campus: %zu lines, %zu scans, %zu ODOM (unused), %zu ego samples, %.0f s at "
      "%.2f Hz, %.1f m; speed median %.2f p99 %.2f max %.2f m/s, yaw rate p99 %.3f "
      "rad/s; laser at (%.4f, %.4f) m; integrated pose vs corrected pose at scans: "
      "median %.2f m, max %.2f m, heading max %.4f rad\n",
      s.lines, s.scans, s.odom_lines, s.ego_samples, s.duration_s, Options{}.scan_rate_hz,
      s.distance_m, quantile(speed, 0.5), quantile(speed, 0.99), quantile(speed, 1.0),
      quantile(yaw_rate, 0.99), s.laser.mounting.x_m, s.laser.mounting.y_m, quantile(err, 0.5),
      quantile(err, 1.0), max_heading);
  EXPECT_EQ(s.scans, 2008u);
  EXPECT_EQ(s.odom_lines, 17691u);
  EXPECT_NEAR(s.duration_s, 2007 / 0.5, 1e-6);
  EXPECT_EQ(s.ego_samples, 1 + 2007u * 100u);  // 50 Hz between scans 2 s apart
  EXPECT_NEAR(s.distance_m, 1754.4, 2.0);
  // The corrected poses have the laser at the robot's origin.
  EXPECT_NEAR(s.laser.mounting.x_m, 0.0, 1e-9);
  // Plausible for a Pioneer-class robot (robot_max_t_vel 0.7 m/s in the log's PARAMs).
  EXPECT_NEAR(quantile(speed, 0.5), 0.5, 0.05);
  EXPECT_LT(quantile(speed, 0.99), 0.75);
  EXPECT_LT(quantile(yaw_rate, 0.99), 0.2);
  // Headings stay within the mean-of-two-samples rule's rounding at each scan (no drift); the
  // corrections' sideways steps are lost, so the positions drift slowly.
  EXPECT_LT(max_heading, 0.005);                        // measured 0.0020 rad
  EXPECT_LT(quantile(err, 0.5), 5.0);                   // measured 3.45 m
  EXPECT_LT(quantile(err, 1.0), 0.005 * s.distance_m);  // measured 5.73 m of 1755 m
}

// --- the converted scans through core's laser model --------------------------------------------

/// Consistency of each scan with the grid built from the scans before it: a return must land
/// on (or next to) a cell already occupied, the beam before it on cells already free. Only
/// cells the grid already knows count; from scan 50 on.
struct GridCheck {
  int scans_inserted = 0;
  int endpoints = 0, walls = 0;
  int corridor_points = 0, corridor_free = 0;
  double walls_occupied() const { return static_cast<double>(walls) / std::max(1, endpoints); }
  double corridor_free_fraction() const {
    return static_cast<double>(corridor_free) / std::max(1, corridor_points);
  }
};

GridCheck map_laser(const RecordedInputs& in, const Summary& s, double resolution_m, double size_m,
                    double max_range_m) {
  pfs::GridMapperOptions o;
  o.grid.resolution_m = resolution_m;
  o.grid.size_x_m = size_m;
  o.grid.size_y_m = size_m;
  o.laser.max_range_m = max_range_m;
  pfs::GridMapper mapper(o, s.start_pose);
  GridCheck c;
  std::size_t e = 0;
  for (const auto& scan : in.laser_scans) {
    while (e < in.ego.size() && in.ego[e].log_time_ns <= scan.log_time_ns)
      mapper.add_ego_motion(in.ego[e++].value);
    const pfs::EgoPoseResult pose = mapper.ego_motion().pose_at(scan.value.stamp_ns);
    if (!pose.ok()) continue;
    const pfs::LaserScan& l = scan.value;
    const pfs::Pose2 sensor =
        pose.pose_in_world.compose({l.mounting.x_m, l.mounting.y_m, l.mounting.yaw_rad});
    const pfs::OccupancyGrid& g = mapper.grid();
    if (c.scans_inserted >= 50) {
      for (std::size_t i = 0; i < l.ranges_m.size(); i += 2) {
        const double r = l.ranges_m[i];
        if (!std::isfinite(r) || r > max_range_m) continue;
        const double a =
            sensor.yaw_rad + l.angle_min_rad + static_cast<double>(i) * l.angle_increment_rad;
        const pfs::Vec2 dir(std::cos(a), std::sin(a));
        int col, row;
        if (g.world_to_cell(sensor.position() + r * dir, col, row) && col >= 1 && row >= 1 &&
            col < g.width() - 1 && row < g.height() - 1) {
          pfs::LogOdds best = -32767;
          bool known = false;
          for (int dr = -1; dr <= 1; ++dr)
            for (int dc = -1; dc <= 1; ++dc) {
              known = known || g.log_odds(col + dc, row + dr) != 0;
              best = std::max(best, g.log_odds(col + dc, row + dr));
            }
          if (known) {
            ++c.endpoints;
            c.walls += best > 0 ? 1 : 0;
          }
        }
        for (double t = 0.3; t < r - 0.5; t += 0.5) {
          if (!g.world_to_cell(sensor.position() + t * dir, col, row)) continue;
          const pfs::LogOdds v = g.log_odds(col, row);
          if (v == 0) continue;
          ++c.corridor_points;
          c.corridor_free += v < 0 ? 1 : 0;
        }
      }
    }
    const pfs::MapperUpdate u = mapper.insert_laser(l);
    EXPECT_TRUE(u.ok()) << pfs::to_string(u.error);
    c.scans_inserted += u.ok() ? 1 : 0;
  }
  return c;
}

TEST(CarmenGridTest, Fr079ExcerptMapsWallsAndFreeCorridors) {
  RecordedInputs in;
  const Summary s = convert(kExcerpt, Options{}, in);
  const GridCheck c = map_laser(in, s, 0.05, 40.0, 30.0);
  std::printf(
      "fr079 excerpt laser grid: %d scans; returns on occupied cells %.3f (%d), beams on "
      "free cells %.3f (%d)\n",
      c.scans_inserted, c.walls_occupied(), c.endpoints, c.corridor_free_fraction(),
      c.corridor_points);
  EXPECT_GE(c.scans_inserted, 495);
  EXPECT_GT(c.endpoints, 20000);
  EXPECT_GT(c.walls_occupied(), 0.90);
  EXPECT_GT(c.corridor_free_fraction(), 0.95);
}

TEST(CarmenGridTest, FreiburgCampusMapsWallsAndFreePaths) {
  SKIP_WITHOUT(kCampus);
  RecordedInputs in;
  const Summary s = convert(kCampus, Options{}, in);
  // Outdoors: 0.2 m cells, a 100 m window, returns up to 40 m (buildings and trees).
  const GridCheck c = map_laser(in, s, 0.2, 100.0, 40.0);
  std::printf(
      "campus laser grid: %d scans; returns on occupied cells %.3f (%d), beams on free "
      "cells %.3f (%d)\n",
      c.scans_inserted, c.walls_occupied(), c.endpoints, c.corridor_free_fraction(),
      c.corridor_points);
  EXPECT_EQ(c.scans_inserted, 2008);
  EXPECT_GT(c.endpoints, 100000);
  EXPECT_GT(c.walls_occupied(), 0.70);
  EXPECT_GT(c.corridor_free_fraction(), 0.90);
}

// --- malformed input ---------------------------------------------------------------------------

class CarmenBadInputTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = std::filesystem::path(testing::TempDir()) /
            ("carmen_bad_" + std::to_string(::getpid()) + ".clf");
  }
  void TearDown() override { std::filesystem::remove(path_); }
  void write(const std::string& text) { std::ofstream(path_, std::ios::binary) << text; }
  std::string error(bool skip = false) {
    try {
      read_log(path_.string(), skip);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  std::filesystem::path path_;
};

const char* kGood =
    "# CARMEN Logfile\n"
    "PARAM robot_front_laser_max 80.99 1.0 host 0.0\n"
    "ODOM 0 0 0 0.5 0 0 10.0 host 0.0\n"
    "FLASER 3 1.0 2.0 81.91 0.1 0 0 0 0 0 10.05 host 0.1\n"
    "ODOM 0.05 0 0 0.5 0 0 10.1 host 0.1\n";

TEST_F(CarmenBadInputTest, AGoodTinyLog) {
  write(kGood);
  const Log log = read_log(path_.string());
  EXPECT_EQ(log.param_front_laser_max_m, 80.99);
  RecordedInputs in;
  const Summary s = convert(log, Options{}, in);
  ASSERT_EQ(in.laser_scans.size(), 1u);
  EXPECT_EQ(in.laser_scans[0].value.ranges_m[1], 2.0f);
  EXPECT_TRUE(std::isinf(in.laser_scans[0].value.ranges_m[2]));
  EXPECT_EQ(in.laser_scans[0].value.range_max_m, 80.99);
  EXPECT_NEAR(s.laser.mounting.x_m, 0.1, 1e-12);
  // 0.1 s at 50 Hz: 5 samples after the first, the last at the second pose's stamp.
  ASSERT_EQ(in.ego.size(), 6u);
  EXPECT_EQ(in.ego.back().value.stamp_ns, 10'100'000'000);
  EXPECT_NEAR(in.ego.back().value.speed_mps, 0.5, 1e-9);
}

TEST_F(CarmenBadInputTest, NamesTheLine) {
  write(std::string(kGood) + "ODOM 1 2 x 0 0 0 10.2 host 0\n");
  EXPECT_NE(error().find(":6: theta: not a finite number: 'x'"), std::string::npos) << error();
  write(std::string(kGood) + "ODOM 1 2\n");
  EXPECT_NE(error().find(":6: ODOM needs 7 numbers, has 2"), std::string::npos) << error();
  write(std::string(kGood) + "FLASER 100000 1 2\n");
  EXPECT_NE(error().find(":6: FLASER beam count '100000'"), std::string::npos) << error();
  write(std::string(kGood) + "FLASER 3 1 2 3 0 0 0 0 0\n");
  EXPECT_NE(error().find(":6: FLASER with 3 beams needs 11 fields, has 9"), std::string::npos)
      << error();
  write(std::string(kGood) + "FLASER 3 1 -2 3 0 0 0 0 0 0 10.3 h 0\n");
  EXPECT_NE(error().find(":6: negative range -2"), std::string::npos) << error();
  write(std::string(kGood) + "ODOM 1 2 3 0 0 0 nan host 0\n");
  EXPECT_NE(error().find(":6: ipc_timestamp: not a finite number"), std::string::npos) << error();
  write(std::string(kGood) + "ODOM 1 2 3 0 0 0 1e300 host 0\n");
  EXPECT_NE(error().find(":6: ipc_timestamp out of range"), std::string::npos) << error();
  // Skip-and-count instead.
  write(std::string(kGood) + "ODOM 1 2\nFLASER -1\n");
  const Log log = read_log(path_.string(), true);
  EXPECT_EQ(log.malformed_lines, 2u);
  EXPECT_EQ(log.odom.size(), 2u);
  EXPECT_EQ(error(true), "");
}

TEST_F(CarmenBadInputTest, CompressedAndTruncatedFiles) {
  // gzip: the same tiny log reads the same.
  const std::string gz = path_.string() + ".gz";
  gzFile f = gzopen(gz.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  gzputs(f, kGood);
  gzclose(f);
  EXPECT_EQ(read_log(gz).odom.size(), 2u);
  // Cut in the middle: an error, not a short log.
  const auto size = std::filesystem::file_size(gz);
  std::filesystem::resize_file(gz, size - 10);
  try {
    read_log(gz);
    ADD_FAILURE() << "a truncated gzip file was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  std::filesystem::remove(gz);
  // bzip2, cut: the excerpt's first 100 kB.
  {
    std::ifstream in(kExcerpt, std::ios::binary);
    std::string head(100000, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    write(head);
  }
  EXPECT_NE(error().find("bzip2 data ends early"), std::string::npos) << error();
  // Garbage after a bzip2 magic.
  write("BZh9 this is not bzip2 data\n");
  EXPECT_NE(error().find("corrupt bzip2 data"), std::string::npos) << error();
  // Not there.
  std::filesystem::remove(path_);
  EXPECT_NE(error().find(":0: cannot open"), std::string::npos) << error();
  // A line without end (a binary file): refused with its line number, not read into memory.
  write(std::string(2u << 20, 'x'));
  EXPECT_NE(error().find(":1: line longer than"), std::string::npos) << error();
}

TEST(CarmenRatesTest, InverseOfACtrvArc) {
  const pfs::Pose2 start{1.0, 2.0, 0.3};
  for (const double yaw_rate : {0.0, 0.4, -1.2}) {
    const pfs::Pose2 end = pfs::integrate_ctrv(start, 0.8, yaw_rate, 0.5);
    const pfs::EgoRates r = rates_between(start, end, 0.5);
    EXPECT_NEAR(r.speed_mps, 0.8, 1e-9);
    EXPECT_NEAR(r.yaw_rate_radps, yaw_rate, 1e-9);
  }
  const pfs::Pose2 back = pfs::integrate_ctrv(start, -0.3, 0.2, 1.0);
  EXPECT_NEAR(rates_between(start, back, 1.0).speed_mps, -0.3, 1e-9);
}

}  // namespace
}  // namespace pfsd::carmen
