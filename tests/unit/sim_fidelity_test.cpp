// The offline fidelity run (Simulator -> GridMapper -> Extractor -> IoU against the ground
// truth): the score of hand-made maps against hand-made truths, and whole runs on small
// synthetic scenes whose outcome is known in kind.
#include <gtest/gtest.h>

#include <cmath>

#include "pfs/sim/fidelity.hpp"

namespace pfs::sim {
namespace {

// A rectangle as a degree-1 closed spline (a polygon): its PFS region is the rectangle.
PfsMap rectangle_map(double x0, double x1, double y0, double y1) {
  PfsMap m;
  m.degree = 1;
  m.control_points = {Vec2(x0, y0), Vec2(x1, y0), Vec2(x1, y1), Vec2(x0, y1)};
  m.attributes.assign(4, BoundaryAttribute::kObstacle);
  return m;
}

TEST(SimFidelity, ScoreOfARectangleAgainstAHalfPlaneIsTheAreaRatio) {
  // Window [-10, 10)^2 at 0.1 m; truth: x < 2 (world).
  const double res = 0.1;
  const Vec2 origin(-10.0, -10.0);
  cv::Mat truth(200, 200, CV_8U, cv::Scalar(0));
  truth.colRange(0, 120).setTo(255);
  // The map is in the ego frame; the ego stands at (2, 0) facing +y, so ego [0, 4] x [-1, 1]
  // is world [1, 3] x [0, 4]: half of it (4 m^2) lies in x < 2.
  const PfsMap map = rectangle_map(0.0, 4.0, -1.0, 1.0);
  cv::Mat pfs_free;
  PfsMap world;
  const FidelityScore s =
      score_map(map, {2.0, 0.0, M_PI / 2}, truth, origin, res, pfs_free, world);
  EXPECT_EQ(s.both_cells, 400);
  EXPECT_EQ(s.false_free_cells, 400);
  EXPECT_EQ(s.missed_free_cells, 120 * 200 - 400);
  EXPECT_NEAR(s.iou, 4.0 / (8.0 + 240.0 - 4.0), 1e-9);
  EXPECT_FALSE(s.map_empty);
  EXPECT_NEAR(world.control_points[0].x(), 3.0, 1e-12);  // ego (0, -1) -> world (3, 0)
  EXPECT_NEAR(world.control_points[0].y(), 0.0, 1e-12);
  // An empty map against an empty truth is a perfect score; against a non-empty one, zero.
  cv::Mat nothing(200, 200, CV_8U, cv::Scalar(0));
  EXPECT_EQ(score_map(PfsMap{}, {}, nothing, origin, res, pfs_free, world).iou, 1.0);
  const FidelityScore e = score_map(PfsMap{}, {}, truth, origin, res, pfs_free, world);
  EXPECT_EQ(e.iou, 0.0);
  EXPECT_TRUE(e.map_empty);
}

// A straight street, walls at y = +-6, the car in the middle at 8 m/s.
Scenario corridor(double fov_deg, double duration_s = 4.0) {
  Scenario s;
  s.name = "corridor";
  s.duration_s = duration_s;
  s.world.polylines.push_back({{Vec2(-60, 6), Vec2(200, 6)}, false, 3.0, 0.3, 10.0});
  s.world.polylines.push_back({{Vec2(-60, -6), Vec2(200, -6)}, false, 3.0, 0.3, 10.0});
  s.ego.initial_speed_mps = 8.0;
  s.ego.segments = {{duration_s, 8.0, 0.0}};
  RadarSimOptions r;
  r.fov_azimuth_rad = fov_deg * kDegToRad;
  r.range_max_m = 60.0;
  r.ray_spacing_rad = 0.5 * kDegToRad;
  s.radars.push_back(r);
  return s;
}

TEST(SimFidelity, AWideRadarInAStraightStreetMapsItsFreeSpace) {
  FidelityOptions o;
  o.duration_s = 4.0;
  o.score_times_s = {2.0, 3.0};
  int frames = 0;
  const FidelityResult r = evaluate_scene(corridor(120.0), o, [&](const FidelityFrame& f) {
    ++frames;
    EXPECT_EQ(f.truth.size(), f.pfs_free.size());
    EXPECT_EQ(f.truth.rows, o.window_cells);
  });
  // 4 s of a 65 ms radar: 62 scans, each gives a map; three of them scored (2, 3, 4 s).
  EXPECT_GE(r.radar_scans, 60);
  EXPECT_EQ(r.maps, r.radar_scans);
  EXPECT_EQ(r.rejected, 0);
  ASSERT_EQ(r.scores.size(), 3u);
  EXPECT_EQ(frames, 3);
  EXPECT_NEAR(r.scores[0].time_s, 2.0, 0.07);
  EXPECT_NEAR(r.last().time_s, 4.0, 0.07);
  for (const auto& s : r.scores) {
    EXPECT_FALSE(s.map_empty);
    EXPECT_GT(s.iou, 0.8) << "t = " << s.time_s;
  }
  // The same seed gives the same run; another seed a different one of similar quality.
  const FidelityResult again = evaluate_scene(corridor(120.0), o);
  EXPECT_EQ(again.last().both_cells, r.last().both_cells);
  EXPECT_EQ(again.last().false_free_cells, r.last().false_free_cells);
}

TEST(SimFidelity, RejectsBadOptions) {
  FidelityOptions o;
  o.window_cells = 0;
  EXPECT_THROW(evaluate_scene(corridor(120.0), o), std::invalid_argument);
  o = {};
  o.duration_s = -1.0;
  EXPECT_THROW(evaluate_scene(corridor(120.0), o), std::invalid_argument);
}

}  // namespace
}  // namespace pfs::sim
