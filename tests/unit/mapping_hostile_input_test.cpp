// Attacks of a hostile publisher on the mapping front end, each reproduced as it was reported:
// samples that pass every other check but cost seconds, overflow a cast, or poison a stamp
// history. Every test here failed before its fix.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "pfs/mapping/grid_mapper.hpp"

namespace pfs {
namespace {

constexpr StampNs kMs = 1'000'000;

// 100 Hz ego-motion over [0, 1 s], standing still.
GridMapper standing_mapper() {
  GridMapper m({});
  for (int i = 0; i <= 100; ++i) {
    EgoMotion e;
    e.stamp_ns = i * 10 * kMs;
    EXPECT_EQ(m.add_ego_motion(e), SampleError::kNone);
  }
  return m;
}

// The reported scan: a full 360 degree list of `n` detections spread over the grid's range,
// every one plausible, with the accuracies the attacker chose.
RadarScan wide_scan(int n, double range_accuracy_m, double azimuth_accuracy_rad) {
  RadarScan s;
  s.stamp_ns = 500 * kMs;
  s.fov_azimuth_rad = 2.0 * M_PI;
  s.range_min_m = 0.5;
  s.range_max_m = 200.0;
  s.range_accuracy_m = range_accuracy_m;
  s.azimuth_accuracy_rad = azimuth_accuracy_rad;
  for (int i = 0; i < n; ++i) {
    RadarDetection d;
    d.azimuth_rad = (static_cast<double>(i) / n - 0.5) * 2.0 * M_PI;
    d.range_m = 5.0 + 55.0 * std::fmod(i * 0.6180339887, 1.0);  // up to the grid's corners
    s.detections.push_back(d);
  }
  return s;
}

bool grid_untouched(const GridMapper& m) {
  cv::Mat out;
  m.grid().to_free_probability(out);
  double lo = 0.0, hi = 0.0;
  cv::minMaxLoc(out, &lo, &hi);
  return lo == 0.5 && hi == 0.5;
}

// pfs sim's front radar (RadarSimOptions): 17 deg, 4 deg, 0.5..150 m at the front bumper.
RadarGeometry front_radar() {
  return {{3.7, 0.0, 0.5, 0.0, 0.0, 0.0}, 17.0 * M_PI / 180.0, 4.0 * M_PI / 180.0, 0.5, 150.0};
}
RadarScan empty_scan_of(const RadarGeometry& g) {
  RadarScan s;
  s.stamp_ns = 500 * kMs;
  s.mounting = g.mounting;
  s.fov_azimuth_rad = g.fov_azimuth_rad;
  s.fov_elevation_rad = g.fov_elevation_rad;
  s.range_min_m = g.range_min_m;
  s.range_max_m = g.range_max_m;
  s.range_accuracy_m = 0.25;
  s.azimuth_accuracy_rad = 0.002;
  return s;
}
std::int64_t free_cells(const GridMapper& m) {
  cv::Mat out;
  m.grid().to_free_probability(out);
  return cv::countNonZero(out > 0.5f);
}

// Issue #18, defect 7: an empty scan claiming 360 deg and 1000 m from the front radar's
// mounting. Accepted, it clears every cell of the grid around the vehicle, 31 times what the
// front radar's own empty scan clears: the geometry a scan may claim must be its sensor's.
TEST(HostileRadarGeometryTest, AnEmptyAllAroundScanClearsTheGridUnlessItsSensorDisagrees) {
  const RadarGeometry front = front_radar();
  RadarScan attack = empty_scan_of(front);
  attack.fov_azimuth_rad = 2.0 * M_PI;
  attack.range_max_m = 1000.0;
  ASSERT_EQ(validate_radar_scan(attack, SampleLimits{}), SampleError::kNone);  // plausible alone

  GridMapper honest = standing_mapper(), hostile = standing_mapper();
  ASSERT_TRUE(honest.insert_radar(empty_scan_of(front)).ok());
  ASSERT_TRUE(hostile.insert_radar(attack).ok());
  const std::int64_t cells = honest.grid().width() * honest.grid().height();
  EXPECT_GT(free_cells(hostile), 30 * free_cells(honest));  // 249 980 cells against 7 882
  EXPECT_GT(free_cells(hostile), cells * 99 / 100);

  const GeometryTolerance tol;
  EXPECT_EQ(check_radar_geometry(attack, front, tol), SampleError::kGeometryMismatch);
  EXPECT_EQ(check_radar_geometry(empty_scan_of(front), front, tol), SampleError::kNone);
}

TEST(HostileRadarGeometryTest, AScanMayClaimLessThanItsSensorButNeverMoreNorElsewhere) {
  const RadarGeometry g = front_radar();
  const GeometryTolerance tol;  // 0.05 m, 0.01 rad, 0.5 m
  const auto check = [&](auto change) {
    RadarScan s = empty_scan_of(g);
    change(s);
    return check_radar_geometry(s, g, tol);
  };
  constexpr SampleError kOk = SampleError::kNone, kBad = SampleError::kGeometryMismatch;
  EXPECT_EQ(check([](RadarScan& s) { s.fov_azimuth_rad *= 0.5; s.range_max_m = 60.0; }), kOk);
  EXPECT_EQ(check([](RadarScan& s) { s.range_min_m = 2.0; }), kOk);
  EXPECT_EQ(check([](RadarScan& s) { s.mounting.x_m += 0.04; s.mounting.yaw_rad += 0.009; }), kOk);
  EXPECT_EQ(check([](RadarScan& s) { s.mounting.yaw_rad += 2.0 * M_PI; }), kOk);  // one turn
  EXPECT_EQ(check([](RadarScan& s) { s.range_max_m += 0.4; }), kOk);  // float rounding and more
  EXPECT_EQ(check([](RadarScan& s) { s.fov_azimuth_rad += 0.02; }), kBad);
  EXPECT_EQ(check([](RadarScan& s) { s.fov_elevation_rad += 0.02; }), kBad);
  EXPECT_EQ(check([](RadarScan& s) { s.range_max_m += 0.6; }), kBad);
  EXPECT_EQ(check([](RadarScan& s) { s.range_min_m = -0.1; }), kBad);
  EXPECT_EQ(check([](RadarScan& s) { s.mounting.x_m -= 0.06; }), kBad);
  EXPECT_EQ(check([](RadarScan& s) { s.mounting.y_m = 0.8; }), kBad);
  EXPECT_EQ(check([](RadarScan& s) { s.mounting.z_m = 2.0; }), kBad);
  EXPECT_EQ(check([](RadarScan& s) { s.mounting.yaw_rad = M_PI; }), kBad);  // facing back
  EXPECT_EQ(check([](RadarScan& s) { s.mounting.roll_rad = M_PI; }), kBad);  // upside down
  EXPECT_EQ(check([](RadarScan& s) { s.mounting.pitch_rad = 0.1; }), kBad);
  EXPECT_EQ(check([](RadarScan& s) { s.mounting.x_m = std::nan(""); }), kBad);
  EXPECT_EQ(check([](RadarScan& s) { s.range_max_m = std::nan(""); }), kBad);
  EXPECT_STREQ(to_string(SampleError::kGeometryMismatch), "geometry_mismatch");
  EXPECT_STREQ(to_string(SampleError::kUnknownSensor), "unknown_sensor");
  GeometryTolerance negative;
  negative.angle_rad = -1.0;
  EXPECT_THROW(negative.validate(), std::invalid_argument);
}

TEST(HostileRadarTest, AccuraciesAboveTheLimitsAreRejectedByName) {
  struct Case {
    const char* name;
    double range_accuracy_m, azimuth_accuracy_rad;
  };
  const Case cases[] = {
      {"range 1e30", 1e30, 0.01},         {"range 100 m", 100.0, 0.01},
      {"azimuth 3 rad", 0.25, 3.0},       {"azimuth 1e30", 0.25, 1e30},
      {"both 100 m / 3 rad", 100.0, 3.0},
  };
  GridMapper m = standing_mapper();
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const MapperUpdate u =
        m.insert_radar(wide_scan(1024, c.range_accuracy_m, c.azimuth_accuracy_rad));
    EXPECT_EQ(u.error, SampleError::kAccuracyOutOfLimits) << to_string(u.error);
    EXPECT_TRUE(grid_untouched(m));
  }
  EXPECT_EQ(m.rejected()[static_cast<std::size_t>(SampleError::kAccuracyOutOfLimits)],
            std::size(cases));
  EXPECT_STREQ(to_string(SampleError::kAccuracyOutOfLimits), "accuracy_out_of_limits");
}

// The cost of a scan is its detections' footprints. Whatever the mapper accepts must stay far
// from the whole grid per detection (what 100 m / 3 rad cost: 250 000 cells each, 1.2-2.3 s a
// scan). 10 000 cells is 4 % of the default 500 x 500 grid: the bounding box of the widest
// footprint the default limits allow (2 m, 2 degrees at the grid's corner, 62 m) is 85 x 85.
TEST(HostileRadarTest, EveryAcceptedScanVisitsABoundedNumberOfCellsPerDetection) {
  constexpr std::int64_t kMaxCellsPerDetection = 10'000;
  struct Case {
    double range_accuracy_m, azimuth_accuracy_rad;
  };
  const Case cases[] = {{0.25, 0.01},  {2.0, 0.035}, {100.0, 3.0},
                        {100.0, 0.01}, {0.25, 3.0},  {1e30, 1e30}};
  int accepted = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(testing::Message()
                 << c.range_accuracy_m << " m, " << c.azimuth_accuracy_rad << " rad");
    GridMapper m = standing_mapper();
    const RadarScan s = wide_scan(1024, c.range_accuracy_m, c.azimuth_accuracy_rad);
    const MapperUpdate u = m.insert_radar(s);
    if (!u.ok()) continue;
    ++accepted;
    EXPECT_LE(u.footprint_cells,
              kMaxCellsPerDetection * static_cast<std::int64_t>(s.detections.size()));
  }
  EXPECT_EQ(accepted, 2);  // the first two: a normal scan and one at the limits
}

// Core called directly, with no validation in front: huge but finite values must neither
// overflow a float-to-int conversion (UBSan in build-asan) nor cost more than the grid.
TEST(HostileRadarTest, TheModelCalledDirectlyWithHugeFiniteValuesStaysInsideTheGrid) {
  OccupancyGrid grid({});
  RadarInverseModel model({}, grid);
  const std::int64_t grid_cells = static_cast<std::int64_t>(grid.width()) * grid.height();
  struct Case {
    const char* name;
    void (*spoil)(RadarScan&);
  };
  const Case cases[] = {
      {"accuracies 1e30", [](RadarScan& s) { s.range_accuracy_m = s.azimuth_accuracy_rad = 1e30; }},
      {"accuracies 1e300",
       [](RadarScan& s) { s.range_accuracy_m = s.azimuth_accuracy_rad = 1e300; }},
      {"range accuracy 1e300 only", [](RadarScan& s) { s.range_accuracy_m = 1e300; }},
      {"azimuth accuracy 1e300 only", [](RadarScan& s) { s.azimuth_accuracy_rad = 1e300; }},
      {"ranges 1e30",
       [](RadarScan& s) {
         s.range_max_m = 1e300;
         for (RadarDetection& d : s.detections) d.range_m = 1e30;
       }},
      {"ranges 1e300",
       [](RadarScan& s) {
         s.range_max_m = 1e300;
         for (RadarDetection& d : s.detections) d.range_m = 1e300;
       }},
      {"azimuths 1e30",
       [](RadarScan& s) {
         for (RadarDetection& d : s.detections) d.azimuth_rad = 1e30;
       }},
      {"negative azimuths -1e30",
       [](RadarScan& s) {
         for (RadarDetection& d : s.detections) d.azimuth_rad = -1e30;
       }},
      {"fov 1e30", [](RadarScan& s) { s.fov_azimuth_rad = 1e30; }},
      {"fov -1", [](RadarScan& s) { s.fov_azimuth_rad = -1.0; }},
      {"mounting 1e30 away", [](RadarScan& s) { s.mounting.x_m = 1e30; }},
      {"mounting 1e300 away", [](RadarScan& s) { s.mounting.y_m = -1e300; }},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    RadarScan s = wide_scan(64, 0.25, 0.01);
    c.spoil(s);
    const RadarUpdateStats st = model.insert(s, {1.0, 2.0, 0.3}, {}, grid);
    EXPECT_GE(st.footprint_cells, 0);
    EXPECT_LE(st.footprint_cells, grid_cells * static_cast<std::int64_t>(s.detections.size()));
    EXPECT_LE(st.cells_changed, grid_cells);
  }
}

// --- ego-motion stamps (check_future_stamps: false, as docs recommend for replays) ---------

constexpr StampNs kS = 1'000'000'000;
constexpr StampNs k2037 = 2'114'380'800LL * kS;  // 2037-01-01T00:00:00Z

EgoMotion ego(StampNs t, double v, double w = 0.0) {
  EgoMotion e;
  e.stamp_ns = t;
  e.speed_mps = v;
  e.yaw_rate_radps = w;
  return e;
}

// A small forward radar whose scans any pose can place.
RadarScan front_scan(StampNs t) {
  RadarScan s = wide_scan(16, 0.25, 0.01);
  s.stamp_ns = t;
  return s;
}

// Inserts a scan stamped `t`; when it is inserted, how far the grid's centre is from the ego
// position at `t` goes into `worst_offset_m` (recentring keeps it within a cell diagonal).
bool insert_scan(GridMapper& m, StampNs t, double& worst_offset_m) {
  if (!m.insert_radar(front_scan(t)).ok()) return false;
  const OccupancyGrid& g = m.grid();
  const Vec2 centre = g.origin_in_world_m() + 0.5 * g.resolution_m() * Vec2(g.width(), g.height());
  const EgoPoseResult pose = m.ego_motion().pose_at(t);
  worst_offset_m = std::max(worst_offset_m, (centre - pose.pose_in_world.position()).norm());
  return true;
}

TEST(HostileEgoMotionTest, OneSampleStampedIn2037NeitherStopsTheMapNorMovesThePose) {
  GridMapper m({});
  EgoMotionBuffer truth({});  // the same stream without the outlier
  int scans = 0, inserted = 0;
  double worst_offset_m = 0.0;
  for (int i = 0; i <= 300; ++i) {
    const EgoMotion e = ego(i * 10 * kMs, 10.0, 0.2);
    EXPECT_EQ(m.add_ego_motion(e), SampleError::kNone) << i;
    ASSERT_EQ(truth.add(e), SampleError::kNone);
    if (i == 100) {
      EXPECT_EQ(m.add_ego_motion(ego(k2037, 10.0, 0.2)), SampleError::kStampJump);
    }
    if (i > 0 && i % 3 == 0) {
      ++scans;
      inserted += insert_scan(m, i * 10 * kMs - 5 * kMs, worst_offset_m) ? 1 : 0;
    }
  }
  EXPECT_EQ(inserted, scans);
  EXPECT_EQ(m.ego_motion().latest_stamp_ns(), 3 * kS);
  EXPECT_LT((m.ego_motion().latest_pose().position() - truth.latest_pose().position()).norm(),
            0.01);
  EXPECT_NEAR(m.ego_motion().latest_pose().yaw_rad, truth.latest_pose().yaw_rad, 1e-6);
  EXPECT_LT(worst_offset_m, 0.25);
  EXPECT_EQ(m.rejected()[static_cast<std::size_t>(SampleError::kStampJump)], 1u);
}

TEST(HostileEgoMotionTest, AGenuineJumpIsBelievedOnceConfirmedAndSoIsTheWayBack) {
  // A source that restarts with a new clock (stamps jump to 2037 and go on from there), then
  // back to the old clock: each restart is confirmed by restart_confirm_samples samples, and
  // the pose goes on from where it was (no motion invented across a restart).
  GridMapper m({});
  const std::size_t n = m.ego_motion().options().restart_confirm_samples;
  ASSERT_GE(n, 2u);
  for (int i = 0; i <= 100; ++i)
    ASSERT_EQ(m.add_ego_motion(ego(i * 10 * kMs, 10.0)), SampleError::kNone);
  const double x_before = m.ego_motion().latest_pose().x_m;  // 10 m
  double worst_offset_m = 0.0;
  auto run = [&](StampNs t0, SampleError first_reason) {
    for (std::size_t k = 0; k < 100; ++k) {
      const SampleError e = m.add_ego_motion(ego(t0 + static_cast<StampNs>(k) * 10 * kMs, 10.0));
      const SampleError want = k + 1 < n    ? first_reason
                               : k + 1 == n ? SampleError::kStampGap
                                            : SampleError::kNone;
      EXPECT_EQ(e, want) << "sample " << k << ": " << to_string(e);
    }
    // Scans on the new clock are placed, and the grid follows them.
    for (int k = 1; k <= 9; ++k) {
      EXPECT_TRUE(insert_scan(m, t0 + k * 100 * kMs + 5 * kMs, worst_offset_m)) << k;
    }
  };
  run(k2037, SampleError::kStampJump);
  // 0.99 s of motion after the restart, none across it.
  EXPECT_NEAR(m.ego_motion().latest_pose().x_m, x_before + 9.9, 1e-9);
  run(2 * kS, SampleError::kStampBackwards);
  EXPECT_NEAR(m.ego_motion().latest_pose().x_m, x_before + 2 * 9.9, 1e-9);
  EXPECT_LT(worst_offset_m, 0.25);
}

TEST(HostileEgoMotionTest, AReplayThatLoopsBackRecoversAndTheGridFollowsAgain) {
  // A 20 s recording replayed in a loop: ego-motion and scans go back 20 s at once. The
  // history restarts after restart_confirm_samples samples; the mapper's own stamp order
  // (recentring, decay) must follow it, or the grid stays where the first loop ended.
  GridMapper m({});
  const std::size_t n = m.ego_motion().options().restart_confirm_samples;
  int late_scans = 0, late_inserted = 0;
  double worst_offset_m = 0.0;
  for (int loop = 0; loop < 2; ++loop) {
    for (int i = 0; i <= 2000; ++i) {
      const StampNs t = i * 10 * kMs;
      const SampleError e = m.add_ego_motion(ego(t, 10.0));
      if (loop == 0 || i + 1 > static_cast<int>(n)) {
        EXPECT_EQ(e, SampleError::kNone) << loop << " " << i;
      }
      if (i % 10 == 5) {
        const bool ok = insert_scan(m, t - 5 * kMs, worst_offset_m);
        if (i > 100) {  // well after the restart was confirmed
          ++late_scans;
          late_inserted += ok ? 1 : 0;
        }
      }
    }
  }
  EXPECT_EQ(late_inserted, late_scans);
  // Two loops of 20 s at 10 m/s, no motion across the loop.
  EXPECT_NEAR(m.ego_motion().latest_pose().x_m, 400.0, 1e-6);
  EXPECT_LT(worst_offset_m, 0.25);
}

TEST(HostileEgoMotionTest, OneScanWithAnAbsurdStampDoesNotStopRecentring) {
  // The mapper's stamp order state (recentring only forward) is set only by scans the
  // ego-motion history can place, so a scan from 2037, or from before 1970, is rejected and
  // the next good scans are inserted and recentre the grid as the vehicle moves on.
  GridMapper m({});
  double worst_offset_m = 0.0;
  for (int i = 0; i <= 300; ++i) {
    ASSERT_EQ(m.add_ego_motion(ego(i * 10 * kMs, 10.0)), SampleError::kNone);
    if (i == 100) {
      EXPECT_EQ(m.insert_radar(front_scan(k2037)).error, SampleError::kStampAfterEgoMotion);
      EXPECT_EQ(m.insert_radar(front_scan(std::numeric_limits<StampNs>::max())).error,
                SampleError::kStampAfterEgoMotion);
      EXPECT_EQ(m.insert_radar(front_scan(std::numeric_limits<StampNs>::min())).error,
                SampleError::kStampBeforeHistory);
      DisparityImage img;
      img.stamp_ns = k2037;
      img.width = img.height = 4;
      img.data.assign(16, 0);
      img.fx_px = img.fy_px = 50.0;
      img.baseline_m = 0.3;
      EXPECT_EQ(m.insert_disparity(img).error, SampleError::kStampAfterEgoMotion);
    }
    if (i > 100 && i % 3 == 0) {
      EXPECT_TRUE(insert_scan(m, i * 10 * kMs, worst_offset_m)) << i;
    }
  }
  EXPECT_NEAR(m.ego_motion().latest_pose().x_m, 30.0, 1e-9);
  EXPECT_LT(worst_offset_m, 0.25);
}

}  // namespace
}  // namespace pfs
