// MapPipeline: the rules pfsd, offline replay and the scene evaluator share, each with a known
// answer: stamp order across sensors, the ego-motion coverage and waiting rule, which
// measurements make maps, and the pose the map is placed with.
#include "pfs/pipeline/map_pipeline.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <optional>
#include <string>
#include <vector>

namespace pfs {
namespace {

constexpr StampNs kMs = 1'000'000;

RadarScan scan_at(StampNs stamp_ns) {
  RadarScan s;
  s.stamp_ns = stamp_ns;
  s.mounting = {3.5, 0.0, 0.5, 0.0, 0.0, 0.0};
  s.fov_azimuth_rad = 60.0 * M_PI / 180.0;
  s.fov_elevation_rad = 0.1;
  s.range_min_m = 0.5;
  s.range_max_m = 80.0;
  s.range_accuracy_m = 0.25;
  s.azimuth_accuracy_rad = 0.01;
  for (int i = -5; i <= 5; ++i) s.detections.push_back({30.0, 0.05 * i, 0.0, -10.0, 5.0});
  return s;
}

DisparityImage image_at(StampNs stamp_ns) {
  DisparityImage d;
  d.stamp_ns = stamp_ns;
  d.width = 64;
  d.height = 48;
  d.data.assign(64 * 48, 0);  // every pixel invalid: inserted, changes nothing
  d.fx_px = d.fy_px = 50.0;
  d.cx_px = 32.0;
  d.cy_px = 24.0;
  d.baseline_m = 0.3;
  d.mounting = {1.5, 0.0, 1.3, 0.0, 0.0, 0.0};
  return d;
}

/// Ego-motion at 100 Hz, 10 m/s straight ahead and 0.1 rad/s, from 0 to `until_ns`.
void drive(MapPipeline& p, StampNs from_ns, StampNs until_ns) {
  for (StampNs t = from_ns; t <= until_ns; t += 10 * kMs) {
    EgoMotion e;
    e.stamp_ns = t;
    e.speed_mps = 10.0;
    e.yaw_rate_radps = 0.1;
    ASSERT_EQ(p.add_ego_motion(e), SampleError::kNone);
  }
}

struct Log : PipelineSink {
  std::vector<std::string> events;
  std::vector<Pose2> map_poses;
  std::vector<Pose2> ego_poses;
  std::vector<StampNs> map_stamps;
  std::vector<std::optional<SharedPlacement>> shared;
  static std::string name(const Measurement& m) {
    return std::string(to_string(m.sensor())) + "@" + std::to_string(m.stamp_ns() / kMs);
  }
  void started(const Measurement& m) override { events.push_back("start " + name(m)); }
  void rejected(const Measurement& m, SampleError e) override {
    events.push_back("reject " + name(m) + " " + to_string(e));
  }
  void map(const Measurement& m, const PipelineMap& out) override {
    events.push_back("map " + name(m));
    map_poses.push_back(out.map.map_pose_in_world);
    ego_poses.push_back(out.pose.pose_in_world);
    map_stamps.push_back(out.map.stamp_ns);
    shared.push_back(out.shared);
  }
  void done(const Measurement& m) override { events.push_back("done " + name(m)); }
  void inserted(const Measurement& m, const MapperUpdate&) override {
    events.push_back("insert " + name(m));
  }
  void extraction_failed(const Measurement& m, const char*) override {
    events.push_back("failed " + name(m));
  }
  void map_skipped(const Measurement& m, MapSkip why) override {
    events.push_back("skip " + name(m) + " " + to_string(why));
  }
  std::vector<std::string> only(const std::string& prefix) const {
    std::vector<std::string> r;
    for (const auto& e : events)
      if (e.rfind(prefix, 0) == 0) r.push_back(e);
    return r;
  }
};

TEST(MapPipeline, ProcessesInStampOrderAcrossSensors) {
  MapPipeline p(MapPipelineOptions{});
  drive(p, 0, 500 * kMs);
  const RadarScan r1 = scan_at(300 * kMs), r2 = scan_at(100 * kMs);
  const DisparityImage d = image_at(200 * kMs);
  ASSERT_TRUE(p.push(Measurement::of(r1, 0)));
  ASSERT_TRUE(p.push(Measurement::of(d, 0)));
  ASSERT_TRUE(p.push(Measurement::of(r2, 0)));
  Log log;
  EXPECT_EQ(p.process(0, log), 3);
  EXPECT_EQ(log.only("start"),
            (std::vector<std::string>{"start radar@100", "start stereo@200", "start radar@300"}));
  EXPECT_EQ(p.pending(), 0u);
}

TEST(MapPipeline, AMeasurementAheadOfEgoMotionWaitsAndHoldsBackNewerOnes) {
  MapPipelineOptions o;
  o.max_ego_wait_s = 0.1;
  MapPipeline p(o);
  drive(p, 0, 200 * kMs);
  // 200 ms + 50 ms extrapolation is covered; 260 ms is not yet.
  const RadarScan covered = scan_at(240 * kMs), ahead = scan_at(260 * kMs);
  const RadarScan behind = scan_at(270 * kMs);
  p.push(Measurement::of(ahead, 1000 * kMs));
  p.push(Measurement::of(behind, 1000 * kMs));
  p.push(Measurement::of(covered, 1000 * kMs));
  Log log;
  EXPECT_EQ(p.process(1000 * kMs, log), 1);  // 240 only
  EXPECT_EQ(p.pending(), 2u);
  // The next ego sample covers 260 and 270.
  drive(p, 210 * kMs, 220 * kMs);
  EXPECT_EQ(p.process(1010 * kMs, log), 2);
  EXPECT_EQ(log.only("map"), (std::vector<std::string>{"map radar@240", "map radar@260",
                                                       "map radar@270"}));
}

TEST(MapPipeline, AfterWaitingLongEnoughTheMapperDecidesAndSaysWhy) {
  MapPipelineOptions o;
  o.max_ego_wait_s = 0.1;
  MapPipeline p(o);
  drive(p, 0, 200 * kMs);
  const RadarScan ahead = scan_at(400 * kMs);
  p.push(Measurement::of(ahead, 1000 * kMs));
  Log log;
  EXPECT_EQ(p.process(1050 * kMs, log), 0);  // still within max_ego_wait_s
  EXPECT_EQ(p.process(1101 * kMs, log), 1);
  EXPECT_EQ(log.only("reject"),
            (std::vector<std::string>{"reject radar@400 stamp_after_ego_motion"}));
  EXPECT_EQ(log.only("done"), (std::vector<std::string>{"done radar@400"}));
}

TEST(MapPipeline, ImagesMakeMapsOnlyWhileNoScanWasInsertedRecently) {
  MapPipelineOptions o;
  o.scan_timeout_s = 0.5;
  MapPipeline p(o);
  drive(p, 0, 3000 * kMs);
  std::deque<DisparityImage> images;
  std::deque<RadarScan> scans;
  Log log;
  const auto image = [&](StampNs t, std::int64_t now) {
    images.push_back(image_at(t));
    p.push(Measurement::of(images.back(), now));
    p.process(now, log);
  };
  const auto radar = [&](StampNs t, std::int64_t now) {
    scans.push_back(scan_at(t));
    p.push(Measurement::of(scans.back(), now));
    p.process(now, log);
  };
  image(100 * kMs, 100 * kMs);   // no scan ever: a map
  radar(200 * kMs, 200 * kMs);   // a map
  image(300 * kMs, 300 * kMs);   // radar live: no map
  image(800 * kMs, 800 * kMs);   // 0.6 s after the scan: a map
  EXPECT_EQ(log.only("map"), (std::vector<std::string>{"map stereo@100", "map radar@200",
                                                       "map stereo@800"}));
}

TEST(MapPipeline, TheMapIsPlacedWithTheEgoPoseAtItsStamp) {
  MapPipeline p(MapPipelineOptions{});
  drive(p, 0, 1000 * kMs);
  const RadarScan r = scan_at(555 * kMs);  // between two ego samples: interpolated
  p.push(Measurement::of(r, 0));
  Log log;
  p.process(0, log);
  ASSERT_EQ(log.map_poses.size(), 1u);
  const EgoPoseResult expected = p.mapper().ego_motion().pose_at(555 * kMs);
  ASSERT_TRUE(expected.ok());
  EXPECT_EQ(log.map_stamps[0], 555 * kMs);
  EXPECT_DOUBLE_EQ(log.map_poses[0].x_m, expected.pose_in_world.x_m);
  EXPECT_DOUBLE_EQ(log.map_poses[0].y_m, expected.pose_in_world.y_m);
  EXPECT_DOUBLE_EQ(log.map_poses[0].yaw_rad, expected.pose_in_world.yaw_rad);
  EXPECT_DOUBLE_EQ(log.ego_poses[0].x_m, expected.pose_in_world.x_m);
  // 10 m/s for 0.555 s on a gentle arc.
  EXPECT_NEAR(log.map_poses[0].x_m, 5.55, 0.05);
  EXPECT_NEAR(log.map_poses[0].yaw_rad, 0.0555, 1e-6);
}

TEST(MapPipeline, MapsCarryTheirPoseInTheSharedFrameOnceGlobalPosesCame) {
  MapPipeline p(MapPipelineOptions{});
  drive(p, 0, 1000 * kMs);
  const RadarScan before = scan_at(100 * kMs);
  p.push(Measurement::of(before, 0));
  Log log;
  p.process(0, log);
  ASSERT_EQ(log.shared.size(), 1u);
  EXPECT_FALSE(log.shared[0]);  // no global pose yet: no shared frame
  // Noise-free global poses at 10 Hz: T_shared_odom = truth exactly.
  const Pose2 truth{500.0, -200.0, 1.0};
  for (StampNs t = 0; t <= 1000 * kMs; t += 100 * kMs) {
    GlobalPose g;
    g.stamp_ns = t;
    g.pose_in_shared = truth.compose(p.mapper().ego_motion().pose_at(t).pose_in_world);
    g.var_x_m2 = g.var_y_m2 = 0.25;
    g.var_yaw_rad2 = 0.01;
    ASSERT_EQ(p.add_global_pose(g, 1000 * kMs), SampleError::kNone) << t;
  }
  GlobalPose future;
  future.stamp_ns = 2000 * kMs;
  EXPECT_EQ(p.add_global_pose(future, 1000 * kMs), SampleError::kStampInFuture);
  EXPECT_EQ(p.add_global_pose(future), SampleError::kStampAfterEgoMotion);
  const RadarScan r = scan_at(955 * kMs);
  p.push(Measurement::of(r, 0));
  p.process(0, log);
  ASSERT_EQ(log.shared.size(), 2u);
  ASSERT_TRUE(log.shared[1]);
  const Pose2 expected = truth.compose(log.map_poses[1]);
  EXPECT_NEAR(log.shared[1]->map_pose_in_shared.x_m, expected.x_m, 1e-6);
  EXPECT_NEAR(log.shared[1]->map_pose_in_shared.y_m, expected.y_m, 1e-6);
  EXPECT_NEAR(log.shared[1]->map_pose_in_shared.yaw_rad, expected.yaw_rad, 1e-6);
  EXPECT_NEAR(log.shared[1]->age_s, 0.045, 1e-9);
  EXPECT_GT(log.shared[1]->sigma_position_m, 0.0);
  EXPECT_LT(log.shared[1]->sigma_position_m, 0.5);
  // Beyond max_age_s from the fit's newest pair, a map has no shared frame.
  EXPECT_FALSE(p.shared_placement(1000 * kMs + 2001 * kMs, log.map_poses[1]));
}

TEST(MapPipeline, RefusesMoreThanMaxPending) {
  MapPipelineOptions o;
  o.max_pending = 2;
  MapPipeline p(o);
  const RadarScan r = scan_at(0);
  EXPECT_TRUE(p.push(Measurement::of(r, 0)));
  EXPECT_TRUE(p.push(Measurement::of(r, 0)));
  EXPECT_FALSE(p.push(Measurement::of(r, 0)));
  EXPECT_EQ(p.pending(), 2u);
}

TEST(MapPipeline, FlushProcessesWhatCanNeverBeCovered) {
  MapPipeline p(MapPipelineOptions{});
  drive(p, 0, 100 * kMs);
  const RadarScan late = scan_at(900 * kMs);
  p.push(Measurement::of(late, 0));
  Log log;
  EXPECT_EQ(p.process(0, log), 0);
  EXPECT_EQ(p.flush(0, log), 1);
  EXPECT_EQ(log.only("reject"),
            (std::vector<std::string>{"reject radar@900 stamp_after_ego_motion"}));
}

// Issue #18, defect 8: a repeated or late stamp made a map stamped at or before the last one.
TEST(MapPipeline, MapsNeverGoOutWithARepeatedOrBackwardsStamp) {
  MapPipeline p(MapPipelineOptions{});
  drive(p, 0, 1000 * kMs);
  const RadarScan first = scan_at(300 * kMs), repeated = scan_at(300 * kMs);
  const RadarScan late = scan_at(200 * kMs), next = scan_at(400 * kMs);
  Log log;
  p.push(Measurement::of(first, 0));
  p.process(0, log);
  p.push(Measurement::of(repeated, 0));
  p.push(Measurement::of(late, 0));
  p.process(0, log);
  p.push(Measurement::of(next, 0));
  p.process(0, log);
  // Both are in the grid (the next map has them); neither makes a map of its own.
  EXPECT_EQ(log.only("insert"), (std::vector<std::string>{"insert radar@300", "insert radar@200",
                                                          "insert radar@300", "insert radar@400"}));
  EXPECT_EQ(log.only("map"), (std::vector<std::string>{"map radar@300", "map radar@400"}));
  EXPECT_EQ(log.only("skip"),
            (std::vector<std::string>{"skip radar@200 stamp_not_after_last_map",
                                      "skip radar@300 stamp_not_after_last_map"}));
  EXPECT_EQ(p.maps_skipped(MapSkip::kStampNotAfterLastMap), 2u);
  EXPECT_EQ(p.maps_skipped(MapSkip::kRateLimit), 0u);
}

// Issue #18, defect 8: scans stamped 9 s back (in the ego-motion history, the ego pose then
// 85 m away, outside the 80 m grid) each made an extraction that failed, and a log line.
TEST(MapPipeline, StaleScansAreInsertedWithoutAnExtractionThatMustFail) {
  MapPipeline p(MapPipelineOptions{});
  drive(p, 0, 10000 * kMs);
  std::deque<RadarScan> scans;
  Log log;
  scans.push_back(scan_at(9990 * kMs));
  p.push(Measurement::of(scans.back(), 0));
  p.process(0, log);
  for (int i = 0; i < 50; ++i) {
    scans.push_back(scan_at((1000 + i) * kMs));
    ASSERT_TRUE(p.push(Measurement::of(scans.back(), 0)));
    p.process(0, log);
  }
  EXPECT_EQ(log.only("map").size(), 1u);
  EXPECT_EQ(log.only("insert").size(), 51u);
  EXPECT_TRUE(log.only("failed").empty());
  EXPECT_EQ(p.maps_skipped(MapSkip::kStampNotAfterLastMap), 50u);
}

// Issue #18, defect 7: every accepted scan made a map, so any writer set the map rate.
TEST(MapPipeline, TheMapRateIsCappedByMeasurementStamp) {
  for (const double rate_hz : {100.0, 0.0}) {
    MapPipelineOptions o;
    o.max_map_rate_hz = rate_hz;
    MapPipeline p(o);
    drive(p, 0, 1000 * kMs);
    std::deque<RadarScan> scans;
    Log log;
    for (int i = 0; i < 20; ++i) {  // 1 ms apart: 1000 scans per second
      scans.push_back(scan_at((500 + i) * kMs));
      p.push(Measurement::of(scans.back(), 0));
    }
    p.process(0, log);
    EXPECT_EQ(log.only("insert").size(), 20u);
    if (rate_hz > 0.0) {
      // 1 ms of slack: a map 9 ms or more after the last one.
      EXPECT_EQ(log.only("map"), (std::vector<std::string>{"map radar@500", "map radar@509",
                                                           "map radar@518"}));
      EXPECT_EQ(p.maps_skipped(MapSkip::kRateLimit), 17u);
    } else {
      EXPECT_EQ(log.only("map").size(), 20u);
      EXPECT_EQ(p.maps_skipped(MapSkip::kRateLimit), 0u);
    }
  }
}

// A looped replay goes back in time: once ego-motion has restarted, maps come again.
TEST(MapPipeline, ARestartedEgoMotionHistoryRestartsTheStampOrder) {
  MapPipeline p(MapPipelineOptions{});
  drive(p, 0, 1000 * kMs);
  const RadarScan before = scan_at(900 * kMs), after = scan_at(100 * kMs);
  Log log;
  p.push(Measurement::of(before, 0));
  p.process(0, log);
  for (StampNs t = 0; t <= 200 * kMs; t += 10 * kMs) {  // confirmed after a few samples
    EgoMotion e;
    e.stamp_ns = t;
    e.speed_mps = 10.0;
    p.add_ego_motion(e);
  }
  ASSERT_TRUE(p.mapper().ego_motion().covers(100 * kMs));
  p.push(Measurement::of(after, 0));
  p.process(0, log);
  EXPECT_EQ(log.only("map"), (std::vector<std::string>{"map radar@900", "map radar@100"}));
}

TEST(MapPipeline, RejectsBadOptions) {
  MapPipelineOptions o;
  o.max_ego_wait_s = -1.0;
  EXPECT_THROW(MapPipeline{o}, std::invalid_argument);
  o = {};
  o.max_pending = 0;
  EXPECT_THROW(MapPipeline{o}, std::invalid_argument);
  o = {};
  o.max_map_rate_hz = -1.0;
  EXPECT_THROW(MapPipeline{o}, std::invalid_argument);
}

}  // namespace
}  // namespace pfs
