// No heap allocation per update once warmed up: global operator new is replaced in this test
// executable and counted around steady-state mapping cycles (ego-motion, radar, stereo, laser,
// scroll, both exports, decay).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "pfs/mapping/grid_mapper.hpp"
#include "support/alloc_counter.hpp"

namespace pfs {
namespace {

constexpr StampNs kMs = 1'000'000;

// Flat ground seen by a level camera at 1.4 m, with a wall 15 m ahead.
DisparityImage image(int w, int h) {
  DisparityImage img;
  img.width = static_cast<std::uint32_t>(w);
  img.height = static_cast<std::uint32_t>(h);
  img.fx_px = img.fy_px = 0.8 * w;
  img.cx_px = 0.5 * w;
  img.cy_px = 0.5 * h;
  img.baseline_m = 0.3;
  img.mounting = {1.5, 0.0, 1.4, 0.0, 0.0, 0.0};
  img.data.assign(static_cast<std::size_t>(w * h), 0);
  for (int v = 0; v < h; ++v) {
    const double b = (v - img.cy_px) / img.fy_px;  // downward slope of the ray
    const double depth_ground = b > 0 ? 1.4 / b : 1e9;
    const double depth = std::min(depth_ground, 15.0);
    if (depth > 60.0) continue;
    const auto raw = static_cast<std::uint16_t>(img.fx_px * img.baseline_m / depth / img.disparity_scale);
    for (int u = 0; u < w; ++u) img.data[static_cast<std::size_t>(v * w + u)] = raw;
  }
  return img;
}

RadarScan scan(int n) {
  RadarScan s;
  s.mounting = {3.5, 0.0, 0.5, 0.0, 0.0, 0.0};
  s.fov_azimuth_rad = 17.0 * M_PI / 180.0;
  s.range_min_m = 0.5;
  s.range_max_m = 200.0;
  s.range_accuracy_m = 0.25;
  s.azimuth_accuracy_rad = 0.005;
  for (int i = 0; i < n; ++i) {
    RadarDetection d;
    d.azimuth_rad = (static_cast<double>(i) / (n - 1) - 0.5) * s.fov_azimuth_rad;
    d.range_m = 10.0 + 25.0 * std::fmod(i * 0.618, 1.0);
    d.range_rate_mps = -10.0 * std::cos(d.azimuth_rad);  // static (ego at 10 m/s)
    s.detections.push_back(d);
  }
  return s;
}

// A 270-degree, 1081-beam scanner in a round room of 12 m with every fifth beam a no-return.
LaserScan laser() {
  LaserScan s;
  s.mounting = {1.0, 0.0, 0.4, 0.0, 0.0, 0.0};
  s.angle_min_rad = -0.75 * M_PI;
  s.angle_increment_rad = 0.25 * M_PI / 180.0;
  s.range_min_m = 0.05;
  s.range_max_m = 30.0;
  s.ranges_m.assign(1081, 12.0f);
  for (std::size_t i = 0; i < s.ranges_m.size(); i += 5) s.ranges_m[i] = 30.0f;
  return s;
}

void steady_state_cycles_allocate_nothing(bool ground_plane) {
  GridMapperOptions o;
  o.grid.decay_time_constant_s = 5.0;  // exercise the decay path too
  o.ground_plane.enabled = ground_plane;
  GridMapper m(o);
  RadarScan radar = scan(200);
  DisparityImage stereo = image(640, 480);
  LaserScan lidar = laser();
  cv::Mat free_probability;
  std::vector<std::int8_t> occupancy(static_cast<std::size_t>(m.grid().width() * m.grid().height()));
  StampNs t = 0;
  EgoMotion e;
  e.speed_mps = 10.0;
  e.yaw_rate_radps = 0.1;
  const auto cycle = [&]() {
    for (int k = 0; k < 7; ++k) {  // ~15 Hz map cycle with 100 Hz ego-motion
      t += 10 * kMs;
      e.stamp_ns = t;
      ASSERT_EQ(m.add_ego_motion(e), SampleError::kNone);
    }
    radar.stamp_ns = t - 15 * kMs;
    stereo.stamp_ns = t - 5 * kMs;
    lidar.stamp_ns = t;
    ASSERT_TRUE(m.insert_radar(radar).ok());
    ASSERT_TRUE(m.insert_disparity(stereo).ok());
    const MapperUpdate u = m.insert_laser(lidar);
    ASSERT_TRUE(u.ok());
    ASSERT_GT(u.cells_changed, 0);
    const GridView v = m.grid().to_free_probability(free_probability);
    ASSERT_EQ(v.width, 500);
    m.grid().to_occupancy_int8(occupancy);
  };
  for (int i = 0; i < 5; ++i) cycle();  // warm-up
  const long long before = pfs_test::allocation_count();
  for (int i = 0; i < 50; ++i) cycle();
  const long long after = pfs_test::allocation_count();
  EXPECT_EQ(after - before, 0) << "allocations in 50 steady-state cycles";
  // The cycles did map something and did scroll (50 cycles at 10 m/s ~ 23 m).
  EXPECT_GT(m.grid().center_in_world_m().norm(), 20.0);
  double lo, hi;
  cv::minMaxLoc(free_probability, &lo, &hi);
  EXPECT_LT(lo, 0.4);
  EXPECT_GT(hi, 0.6);
  if (ground_plane) {
    EXPECT_EQ(m.ground_plane().accepted(), 55u);  // every image measured
  }
}

TEST(MappingAllocationTest, SteadyStateCyclesAllocateNothing) {
  steady_state_cycles_allocate_nothing(false);
}

// The ground plane's buffers are sized for limits.max_image_pixels at construction.
TEST(MappingAllocationTest, SteadyStateCyclesWithTheGroundPlaneAllocateNothing) {
  steady_state_cycles_allocate_nothing(true);
}

TEST(MappingAllocationTest, CounterWorks) {
  const long long before = pfs_test::allocation_count();
  auto* v = new std::vector<int>(100);
  delete v;
  EXPECT_GE(pfs_test::allocation_count() - before, 2);
}

}  // namespace
}  // namespace pfs
