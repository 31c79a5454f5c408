// Mapping hot paths on one core: radar scan, laser scan, disparity images, scroll, exports, ego
// queries.
// Budgets (issue 4): radar 200 detections <= 0.3 ms; 640x480 <= 2 ms; 1242x375 <= 3 ms;
// scroll <= 0.1 ms; the GridView export well under 0.3 ms.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "pfs/mapping/grid_mapper.hpp"

namespace pfs {
namespace {

constexpr double kDeg = M_PI / 180.0;

RadarScan radar_scan(int n, double fov_rad, double range_max_m) {
  RadarScan s;
  s.mounting = {3.5, 0.0, 0.5, 0.0, 0.0, 0.0};
  s.fov_azimuth_rad = fov_rad;
  s.range_min_m = 0.5;
  s.range_max_m = range_max_m;
  s.range_accuracy_m = 0.25;
  s.azimuth_accuracy_rad = 0.5 * kDeg;
  for (int i = 0; i < n; ++i) {
    RadarDetection d;
    d.azimuth_rad = (static_cast<double>(i) / (n - 1) - 0.5) * fov_rad;
    // Seeded spread of ranges over the part of the range inside the 80 m grid.
    d.range_m = 5.0 + (std::min(range_max_m, 38.0) - 5.0) * std::fmod(i * 0.6180339887, 1.0);
    d.range_rate_mps = -10.0 * std::cos(d.azimuth_rad);
    s.detections.push_back(d);
  }
  return s;
}

// A planar laser scan over `fov_rad` with seeded returns spread over [2 m, 0.95 range_max]
// (every 7th beam a no-return at range_max).
LaserScan laser_scan(int n, double fov_rad, double range_max_m) {
  LaserScan s;
  s.mounting = {1.0, 0.0, 0.5, 0.0, 0.0, 0.0};
  s.angle_min_rad = -0.5 * fov_rad;
  s.angle_increment_rad = fov_rad / (n - 1);
  s.range_min_m = 0.1;
  s.range_max_m = range_max_m;
  for (int i = 0; i < n; ++i) {
    const double r = 2.0 + (0.95 * range_max_m - 2.0) * std::fmod(i * 0.6180339887, 1.0);
    s.ranges_m.push_back(i % 7 == 0 ? static_cast<float>(range_max_m) : static_cast<float>(r));
  }
  return s;
}

// Flat ground and a few boxes, rendered per pixel (rows below the horizon hit the ground or a
// box; rows above it are invalid, like the sky).
DisparityImage scene(int w, int h, double fx, double baseline, double cam_height) {
  DisparityImage img;
  img.width = static_cast<std::uint32_t>(w);
  img.height = static_cast<std::uint32_t>(h);
  img.fx_px = img.fy_px = fx;
  img.cx_px = 0.5 * w;
  img.cy_px = 0.5 * h;
  img.baseline_m = baseline;
  img.mounting = {1.5, 0.0, cam_height, 0.0, 0.0, 0.0};
  img.data.assign(static_cast<std::size_t>(w) * h, 0);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const double a = -(u - img.cx_px) / fx, b = -(v - img.cy_px) / fx;
      double depth = b < 0 ? cam_height / -b : 1e9;
      // Three boxes 1.5 m high at 8, 15 and 25 m, each 3 m wide.
      for (double x : {8.0, 15.0, 25.0}) {
        const double y = (x == 15.0 ? -3.0 : 2.0);
        const double lat = a * x;
        if (std::abs(lat - y) < 1.5 && cam_height + b * x < 1.5 && cam_height + b * x > 0.0) {
          depth = std::min(depth, x);
        }
      }
      if (depth > 50.0) continue;
      img.data[static_cast<std::size_t>(v) * w + u] =
          static_cast<std::uint16_t>(fx * baseline / depth / img.disparity_scale);
    }
  }
  return img;
}

void BM_RadarScan(benchmark::State& state) {
  OccupancyGrid grid({});
  const double fov = static_cast<double>(state.range(1)) * kDeg;
  RadarInverseModel model({}, grid);
  const RadarScan s = radar_scan(static_cast<int>(state.range(0)), fov, fov > 0.5 ? 40.0 : 200.0);
  const Pose2 pose{0.3, -0.2, 0.4};
  const EgoRates rates{10.0, 0.0};
  int cells = 0;
  for (auto _ : state) {
    const RadarUpdateStats st = model.insert(s, pose, rates, grid);
    cells = st.cells_changed;
    benchmark::DoNotOptimize(cells);
  }
  state.counters["beams"] = model.insert(s, pose, rates, grid).beams;
}
BENCHMARK(BM_RadarScan)->Args({200, 17})->Args({200, 150})->Unit(benchmark::kMicrosecond);

// Default grid (80 m at 0.16 m) and laser options (max_range_m 60: rays end at the grid's edge).
// Args: beams, FOV [deg], range_max [m].
void BM_LaserScan(benchmark::State& state) {
  OccupancyGrid grid({});
  const LaserInverseModel model({});
  const LaserScan s = laser_scan(static_cast<int>(state.range(0)),
                                 static_cast<double>(state.range(1)) * kDeg,
                                 static_cast<double>(state.range(2)));
  const Pose2 pose{0.3, -0.2, 0.4};
  LaserUpdateStats st;
  for (auto _ : state) {
    st = model.insert(s, pose, grid);
    benchmark::DoNotOptimize(st);
  }
  state.counters["hits"] = st.beams_hit;
  state.counters["far"] = st.beams_far;
}
BENCHMARK(BM_LaserScan)
    ->Args({360, 180, 80})     // fr079's scanner (SICK LMS at 0.5 deg), 80 m
    ->Args({360, 360, 80})     // 1 deg over a full turn
    ->Args({1080, 270, 30})    // Hokuyo UTM-30LX class: 0.25 deg over 270 deg
    ->Args({1080, 270, 80})
    ->Unit(benchmark::kMicrosecond);

// The most expensive radar scan the mapper accepts (issue: hostile publisher): a 360 degree
// list of `detections` spread up to the grid's corners, at the given accuracies. Args: number
// of detections, range accuracy [cm], azimuth accuracy [millirad]. Before the accuracy limits
// 100 m / 3 rad passed validation (each footprint the whole grid); now the worst is
// SampleLimits' 2 m / 2 degrees (35 mrad). Called on the model, which does not check limits.
void BM_RadarWorstAcceptedScan(benchmark::State& state) {
  OccupancyGrid grid({});
  RadarInverseModel model({}, grid);
  const int n = static_cast<int>(state.range(0));
  RadarScan s = radar_scan(n, 2.0 * M_PI, 200.0);
  s.range_accuracy_m = static_cast<double>(state.range(1)) * 0.01;
  s.azimuth_accuracy_rad = static_cast<double>(state.range(2)) * 0.001;
  for (int i = 0; i < n; ++i) {
    s.detections[static_cast<std::size_t>(i)].range_m =
        5.0 + 55.0 * std::fmod(i * 0.6180339887, 1.0);
    s.detections[static_cast<std::size_t>(i)].range_rate_mps = 0.0;
  }
  const Pose2 pose{0.3, -0.2, 0.4};
  RadarUpdateStats st;
  for (auto _ : state) {
    st = model.insert(s, pose, {}, grid);
    benchmark::DoNotOptimize(st);
  }
  state.counters["footprint_cells"] = static_cast<double>(st.footprint_cells);
}
BENCHMARK(BM_RadarWorstAcceptedScan)
    ->Args({1024, 25, 9})        // an ordinary radar: 0.25 m, 0.5 degrees
    ->Args({1024, 200, 35})      // the limits (2 m, 2 degrees): the worst accepted now
    ->Args({4096, 200, 35})      // the same at core's max_detections (DDS carries 1024)
    ->Args({1024, 10000, 3000})  // 100 m, 3 rad: accepted before the limits
    ->Unit(benchmark::kMillisecond);

void BM_Stereo(benchmark::State& state) {
  OccupancyGrid grid({});
  StereoInverseModel model({}, grid);
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  // 640x480: a generic 0.3 m rig; 1242x375: KITTI (fx 721 px, baseline 0.54 m, 1.65 m high).
  const DisparityImage img = w == 1242 ? scene(w, h, 721.0, 0.54, 1.65) : scene(w, h, 500.0, 0.3, 1.4);
  const Pose2 pose{0.3, -0.2, 0.4};
  StereoUpdateStats st;
  for (auto _ : state) {
    st = model.insert(img, pose, grid);
    benchmark::DoNotOptimize(st);
  }
  state.counters["valid_px"] = st.points_valid;
  state.counters["obstacle_px"] = st.points_obstacle;
}
BENCHMARK(BM_Stereo)->Args({640, 480})->Args({1242, 375})->Unit(benchmark::kMicrosecond);

// The ground plane's cost per image (issue #24): what measuring the road adds to a stereo
// insertion, on the same KITTI-geometry scene as BM_Stereo/1242/375.
void BM_GroundPlaneFit(benchmark::State& state) {
  const DisparityImage img = scene(1242, 375, 721.0, 0.54, 1.65);
  GroundPlaneOptions o;
  o.enabled = true;
  GroundPlaneEstimator est(o, img.data.size());
  MountingPose m;
  for (auto _ : state) {
    m = est.update(img);
    benchmark::DoNotOptimize(m);
  }
  state.counters["road_px"] = est.current() ? est.current()->inliers : 0;
}
BENCHMARK(BM_GroundPlaneFit)->Unit(benchmark::kMicrosecond);

void BM_Scroll(benchmark::State& state) {
  // 30 m/s at 15 Hz: 2 m = 12.5 cells per map cycle; the heading turns slowly.
  OccupancyGrid grid({});
  double x = 0.0, y = 0.0, heading = 0.0;
  for (auto _ : state) {
    heading += 0.01;
    x += 2.0 * std::cos(heading);
    y += 2.0 * std::sin(heading);
    benchmark::DoNotOptimize(grid.recenter({x, y}));
  }
}
BENCHMARK(BM_Scroll)->Unit(benchmark::kMicrosecond);

void BM_ExportFreeProbability(benchmark::State& state) {
  OccupancyGrid grid({});
  grid.scroll_cells(123, 77);  // not aligned with the storage
  cv::Mat out;
  for (auto _ : state) {
    const GridView v = grid.to_free_probability(out);
    benchmark::DoNotOptimize(v.free_probability);
  }
}
BENCHMARK(BM_ExportFreeProbability)->Unit(benchmark::kMicrosecond);

void BM_ExportOccupancyInt8(benchmark::State& state) {
  OccupancyGrid grid({});
  grid.scroll_cells(123, 77);
  std::vector<std::int8_t> out(static_cast<std::size_t>(grid.width() * grid.height()));
  for (auto _ : state) {
    grid.to_occupancy_int8(out);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_ExportOccupancyInt8)->Unit(benchmark::kMicrosecond);

void BM_Decay(benchmark::State& state) {
  OccupancyGrid grid({});
  for (auto _ : state) {
    grid.decay(0.99);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_Decay)->Unit(benchmark::kMicrosecond);

// 10.24 s of 100 Hz ego-motion on a constant turn: a full default history.
void fill_history(EgoMotionBuffer& buf) {
  for (int i = 0; i < 1024; ++i) {
    EgoMotion e;
    e.stamp_ns = i * 10'000'000LL;
    e.speed_mps = 10.0;
    e.yaw_rate_radps = 0.1;
    buf.add(e);
  }
}

void BM_EgoPoseAt(benchmark::State& state) {
  EgoMotionBuffer buf({});
  fill_history(buf);
  StampNs t = 3'000'000'000LL;
  for (auto _ : state) {
    t = 3'000'000'000LL + (t * 7919) % 5'000'000'000LL;
    benchmark::DoNotOptimize(buf.pose_at(t));
  }
}
BENCHMARK(BM_EgoPoseAt);

// The daemon's common case since measurements no longer wait for ego-motion: a stamp a few ms
// past the newest sample, answered by CTRV extrapolation (no search).
void BM_EgoPoseExtrapolated(benchmark::State& state) {
  EgoMotionBuffer buf({});
  fill_history(buf);
  const StampNs latest = buf.latest_stamp_ns();
  StampNs ahead = 0;
  for (auto _ : state) {
    ahead = (ahead + 1'234'567) % 10'000'000;
    const EgoPoseResult r = buf.pose_at(latest + ahead);
    benchmark::DoNotOptimize(r);
  }
  state.counters["extrapolated"] = buf.pose_at(latest + 5'000'000).extrapolated_s > 0.0;
}
BENCHMARK(BM_EgoPoseExtrapolated);

}  // namespace
}  // namespace pfs
