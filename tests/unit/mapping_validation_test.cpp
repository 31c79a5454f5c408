// Bad samples are rejected with a reason the caller can count, and never reach the grid.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>

#include "pfs/mapping/grid_mapper.hpp"

namespace pfs {
namespace {

constexpr StampNs kMs = 1'000'000;

RadarScan good_scan() {
  RadarScan s;
  s.stamp_ns = 500 * kMs;
  s.mounting = {3.5, 0.0, 0.5, 0.0, 0.0, 0.0};
  s.fov_azimuth_rad = 17.0 * M_PI / 180.0;
  s.fov_elevation_rad = 0.1;
  s.range_min_m = 0.5;
  s.range_max_m = 200.0;
  s.range_accuracy_m = 0.25;
  s.azimuth_accuracy_rad = 0.01;
  for (int i = -5; i <= 5; ++i) s.detections.push_back({20.0, 0.02 * i, 0.0, 0.0, 5.0});
  return s;
}

DisparityImage good_image() {
  DisparityImage img;
  img.stamp_ns = 500 * kMs;
  img.width = 64;
  img.height = 48;
  img.data.assign(64 * 48, 0);
  for (std::uint32_t v = 30; v < 48; ++v) {
    for (std::uint32_t u = 0; u < 64; ++u) img.data[v * 64 + u] = 2000;
  }
  img.fx_px = img.fy_px = 50.0;
  img.cx_px = 31.5;
  img.cy_px = 23.5;
  img.baseline_m = 0.3;
  img.mounting = {1.5, 0.0, 1.4, 0.0, 0.0, 0.0};
  return img;
}

// A 270-degree scanner at 0.25 degrees (1081 beams), a wall 10 m around it, a few no-returns.
LaserScan good_laser() {
  LaserScan s;
  s.stamp_ns = 500 * kMs;
  s.mounting = {1.0, 0.0, 0.4, 0.0, 0.0, 0.0};
  s.angle_min_rad = -0.75 * M_PI;
  s.angle_increment_rad = 0.25 * M_PI / 180.0;
  s.time_increment_s = 1.0 / 40.0 / 1440.0;
  s.scan_time_s = 1.0 / 40.0;
  s.range_min_m = 0.05;
  s.range_max_m = 30.0;
  s.ranges_m.assign(1081, 10.0f);
  s.ranges_m[3] = std::numeric_limits<float>::quiet_NaN();
  s.ranges_m[4] = std::numeric_limits<float>::infinity();
  s.ranges_m[5] = -1.0f;  // a broken reading: discarded, not a rejection
  return s;
}

GridMapper mapper() {
  GridMapper m({});
  for (int i = 0; i <= 100; ++i) {
    EgoMotion e;
    e.stamp_ns = i * 10 * kMs;
    EXPECT_EQ(m.add_ego_motion(e), SampleError::kNone);
  }
  return m;
}

bool grid_untouched(const GridMapper& m) {
  cv::Mat out;
  m.grid().to_free_probability(out);
  double lo, hi;
  cv::minMaxLoc(out, &lo, &hi);
  return lo == 0.5 && hi == 0.5;
}

struct RadarCase {
  const char* name;
  std::function<void(RadarScan&)> spoil;
  SampleError expected;
};

TEST(ValidationTest, BadRadarScansAreRejectedWithTheirReasonAndNeverReachTheGrid) {
  const RadarCase cases[] = {
      {"nan range", [](RadarScan& s) { s.detections[3].range_m = std::nan(""); },
       SampleError::kNonFiniteValue},
      {"inf azimuth", [](RadarScan& s) { s.detections[0].azimuth_rad = INFINITY; },
       SampleError::kNonFiniteValue},
      {"nan range rate", [](RadarScan& s) { s.detections[1].range_rate_mps = std::nan(""); },
       SampleError::kNonFiniteValue},
      {"nan accuracy", [](RadarScan& s) { s.range_accuracy_m = std::nan(""); },
       SampleError::kNonFiniteValue},
      {"nan mounting", [](RadarScan& s) { s.mounting.yaw_rad = std::nan(""); },
       SampleError::kNonFiniteMounting},
      {"negative range", [](RadarScan& s) { s.detections[2].range_m = -1.0; },
       SampleError::kNegativeRange},
      {"beyond range_max", [](RadarScan& s) { s.detections[2].range_m = 250.0; },
       SampleError::kRangeOutOfLimits},
      {"before range_min", [](RadarScan& s) { s.detections[2].range_m = 0.1; },
       SampleError::kRangeOutOfLimits},
      {"azimuth outside fov", [](RadarScan& s) { s.detections[4].azimuth_rad = 0.3; },
       SampleError::kDetectionOutsideFov},
      {"elevation outside fov", [](RadarScan& s) { s.detections[4].elevation_rad = 0.2; },
       SampleError::kDetectionOutsideFov},
      {"zero fov", [](RadarScan& s) { s.fov_azimuth_rad = 0.0; },
       SampleError::kInvalidFieldOfView},
      {"fov above 2 pi", [](RadarScan& s) { s.fov_azimuth_rad = 7.0; },
       SampleError::kInvalidFieldOfView},
      {"range_max <= range_min", [](RadarScan& s) { s.range_max_m = 0.5; },
       SampleError::kInvalidRangeLimits},
      {"range_max above limit", [](RadarScan& s) { s.range_max_m = 1e5; },
       SampleError::kInvalidRangeLimits},
      {"negative accuracy", [](RadarScan& s) { s.azimuth_accuracy_rad = -0.1; },
       SampleError::kInvalidAccuracy},
      {"too many detections", [](RadarScan& s) { s.detections.resize(5000, s.detections[0]); },
       SampleError::kTooManyDetections},
      {"no ego pose yet: newer than ego-motion", [](RadarScan& s) { s.stamp_ns = 2000 * kMs; },
       SampleError::kStampAfterEgoMotion},
      {"older than history", [](RadarScan& s) { s.stamp_ns = -5 * kMs; },
       SampleError::kStampBeforeHistory},
  };
  GridMapper m = mapper();
  SampleErrorCounts expected{};
  for (const RadarCase& c : cases) {
    SCOPED_TRACE(c.name);
    RadarScan s = good_scan();
    c.spoil(s);
    const MapperUpdate u = m.insert_radar(s);
    EXPECT_EQ(u.error, c.expected) << to_string(u.error);
    ++expected[static_cast<std::size_t>(c.expected)];
    EXPECT_TRUE(grid_untouched(m));
  }
  EXPECT_EQ(m.rejected(), expected);
  // The good scan passes and changes the grid.
  EXPECT_TRUE(m.insert_radar(good_scan()).ok());
  EXPECT_FALSE(grid_untouched(m));
  EXPECT_EQ(m.rejected(), expected);
}

struct LaserCase {
  const char* name;
  std::function<void(LaserScan&)> spoil;
  SampleError expected;
};

TEST(ValidationTest, BadLaserScansAreRejectedWithTheirReasonAndNeverReachTheGrid) {
  const LaserCase cases[] = {
      {"nan mounting", [](LaserScan& s) { s.mounting.roll_rad = std::nan(""); },
       SampleError::kNonFiniteMounting},
      {"nan angle_min", [](LaserScan& s) { s.angle_min_rad = std::nan(""); },
       SampleError::kNonFiniteValue},
      {"inf increment", [](LaserScan& s) { s.angle_increment_rad = INFINITY; },
       SampleError::kNonFiniteValue},
      {"nan time_increment", [](LaserScan& s) { s.time_increment_s = std::nan(""); },
       SampleError::kNonFiniteValue},
      {"inf range_max", [](LaserScan& s) { s.range_max_m = INFINITY; },
       SampleError::kNonFiniteValue},
      {"no beams", [](LaserScan& s) { s.ranges_m.clear(); }, SampleError::kNoBeams},
      {"too many beams", [](LaserScan& s) { s.ranges_m.assign(4097, 5.0f); },
       SampleError::kTooManyBeams},
      {"zero increment", [](LaserScan& s) { s.angle_increment_rad = 0.0; },
       SampleError::kInvalidAngleIncrement},
      {"more than a turn", [](LaserScan& s) { s.angle_increment_rad = 0.5 * M_PI / 180.0; },
       SampleError::kInvalidFieldOfView},
      {"angle_min beyond a turn", [](LaserScan& s) { s.angle_min_rad = 7.0; },
       SampleError::kInvalidFieldOfView},
      {"negative range_min", [](LaserScan& s) { s.range_min_m = -0.1; },
       SampleError::kInvalidRangeLimits},
      {"range_max <= range_min", [](LaserScan& s) { s.range_max_m = 0.05; },
       SampleError::kInvalidRangeLimits},
      {"range_max above limit", [](LaserScan& s) { s.range_max_m = 250.0; },
       SampleError::kInvalidRangeLimits},
      {"newer than ego-motion", [](LaserScan& s) { s.stamp_ns = 2000 * kMs; },
       SampleError::kStampAfterEgoMotion},
  };
  GridMapper m = mapper();
  SampleErrorCounts expected{};
  for (const LaserCase& c : cases) {
    SCOPED_TRACE(c.name);
    LaserScan s = good_laser();
    c.spoil(s);
    const MapperUpdate u = m.insert_laser(s);
    EXPECT_EQ(u.error, c.expected) << to_string(u.error);
    ++expected[static_cast<std::size_t>(c.expected)];
    EXPECT_TRUE(grid_untouched(m));
  }
  EXPECT_EQ(m.rejected(), expected);
  const MapperUpdate u = m.insert_laser(good_laser());
  EXPECT_TRUE(u.ok()) << to_string(u.error);
  EXPECT_EQ(u.beams_no_return, 1);
  EXPECT_EQ(u.beams_discarded, 2);
  EXPECT_FALSE(grid_untouched(m));
  EXPECT_EQ(m.rejected(), expected);
}

TEST(ValidationTest, LaserScanLimitsAtTheirEdges) {
  const SampleLimits limits;
  LaserScan s = good_laser();
  s.ranges_m.assign(limits.max_laser_beams, 5.0f);
  s.angle_increment_rad = 2.0 * M_PI / 4096.0;
  EXPECT_EQ(validate_laser_scan(s, limits), SampleError::kNone);
  // A full turn with both ends included (rplidar_ros: increment = 2 pi / (n - 1)), in float.
  s.ranges_m.assign(360, 5.0f);
  s.angle_min_rad = static_cast<float>(-M_PI);
  s.angle_increment_rad = static_cast<float>(2.0 * M_PI / 359.0);
  EXPECT_EQ(validate_laser_scan(s, limits), SampleError::kNone);
  s.angle_increment_rad = -s.angle_increment_rad;  // clockwise
  EXPECT_EQ(validate_laser_scan(s, limits), SampleError::kNone);
  s.angle_increment_rad = 2.0 * M_PI / 358.0;  // a beam more than a turn
  EXPECT_EQ(validate_laser_scan(s, limits), SampleError::kInvalidFieldOfView);
  s = good_laser();
  s.ranges_m.assign(1, 5.0f);  // one beam: no span at all
  EXPECT_EQ(validate_laser_scan(s, limits), SampleError::kNone);
  s.range_max_m = limits.max_laser_range_m;
  EXPECT_EQ(validate_laser_scan(s, limits), SampleError::kNone);
}

struct ImageCase {
  const char* name;
  std::function<void(DisparityImage&)> spoil;
  SampleError expected;
};

TEST(ValidationTest, BadDisparityImagesAreRejectedWithTheirReasonAndNeverReachTheGrid) {
  const ImageCase cases[] = {
      {"buffer too small", [](DisparityImage& i) { i.data.pop_back(); },
       SampleError::kBufferSizeMismatch},
      {"buffer too large", [](DisparityImage& i) { i.data.push_back(0); },
       SampleError::kBufferSizeMismatch},
      {"width lies", [](DisparityImage& i) { i.width = 65; }, SampleError::kBufferSizeMismatch},
      {"zero width", [](DisparityImage& i) { i.width = 0; }, SampleError::kEmptyImage},
      {"huge", [](DisparityImage& i) { i.width = i.height = 100000; },
       SampleError::kImageTooLarge},
      {"zero baseline", [](DisparityImage& i) { i.baseline_m = 0.0; }, SampleError::kZeroBaseline},
      {"negative baseline", [](DisparityImage& i) { i.baseline_m = -0.3; },
       SampleError::kZeroBaseline},
      {"nan baseline", [](DisparityImage& i) { i.baseline_m = std::nan(""); },
       SampleError::kNonFiniteValue},
      {"inf fx", [](DisparityImage& i) { i.fx_px = INFINITY; }, SampleError::kNonFiniteValue},
      {"zero fy", [](DisparityImage& i) { i.fy_px = 0.0; }, SampleError::kInvalidIntrinsics},
      {"zero scale", [](DisparityImage& i) { i.disparity_scale = 0.0; },
       SampleError::kInvalidDisparityScale},
      {"nan mounting", [](DisparityImage& i) { i.mounting.pitch_rad = std::nan(""); },
       SampleError::kNonFiniteMounting},
      {"newer than ego-motion beyond the extrapolation horizon",
       [](DisparityImage& i) { i.stamp_ns = 1051 * kMs; },
       SampleError::kStampAfterEgoMotion},
  };
  GridMapper m = mapper();
  SampleErrorCounts expected{};
  for (const ImageCase& c : cases) {
    SCOPED_TRACE(c.name);
    DisparityImage img = good_image();
    c.spoil(img);
    EXPECT_EQ(m.insert_disparity(img).error, c.expected);
    ++expected[static_cast<std::size_t>(c.expected)];
    EXPECT_TRUE(grid_untouched(m));
  }
  EXPECT_EQ(m.rejected(), expected);
  EXPECT_TRUE(m.insert_disparity(good_image()).ok());
  EXPECT_FALSE(grid_untouched(m));
}

TEST(ValidationTest, MeasurementsBeforeAnyEgoMotionAreRejected) {
  GridMapper m({});
  EXPECT_EQ(m.insert_radar(good_scan()).error, SampleError::kNoEgoMotion);
  EXPECT_EQ(m.insert_disparity(good_image()).error, SampleError::kNoEgoMotion);
  EXPECT_EQ(m.insert_laser(good_laser()).error, SampleError::kNoEgoMotion);
  EXPECT_EQ(m.rejected()[static_cast<std::size_t>(SampleError::kNoEgoMotion)], 3u);
  EXPECT_TRUE(grid_untouched(m));
}

TEST(ValidationTest, BadEgoMotionIsCounted) {
  GridMapper m = mapper();
  EgoMotion e;
  e.stamp_ns = 500 * kMs;  // backwards
  EXPECT_EQ(m.add_ego_motion(e), SampleError::kStampBackwards);
  e.stamp_ns = 2000 * kMs;
  e.speed_mps = std::nan("");
  EXPECT_EQ(m.add_ego_motion(e), SampleError::kNonFiniteValue);
  e.speed_mps = 1.0;
  EXPECT_EQ(m.add_ego_motion(e, 1000 * kMs), SampleError::kStampInFuture);
  EXPECT_EQ(m.rejected()[static_cast<std::size_t>(SampleError::kStampBackwards)], 1u);
  EXPECT_EQ(m.rejected()[static_cast<std::size_t>(SampleError::kNonFiniteValue)], 1u);
  EXPECT_EQ(m.rejected()[static_cast<std::size_t>(SampleError::kStampInFuture)], 1u);
}

TEST(ValidationTest, ReasonNamesAreDistinct) {
  std::set<std::string> names;
  for (std::size_t i = 0; i < kSampleErrorCount; ++i) {
    names.insert(to_string(static_cast<SampleError>(i)));
  }
  EXPECT_EQ(names.size(), kSampleErrorCount);
  EXPECT_EQ(names.count("unknown"), 0u);
  EXPECT_STREQ(to_string(SampleError::kBufferSizeMismatch), "buffer_size_mismatch");
  EXPECT_STREQ(to_string(SampleError::kTooManyBeams), "too_many_beams");
}

TEST(ValidationTest, OptionsValidationNamesSectionAndField) {
  const auto what = [](const GridMapperOptions& o) -> std::string {
    try {
      o.validate();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(what({}), "");
  GridMapperOptions o;
  o.radar.hit_probability = 0.4;
  EXPECT_EQ(what(o).rfind("radar.hit_probability", 0), 0u) << what(o);
  o = {};
  o.stereo.obstacle_max_height_m = 0.1;
  EXPECT_EQ(what(o).rfind("stereo.obstacle_max_height_m", 0), 0u) << what(o);
  o = {};
  o.stereo.pixel_step = 0;
  EXPECT_EQ(what(o).rfind("stereo.pixel_step", 0), 0u) << what(o);
  o = {};
  o.grid.resolution_m = -1.0;
  EXPECT_EQ(what(o).rfind("grid.resolution_m", 0), 0u) << what(o);
  o = {};
  o.ego_motion.max_future_s = std::nan("");
  EXPECT_EQ(what(o).rfind("ego_motion.max_future_s", 0), 0u) << what(o);
  o = {};
  o.limits.max_detections = 0;
  EXPECT_EQ(what(o).rfind("limits.max_detections", 0), 0u) << what(o);
  o = {};
  o.radar.moving_range_rate_threshold_mps = -1.0;
  EXPECT_EQ(what(o).rfind("radar.moving_range_rate_threshold_mps", 0), 0u) << what(o);
  EXPECT_THROW(GridMapper{o}, std::invalid_argument);
  o = {};
  o.radar.detection_list_capacity = -1;
  EXPECT_EQ(what(o).rfind("radar.detection_list_capacity", 0), 0u) << what(o);
}

}  // namespace
}  // namespace pfs
