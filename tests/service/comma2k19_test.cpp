// Real data: one minute of highway driving from comma2k19 (MIT, tests/fixtures/comma2k19/
// ATTRIBUTION.md) converted to pfsd's inputs. The converted ego-motion, integrated by core, must
// follow the fused global pose; the converted radar tracks, mapped by core, must leave the moving
// cars out of the grid.
#include "pfsd/formats/comma2k19.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "pfs/mapping/ego_motion.hpp"
#include "pfs/mapping/grid_mapper.hpp"

namespace pfsd::comma2k19 {
namespace {

const std::string kDir = std::string(PFS_FIXTURE_DIR) + "/comma2k19";

const RecordedInputs& converted() {
  static const RecordedInputs r = [] {
    RecordedInputs out;
    convert(kDir, Options{}, out);
    return out;
  }();
  return r;
}
const GlobalTrajectory& truth() {
  static const GlobalTrajectory t = read_global_pose(kDir + "/global_pose.csv");
  return t;
}

TEST(Comma2k19Test, ConvertsTheExampleMinute) {
  RecordedInputs out;
  const Summary s = convert(kDir, Options{}, out);
  std::printf(
      "comma2k19: %zu radar rows -> %zu scans, %zu tracks (%zu invalid, %zu outside "
      "limits); %zu speed rows -> %zu ego samples (%zu without IMU); IMU vertical axis "
      "%d sign %+.0f tilt %.2f deg; %.2f s\n",
      s.radar_rows, s.radar_scans, s.radar_tracks, s.tracks_invalid, s.tracks_outside_limits,
      s.speed_rows, s.ego_samples, s.ego_without_imu, s.imu.vertical_axis, s.imu.up_sign,
      s.imu.tilt_rad * 180.0 / M_PI,
      static_cast<double>(s.last_stamp_ns - s.first_stamp_ns) * 1e-9);
  EXPECT_EQ(s.radar_rows, 10100u);
  EXPECT_EQ(s.radar_tracks + s.tracks_invalid + s.tracks_outside_limits, s.radar_rows);
  EXPECT_EQ(s.radar_tracks, 10100u);  // this minute has no empty slot in its rows
  // ~20 Hz over 60 s.
  EXPECT_GT(s.radar_scans, 1150u);
  EXPECT_LT(s.radar_scans, 1300u);
  EXPECT_EQ(s.speed_rows, 4974u);
  EXPECT_GE(s.ego_samples, 4970u);
  // The device looks forward with its z axis down (phone-style axes): up = -z.
  EXPECT_EQ(s.imu.vertical_axis, 2);
  EXPECT_EQ(s.imu.up_sign, -1.0);
  EXPECT_LT(s.imu.tilt_rad, 10.0 * M_PI / 180.0);
  EXPECT_EQ(out.radar_scans.size(), s.radar_scans);
  EXPECT_EQ(out.ego.size(), s.ego_samples);
  // At most 16 tracks per cycle, log time never goes backwards across both streams.
  pfs::StampNs last = 0;
  std::size_t e = 0, r = 0;
  while (e < out.ego.size() || r < out.radar_scans.size()) {
    const bool take_ego =
        r >= out.radar_scans.size() ||
        (e < out.ego.size() && out.ego[e].log_time_ns <= out.radar_scans[r].log_time_ns);
    const pfs::StampNs t = take_ego ? out.ego[e++].log_time_ns : out.radar_scans[r++].log_time_ns;
    ASSERT_GE(t, last);
    last = t;
  }
  for (const auto& scan : out.radar_scans) {
    EXPECT_LE(scan.value.detections.size(), 16u);
    EXPECT_LE(scan.value.stamp_ns, scan.log_time_ns);
    EXPECT_LT(scan.log_time_ns - scan.value.stamp_ns, 20'000'000);
  }
  // First track row: 46408.5877, forward 74.54, left -2.76, x speed 3.6.
  const pfs::RadarDetection& d = out.radar_scans.front().value.detections.front();
  EXPECT_EQ(out.radar_scans.front().value.stamp_ns, 46408'587'700'000);
  EXPECT_NEAR(d.range_m, std::hypot(74.54, -2.76), 1e-9);
  EXPECT_NEAR(d.azimuth_rad, std::atan2(-2.76, 74.54), 1e-12);
  EXPECT_NEAR(d.range_rate_mps, 3.6 * 74.54 / std::hypot(74.54, 2.76), 1e-9);
  // First speed row: 46408.5895, 7.97430556 m/s.
  EXPECT_EQ(out.ego.front().value.stamp_ns, 46408'589'500'000);
  EXPECT_DOUBLE_EQ(out.ego.front().value.speed_mps, 7.97430556);
}

TEST(Comma2k19Test, GlobalPoseIsALocalTrajectory) {
  const GlobalTrajectory& t = truth();
  ASSERT_EQ(t.samples().size(), 1200u);
  EXPECT_NEAR(t.enu().front().position_m.norm(), 0.0, 1e-9);
  // California (Highway 280): ~37 N, ~122 W.
  EXPECT_NEAR(t.origin_latitude_rad() * 180.0 / M_PI, 37.4, 0.5);
  EXPECT_NEAR(t.origin_longitude_rad() * 180.0 / M_PI, -122.2, 0.5);
  // A road is nearly level: height changes little against the distance driven.
  const double distance = t.distance_m();
  EXPECT_GT(distance, 500.0);
  EXPECT_LT(std::abs(t.enu().back().position_m.z()), 0.05 * distance);
  // The device looks along the road: its heading follows the course to within its mounting yaw
  // (constant) and noise.
  double max_diff = 0.0, mean_diff = 0.0;
  for (const EnuPose& p : t.enu()) {
    const double diff = pfs::Pose2::wrap_angle(p.heading_rad - p.course_rad);
    mean_diff += diff / static_cast<double>(t.enu().size());
    max_diff = std::max(max_diff, std::abs(diff));
  }
  std::printf(
      "comma2k19 global pose: %.1f m driven, device heading - course: mean %.2f deg, "
      "max %.2f deg\n",
      distance, mean_diff * 180.0 / M_PI, max_diff * 180.0 / M_PI);
  EXPECT_LT(max_diff, 5.0 * M_PI / 180.0);
  ASSERT_TRUE(t.pose_at(t.enu()[10].stamp_ns).has_value());
  EXPECT_FALSE(t.pose_at(t.enu().front().stamp_ns - 1).has_value());
}

struct Drift {
  double distance_m = 0.0;        ///< driven, from the global pose
  double final_position_m = 0.0;  ///< at the last ego sample
  double max_position_m = 0.0;
  double final_heading_rad = 0.0;
  double max_heading_rad = 0.0;
  /// Heading change over 1 s windows (every 0.5 s), integrated ego-motion against the global
  /// pose: RMS difference and correlation. On a straight minute the end-point drift hardly
  /// depends on the yaw rate's sign; the windows do.
  double window_rms_rad = 0.0;
  double window_correlation = 0.0;
  int rejected = 0;
  double percent() const { return 100.0 * final_position_m / distance_m; }
};

/// Integrates the converted ego-motion with core's buffer from the global pose at the first
/// sample (aligned in position and heading) and compares at every sample.
Drift drift_of(const RecordedInputs& in) {
  const GlobalTrajectory& t = truth();
  Drift d;
  std::optional<pfs::EgoMotionBuffer> buffer;
  pfs::EgoMotionOptions options;
  options.history_size_samples = 8192;  // the whole minute, for the windows
  pfs::Vec2 last_truth;
  for (const auto& e : in.ego) {
    const std::optional<pfs::Pose2> gt = t.pose_at(e.value.stamp_ns);
    if (!gt) continue;
    if (!buffer) {
      buffer.emplace(options, *gt);
      last_truth = gt->position();
    }
    if (buffer->add(e.value) != pfs::SampleError::kNone) {
      ++d.rejected;
      continue;
    }
    const pfs::Pose2 p = buffer->latest_pose();
    d.distance_m += (gt->position() - last_truth).norm();
    last_truth = gt->position();
    d.final_position_m = (p.position() - gt->position()).norm();
    d.final_heading_rad = std::abs(pfs::Pose2::wrap_angle(p.yaw_rad - gt->yaw_rad));
    d.max_position_m = std::max(d.max_position_m, d.final_position_m);
    d.max_heading_rad = std::max(d.max_heading_rad, d.final_heading_rad);
  }
  std::vector<double> truth_change, ego_change;
  const std::vector<EnuPose>& enu = t.enu();
  for (std::size_t i = 0; i + 20 < enu.size(); i += 10) {
    const pfs::EgoPoseResult a = buffer->pose_at(enu[i].stamp_ns);
    const pfs::EgoPoseResult b = buffer->pose_at(enu[i + 20].stamp_ns);
    if (!a.ok() || !b.ok()) continue;
    truth_change.push_back(pfs::Pose2::wrap_angle(enu[i + 20].heading_rad - enu[i].heading_rad));
    ego_change.push_back(pfs::Pose2::wrap_angle(b.pose_in_world.yaw_rad - a.pose_in_world.yaw_rad));
  }
  const auto n = static_cast<double>(truth_change.size());
  double mt = 0.0, me = 0.0, sq = 0.0;
  for (std::size_t i = 0; i < truth_change.size(); ++i) {
    mt += truth_change[i] / n;
    me += ego_change[i] / n;
    sq += (ego_change[i] - truth_change[i]) * (ego_change[i] - truth_change[i]) / n;
  }
  double cov = 0.0, vt = 0.0, ve = 0.0;
  for (std::size_t i = 0; i < truth_change.size(); ++i) {
    cov += (truth_change[i] - mt) * (ego_change[i] - me);
    vt += (truth_change[i] - mt) * (truth_change[i] - mt);
    ve += (ego_change[i] - me) * (ego_change[i] - me);
  }
  d.window_rms_rad = std::sqrt(sq);
  d.window_correlation = cov / std::sqrt(vt * ve);
  return d;
}

void print(const char* what, const Drift& d) {
  std::printf(
      "comma2k19 ego-motion drift (%s): %.1f m driven, final %.2f m (%.2f %%), max %.2f m, "
      "heading final %.2f deg max %.2f deg; 1 s heading changes: RMS %.3f deg, "
      "correlation %.3f; %d rejected\n",
      what, d.distance_m, d.final_position_m, d.percent(), d.max_position_m,
      d.final_heading_rad * 180.0 / M_PI, d.max_heading_rad * 180.0 / M_PI,
      d.window_rms_rad * 180.0 / M_PI, d.window_correlation, d.rejected);
}

// Thresholds: a correct conversion passes them with a margin; a wrong gyro axis or sign fails
// at least one of them by far (next test). Measured: 2.15 % (21.7 m of 1011 m), heading 1.99 deg,
// windows RMS 0.050 deg and correlation 0.976. The end-point drift is mostly the gyro's residual
// bias (~0.03 deg/s: 2 deg over the minute, ~17 m sideways) and CAN speed reading 0.7 % low.
constexpr double kMaxDriftPercent = 3.0;
constexpr double kMaxHeadingDriftRad = 3.0 * M_PI / 180.0;
constexpr double kMaxWindowRmsRad = 0.1 * M_PI / 180.0;
constexpr double kMinWindowCorrelation = 0.8;

bool passes(const Drift& d) {
  return d.percent() < kMaxDriftPercent && d.max_heading_rad < kMaxHeadingDriftRad &&
         d.window_rms_rad < kMaxWindowRmsRad && d.window_correlation > kMinWindowCorrelation;
}

TEST(Comma2k19Test, EgoMotionFollowsTheGlobalPose) {
  const Drift d = drift_of(converted());
  print("estimated axis", d);
  std::printf("comma2k19 device yaw in the car %.2f deg\n",
              truth().device_yaw_in_car_rad() * 180.0 / M_PI);
  EXPECT_EQ(d.rejected, 0);
  EXPECT_GT(d.distance_m, 1000.0);
  EXPECT_LT(d.percent(), kMaxDriftPercent);
  EXPECT_LT(d.max_position_m, kMaxDriftPercent / 100.0 * d.distance_m);
  EXPECT_LT(d.max_heading_rad, kMaxHeadingDriftRad);
  EXPECT_LT(d.window_rms_rad, kMaxWindowRmsRad);
  EXPECT_GT(d.window_correlation, kMinWindowCorrelation);
}

TEST(Comma2k19Test, WrongGyroAxisOrSignFailsTheDriftThresholds) {
  const Summary right = [] {
    RecordedInputs unused;
    return convert(kDir, Options{}, unused);
  }();
  struct Case {
    const char* name;
    int axis;
    double sign;
  };
  for (const Case c : {Case{"x axis", 0, -1.0}, Case{"-x axis", 0, 1.0}, Case{"y axis", 1, -1.0},
                       Case{"-y axis", 1, 1.0}, Case{"z, wrong sign", 2, 1.0}}) {
    Options o;
    o.imu_mounting = right.imu;
    o.imu_mounting->vertical_axis = c.axis;
    o.imu_mounting->up_sign = c.sign;
    RecordedInputs in;
    convert(kDir, o, in);
    const Drift d = drift_of(in);
    print(c.name, d);
    EXPECT_FALSE(passes(d)) << c.name;
  }
}

struct MovingCheck {
  int moving = 0, moving_occupied = 0;
  int stationary = 0, stationary_occupied = 0;
  int scans_inserted = 0;
};

/// Maps the converted radar with core's GridMapper and looks, after each scan, at the cell of
/// each of its tracks: moving cars (range rate far from a static target's) must not be occupied.
MovingCheck map_radar(double moving_threshold_mps) {
  const RecordedInputs& in = converted();
  pfs::GridMapperOptions o;
  o.grid.size_x_m = 200.0;  // the tracks reach 184 m ahead
  o.grid.size_y_m = 200.0;
  o.grid.resolution_m = 0.5;
  o.radar.moving_range_rate_threshold_mps = moving_threshold_mps;
  // Tracks only: a beam without a track says nothing (the radar reports at most 16 objects).
  o.radar.free_when_no_detection = false;
  pfs::GridMapper mapper(o);
  MovingCheck c;
  std::size_t e = 0;
  for (const auto& scan : in.radar_scans) {
    while (e < in.ego.size() && in.ego[e].log_time_ns <= scan.log_time_ns)
      mapper.add_ego_motion(in.ego[e++].value);
    if (!mapper.insert_radar(scan.value).ok()) continue;
    ++c.scans_inserted;
    const pfs::EgoPoseResult pose = mapper.ego_motion().pose_at(scan.value.stamp_ns);
    const pfs::Pose2 sensor = pose.pose_in_world.compose(
        {scan.value.mounting.x_m, scan.value.mounting.y_m, scan.value.mounting.yaw_rad});
    for (const pfs::RadarDetection& d : scan.value.detections) {
      const double rr_static =
          pfs::static_range_rate_mps(scan.value.mounting, pose.rates, d.azimuth_rad, 0.0);
      const double diff = std::abs(d.range_rate_mps - rr_static);
      const bool moving = diff > 2.0;
      const bool stationary = diff < 0.3;
      if (!moving && !stationary) continue;
      int col, row;
      const pfs::Vec2 p = sensor.transform(
          {d.range_m * std::cos(d.azimuth_rad), d.range_m * std::sin(d.azimuth_rad)});
      if (!mapper.grid().world_to_cell(p, col, row)) continue;
      const bool occupied = mapper.grid().log_odds(col, row) > 0;
      if (moving) {
        ++c.moving;
        c.moving_occupied += occupied ? 1 : 0;
      } else {
        ++c.stationary;
        c.stationary_occupied += occupied ? 1 : 0;
      }
    }
  }
  return c;
}

TEST(Comma2k19Test, MovingCarsNeverBecomeOccupiedCells) {
  const MovingCheck c = map_radar(pfs::RadarModelOptions{}.moving_range_rate_threshold_mps);
  std::printf(
      "comma2k19 radar grid: %d scans; moving tracks %d, on occupied cells %d; "
      "stationary tracks %d, on occupied cells %d\n",
      c.scans_inserted, c.moving, c.moving_occupied, c.stationary, c.stationary_occupied);
  EXPECT_GT(c.scans_inserted, 1100);
  EXPECT_GT(c.moving, 3000);  // mostly moving cars on a highway
  EXPECT_LE(c.moving_occupied, c.moving / 100);
  EXPECT_GT(c.stationary, 50);
  EXPECT_GT(c.stationary_occupied, c.stationary / 2);  // stationary tracks may be mapped
}

TEST(Comma2k19Test, WithoutTheMovingFilterTheCarsAreMapped) {
  // Negative control: with the filter off the same cells are occupied, so the test above
  // measures the Doppler conversion and not only the cells' geometry.
  const MovingCheck c = map_radar(0.0);
  std::printf(
      "comma2k19 radar grid without the moving filter: moving tracks %d, on occupied "
      "cells %d\n",
      c.moving, c.moving_occupied);
  EXPECT_GT(c.moving_occupied, c.moving / 2);
}

// --- malformed input ---------------------------------------------------------------------------

class Comma2k19BadInputTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        std::filesystem::path(testing::TempDir()) / ("comma2k19_bad_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    for (const char* f :
         {"can_radar.csv", "can_speed.csv", "imu_accelerometer.csv", "imu_gyro.csv"})
      std::filesystem::copy_file(kDir + "/" + f, dir_ / f,
                                 std::filesystem::copy_options::overwrite_existing);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  void write(const char* file, const std::string& text) { std::ofstream(dir_ / file) << text; }
  std::string error() {
    RecordedInputs out;
    try {
      convert(dir_.string(), Options{}, out);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  std::filesystem::path dir_;
};

TEST_F(Comma2k19BadInputTest, NamesFileAndLine) {
  write("can_speed.csv", "t_s,speed_mps\n1.0,2.0\n1.1,abc\n");
  EXPECT_NE(error().find("can_speed.csv:3: column speed_mps: not a number"), std::string::npos)
      << error();
  write("can_speed.csv", "t_s,speed_mps\n1.0,2.0\n1.1\n");
  EXPECT_NE(error().find("can_speed.csv:3: 1 fields"), std::string::npos) << error();
  write("can_speed.csv", "t_s,speed_mps\n1.0,2.0\n0.9,2.0\n");
  EXPECT_NE(error().find("can_speed.csv:3: time goes backwards"), std::string::npos) << error();
  write("can_speed.csv", "t_s,velocity\n1.0,2.0\n");
  EXPECT_NE(error().find("can_speed.csv:1: no column 'speed_mps'"), std::string::npos) << error();
  write("can_speed.csv", "t_s,speed_mps\n1e300,2.0\n");
  EXPECT_NE(error().find("can_speed.csv:2: time stamp out of range"), std::string::npos) << error();
  write("can_speed.csv", "");
  EXPECT_NE(error().find("can_speed.csv:1: empty file"), std::string::npos) << error();
  std::filesystem::remove(dir_ / "imu_gyro.csv");
  EXPECT_NE(error().find("imu_gyro.csv:0: cannot open"), std::string::npos) << error();
}

TEST_F(Comma2k19BadInputTest, EmptyTrackSlotsAreDropped) {
  write("can_radar.csv",
        "t_s,forward_m,left_m,relative_speed_mps,unused_1,unused_2,track_address,new_track\n"
        "10.000,50,1,-3,nan,nan,528,0\n"
        "10.001,255,0,0,nan,nan,529,0\n"
        "10.002,nan,0,0,nan,nan,530,0\n"
        "10.003,0,0,0,nan,nan,531,0\n"
        "10.004,30,40,0,nan,nan,532,0\n"   // 53 deg: outside the FOV
        "10.050,60,-1,-3,nan,nan,528,0\n"  // next cycle
        "10.052,61,-1,-3,nan,nan,529,0\n"
        "10.053,62,-1,-3,nan,nan,529,0\n");  // slot 529 again: a third cycle
  RecordedInputs out;
  const Summary s = convert(dir_.string(), Options{}, out);
  EXPECT_EQ(s.radar_scans, 3u);
  EXPECT_EQ(s.tracks_invalid, 3u);
  EXPECT_EQ(s.tracks_outside_limits, 1u);
  EXPECT_EQ(s.radar_tracks, 4u);
  ASSERT_EQ(out.radar_scans.size(), 3u);
  EXPECT_EQ(out.radar_scans[0].value.detections.size(), 1u);
  EXPECT_EQ(out.radar_scans[0].log_time_ns, 10'004'000'000);
  EXPECT_EQ(out.radar_scans[1].value.detections.size(), 2u);
  EXPECT_EQ(out.radar_scans[2].value.stamp_ns, 10'053'000'000);
}

TEST(Comma2k19ImuTest, MountingFromGravity) {
  std::vector<Vec3Sample> a(10);
  for (Vec3Sample& s : a) s.value = {0.3, 9.7, -0.5};
  const ImuMounting m = estimate_imu_mounting(a);
  EXPECT_EQ(m.vertical_axis, 1);
  EXPECT_EQ(m.up_sign, 1.0);
  EXPECT_NEAR(m.yaw_rate_radps({0.0, 0.2, 0.0}), 0.2, 1e-12);
  for (Vec3Sample& s : a) s.value = {0.0, 0.1, 0.2};  // not an accelerometer at rest
  EXPECT_THROW(estimate_imu_mounting(a), std::invalid_argument);
  EXPECT_THROW(estimate_imu_mounting({}), std::invalid_argument);
}

}  // namespace
}  // namespace pfsd::comma2k19
