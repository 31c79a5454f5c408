// Attacks of a hostile publisher on the mapping front end, each reproduced as it was reported:
// samples that pass every other check but cost seconds, overflow a cast, or poison a stamp
// history. Every test here failed before its fix.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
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
  const Case cases[] = {{0.25, 0.01}, {2.0, 0.035},
                        {100.0, 3.0}, {100.0, 0.01},
                        {0.25, 3.0},  {1e30, 1e30}};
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

}  // namespace
}  // namespace pfs
