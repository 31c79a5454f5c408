// Laser inverse sensor model: a few beams into a 9 x 9 grid of 1 m cells compared cell by cell
// with a hand-drawn answer, the no-return rules, mounting, one update per cell per scan, a
// square room that converges, and the mapper's insert_laser with the ego pose at the stamp.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "pfs/mapping/grid_mapper.hpp"
#include "pfs/mapping/laser_model.hpp"

namespace pfs {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr StampNs kMs = 1'000'000;

// 9 x 9 cells of 1 m; after recenter((0.5, 0.5)) cell (c, r) covers [c - 4, c - 3) x [r - 4,
// r - 3), so the ego at (0.5, 0.5) sits in the centre of cell (4, 4).
OccupancyGrid small_grid() {
  OccupancyGridOptions o;
  o.size_x_m = 9.0;
  o.size_y_m = 9.0;
  o.resolution_m = 1.0;
  OccupancyGrid g(o);
  g.recenter({0.5, 0.5});
  return g;
}

LaserScan scan(double angle_min, double increment, std::vector<float> ranges) {
  LaserScan s;
  s.angle_min_rad = angle_min;
  s.angle_increment_rad = increment;
  s.range_min_m = 0.0;
  s.range_max_m = 10.0;
  s.ranges_m = std::move(ranges);
  return s;
}

// The grid as rows of characters, top row (largest y) first: '.' unknown, 'f' free, 'X'
// occupied.
std::vector<std::string> draw(const OccupancyGrid& g) {
  std::vector<std::string> rows;
  for (int r = g.height() - 1; r >= 0; --r) {
    std::string line;
    for (int c = 0; c < g.width(); ++c) {
      const LogOdds v = g.log_odds(c, r);
      line += v == 0 ? '.' : v > 0 ? 'X' : 'f';
    }
    rows.push_back(line);
  }
  return rows;
}

bool all_unknown(const OccupancyGrid& g) {
  for (int r = 0; r < g.height(); ++r) {
    for (int c = 0; c < g.width(); ++c) {
      if (g.log_odds(c, r) != 0) return false;
    }
  }
  return true;
}

TEST(LaserModelTest, FourBeamsGiveTheHandDrawnCells) {
  OccupancyGrid g = small_grid();
  const LaserInverseModel model({});
  // Beams at 0, 90, 180 and 270 degrees: a return at 3 m, one at 2 m, NaN, and one at
  // range_max (no return).
  const LaserScan s = scan(0.0, M_PI / 2, {3.0f, 2.0f, kNaN, 10.0f});
  const LaserUpdateStats st = model.insert(s, {0.5, 0.5, 0.0}, g);
  // clang-format off
  const std::vector<std::string> expected = {
      ".........",  // y in [4, 5)
      ".........",
      "....X....",  // the 2 m return at (0.5, 2.5)
      "....f....",
      "....fffX.",  // the sensor's cell, then the 3 m return at (3.5, 0.5)
      ".........",  // nothing from the 270 degree beam at range_max
      ".........",
      ".........",
      ".........",  // y in [-4, -3)
  };
  // clang-format on
  EXPECT_EQ(draw(g), expected);
  const LogOdds miss = log_odds_from_probability(0.4), hit = log_odds_from_probability(0.7);
  // The sensor's cell is crossed by two beams and changed once.
  EXPECT_EQ(g.log_odds(4, 4), miss);
  EXPECT_EQ(g.log_odds(6, 4), miss);
  EXPECT_EQ(g.log_odds(7, 4), hit);  // free evidence of its own beam ends in it: occupied wins
  EXPECT_EQ(g.log_odds(4, 6), hit);
  EXPECT_EQ(st.beams_hit, 2);
  EXPECT_EQ(st.beams_no_return, 1);
  EXPECT_EQ(st.beams_discarded, 1);
  EXPECT_EQ(st.beams_far, 0);
  EXPECT_EQ(st.cells_changed, 6);
}

TEST(LaserModelTest, BeamsWithoutAReturnChangeNothing) {
  OccupancyGrid g = small_grid();
  const LaserInverseModel model({});
  LaserScan s = scan(-1.0, 0.25, {kNaN, kInf, -kInf, 10.0f, 12.0f, -1.0f, 0.1f});
  s.range_min_m = 0.2;  // 0.1 m is below it: no measurement
  const LaserUpdateStats st = model.insert(s, {0.5, 0.5, 0.3}, g);
  EXPECT_TRUE(all_unknown(g));
  EXPECT_EQ(st.cells_changed, 0);
  EXPECT_EQ(st.beams_hit, 0);
  EXPECT_EQ(st.beams_no_return, 3);  // +inf, at range_max, beyond range_max
  EXPECT_EQ(st.beams_discarded, 4);  // NaN, -inf, negative, below range_min
}

TEST(LaserModelTest, ABeamJustBelowRangeMaxIsAReturn) {
  OccupancyGrid g = small_grid();
  const LaserInverseModel model({});
  LaserScan s = scan(0.0, 0.1, {3.0f});
  s.range_max_m = 3.0;  // exactly at range_max: no return
  EXPECT_EQ(model.insert(s, {0.5, 0.5, 0.0}, g).beams_no_return, 1);
  EXPECT_TRUE(all_unknown(g));
  s.range_max_m = 3.01;
  EXPECT_EQ(model.insert(s, {0.5, 0.5, 0.0}, g).beams_hit, 1);
  EXPECT_GT(g.log_odds(7, 4), 0);
}

TEST(LaserModelTest, FreeBeyondRangeMakesNoReturnBeamsFreeToRangeMax) {
  OccupancyGrid g = small_grid();
  LaserModelOptions o;
  o.free_beyond_range = true;
  const LaserInverseModel model(o);
  LaserScan s = scan(M_PI / 2, 0.1, {kInf, kNaN});
  s.range_max_m = 2.3;
  const LaserUpdateStats st = model.insert(s, {0.5, 0.5, 0.0}, g);
  // +inf is free up to range_max (y = 2.8), and not occupied; NaN still says nothing.
  // clang-format off
  const std::vector<std::string> expected = {
      ".........",
      ".........",
      "....f....",  // y in [2, 3)
      "....f....",
      "....f....",  // the sensor's cell
      ".........",
      ".........",
      ".........",
      ".........",
  };
  // clang-format on
  EXPECT_EQ(draw(g), expected);
  EXPECT_EQ(st.beams_no_return, 1);
  EXPECT_EQ(st.beams_discarded, 1);
}

TEST(LaserModelTest, AReturnBeyondMaxRangeIsFreeToMaxRangeAndNotOccupied) {
  OccupancyGrid g = small_grid();
  LaserModelOptions o;
  o.max_range_m = 2.2;
  const LaserInverseModel model(o);
  const LaserUpdateStats st = model.insert(scan(0.0, 0.1, {3.0f}), {0.5, 0.5, 0.0}, g);
  EXPECT_EQ(draw(g)[4], "....fff..");  // free to x = 2.7, nothing at the return (3.5, 0.5)
  EXPECT_EQ(st.beams_far, 1);
  EXPECT_EQ(st.beams_hit, 0);
}

TEST(LaserModelTest, FreeStretchStopsTheMarginBeforeTheReturn) {
  // A 0.6 m margin ends the 3 m beam's free stretch at x = 0.5 + 2.4 = 2.9: cell [2, 3) is
  // crossed; with 1.6 m it ends at 1.9 and [2, 3) stays unknown.
  for (const auto& [margin, row] :
       std::vector<std::pair<double, std::string>>{{0.6, "....fffX."}, {1.6, "....ff.X."}}) {
    OccupancyGrid g = small_grid();
    LaserModelOptions o;
    o.free_margin_m = margin;
    LaserInverseModel(o).insert(scan(0.0, 0.1, {3.0f}), {0.5, 0.5, 0.0}, g);
    EXPECT_EQ(draw(g)[4], row) << margin;
  }
}

TEST(LaserModelTest, MountingOffsetAndYawAreRespected) {
  OccupancyGrid g = small_grid();
  const LaserInverseModel model({});
  LaserScan s = scan(0.0, 0.1, {2.0f});
  // The vehicle at (0.5, -1.5) heads +y; the laser is 2 m ahead of it, looking to its right.
  // Sensor at (0.5, 0.5), beam along world +x: the return at (2.5, 0.5).
  s.mounting = {2.0, 0.0, 0.5, 0.0, 0.0, -M_PI / 2};
  model.insert(s, {0.5, -1.5, M_PI / 2}, g);
  EXPECT_EQ(draw(g)[4], "....ffX..");
  EXPECT_EQ(draw(g)[6], ".........");  // the vehicle's own cell was not touched
}

TEST(LaserModelTest, UpsideDownMountingMirrorsTheBearings) {
  OccupancyGrid g = small_grid();
  const LaserInverseModel model({});
  LaserScan s = scan(M_PI / 2, 0.1, {3.0f});  // +90 degrees in the sensor frame
  s.mounting.roll_rad = M_PI;                 // upside down: +90 degrees is the vehicle's right
  model.insert(s, {0.5, 0.5, 0.0}, g);
  const std::vector<std::string> d = draw(g);
  EXPECT_EQ(d[7], "....X....");  // return at (0.5, -2.5)
  EXPECT_EQ(d[1], ".........");  // nothing at (0.5, 3.5)
}

TEST(LaserModelTest, ACellCrossedByManyBeamsIsUpdatedOncePerScan) {
  OccupancyGrid g = small_grid();
  const LaserInverseModel model({});
  // 200 beams in a 10 degree fan, all returning at 3.5 m: every one crosses the sensor's cell,
  // and several end in the same cell.
  const LaserScan s = scan(-5.0 * M_PI / 180.0, 0.05 * M_PI / 180.0, std::vector<float>(200, 3.5f));
  model.insert(s, {0.5, 0.5, 0.0}, g);
  EXPECT_EQ(g.log_odds(4, 4), log_odds_from_probability(0.4));
  EXPECT_EQ(g.log_odds(7, 4), log_odds_from_probability(0.7));
  model.insert(s, {0.5, 0.5, 0.0}, g);  // a second scan does add up
  EXPECT_EQ(g.log_odds(4, 4), 2 * log_odds_from_probability(0.4));
}

// Ranges of a square room (walls at x, y = +-half) seen from `sensor` with beams over a turn.
std::vector<float> room_ranges(const Pose2& sensor, double half, int n) {
  std::vector<float> out;
  for (int i = 0; i < n; ++i) {
    const double a = sensor.yaw_rad - M_PI + 2.0 * M_PI * i / n;
    const double dx = std::cos(a), dy = std::sin(a);
    double t = std::numeric_limits<double>::infinity();
    if (dx > 0) t = std::min(t, (half - sensor.x_m) / dx);
    if (dx < 0) t = std::min(t, (-half - sensor.x_m) / dx);
    if (dy > 0) t = std::min(t, (half - sensor.y_m) / dy);
    if (dy < 0) t = std::min(t, (-half - sensor.y_m) / dy);
    out.push_back(static_cast<float>(t));
  }
  return out;
}

TEST(LaserModelTest, RepeatedScansOfASquareRoomConverge) {
  OccupancyGridOptions go;
  go.size_x_m = 14.0;
  go.size_y_m = 14.0;
  go.resolution_m = 0.1;
  OccupancyGrid g(go);
  g.recenter({0.0, 0.0});
  const LaserInverseModel model({});
  constexpr double kHalf = 4.95;  // walls through cell centres
  for (int k = 0; k < 60; ++k) {
    const Pose2 pose{1.5 * std::cos(0.3 * k), 1.5 * std::sin(0.3 * k), 0.7 * k};
    LaserScan s = scan(-M_PI, 2.0 * M_PI / 720, room_ranges(pose, kHalf, 720));
    s.range_max_m = 30.0;
    model.insert(s, pose, g);
  }
  int wall = 0, wall_occupied = 0, inside = 0, inside_free = 0, outside_known = 0;
  const double p_max = go.max_occupancy_probability, p_min = go.min_occupancy_probability;
  for (int r = 0; r < g.height(); ++r) {
    for (int c = 0; c < g.width(); ++c) {
      const Vec2 p = g.cell_center_in_world(c, r);
      const double ax = std::abs(p.x()), ay = std::abs(p.y());
      const double occ = g.occupancy_probability(c, r);
      if ((std::abs(ax - kHalf) < 0.01 && ay < 4.5) || (std::abs(ay - kHalf) < 0.01 && ax < 4.5)) {
        ++wall;
        if (occ > p_max - 0.01) ++wall_occupied;  // at the clamp
      } else if (ax < 4.7 && ay < 4.7) {
        ++inside;
        if (occ < p_min + 0.01) ++inside_free;
      } else if (ax > 5.1 || ay > 5.1) {
        if (g.log_odds(c, r) != 0) ++outside_known;
      }
    }
  }
  EXPECT_EQ(wall, 4 * 90);
  EXPECT_EQ(wall_occupied, wall);
  EXPECT_EQ(inside, 94 * 94);
  EXPECT_EQ(inside_free, inside);
  EXPECT_EQ(outside_known, 0);  // nothing behind the walls
}

// --- the mapper -------------------------------------------------------------------------------

GridMapper mapper_moving(double speed_mps) {
  GridMapperOptions o;
  o.grid.size_x_m = o.grid.size_y_m = 20.0;
  o.grid.resolution_m = 0.1;
  GridMapper m(o);
  for (int i = 0; i <= 100; ++i) {
    EgoMotion e;
    e.stamp_ns = i * 10 * kMs;
    e.speed_mps = speed_mps;
    EXPECT_EQ(m.add_ego_motion(e), SampleError::kNone);
  }
  return m;
}

TEST(LaserMapperTest, InsertLaserUsesTheEgoPoseAtTheScanStamp) {
  GridMapper m = mapper_moving(2.0);  // 2 m/s along +x from the origin
  LaserScan s = scan(0.0, 0.1, {5.0f});
  s.mounting.x_m = 0.55;
  s.mounting.y_m = 0.05;   // the beam runs along the centres of a row of cells
  s.stamp_ns = 500 * kMs;  // ego at x = 1.0: sensor at 1.55, return at 6.55
  const MapperUpdate u = m.insert_laser(s);
  ASSERT_TRUE(u.ok()) << to_string(u.error);
  EXPECT_GT(m.grid().log_odds_at({6.55, 0.05}), 0);
  EXPECT_LT(m.grid().log_odds_at({4.0, 0.05}), 0);
  EXPECT_EQ(m.grid().log_odds_at({1.45, 0.05}), 0);  // behind the sensor
  EXPECT_GT(u.cells_changed, 40);
}

TEST(LaserMapperTest, RejectedScansAreCountedAndChangeNothing) {
  GridMapper m = mapper_moving(0.0);
  LaserScan s = scan(0.0, 0.1, {5.0f, 5.0f});
  s.stamp_ns = 500 * kMs;
  s.angle_increment_rad = 0.0;
  EXPECT_EQ(m.insert_laser(s).error, SampleError::kInvalidAngleIncrement);
  s.angle_increment_rad = 0.1;
  s.stamp_ns = 2000 * kMs;  // beyond the ego-motion
  EXPECT_EQ(m.insert_laser(s).error, SampleError::kStampAfterEgoMotion);
  EXPECT_EQ(m.rejected()[static_cast<std::size_t>(SampleError::kInvalidAngleIncrement)], 1u);
  EXPECT_EQ(m.rejected()[static_cast<std::size_t>(SampleError::kStampAfterEgoMotion)], 1u);
  EXPECT_TRUE(all_unknown(m.grid()));
  s.stamp_ns = 500 * kMs;
  const MapperUpdate u = m.insert_laser(s);
  EXPECT_TRUE(u.ok());
  EXPECT_FALSE(all_unknown(m.grid()));
}

TEST(LaserMapperTest, NoReturnCountsComeBackInTheUpdate) {
  GridMapper m = mapper_moving(0.0);
  LaserScan s = scan(0.0, 0.1, {5.0f, kInf, kNaN, 10.0f, -kInf});
  s.stamp_ns = 500 * kMs;
  const MapperUpdate u = m.insert_laser(s);
  ASSERT_TRUE(u.ok());
  EXPECT_EQ(u.beams_no_return, 2);
  EXPECT_EQ(u.beams_discarded, 2);
}

TEST(LaserModelTest, OptionsNameTheirField) {
  const auto what = [](const LaserModelOptions& o) -> std::string {
    try {
      LaserInverseModel m(o);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(what({}), "");
  LaserModelOptions o;
  o.hit_probability = 0.5;
  EXPECT_EQ(what(o).rfind("hit_probability", 0), 0u);
  o = {};
  o.miss_probability = 0.6;
  EXPECT_EQ(what(o).rfind("miss_probability", 0), 0u);
  o = {};
  o.free_margin_m = -0.1;
  EXPECT_EQ(what(o).rfind("free_margin_m", 0), 0u);
  o = {};
  o.max_range_m = 0.0;
  EXPECT_EQ(what(o).rfind("max_range_m", 0), 0u);
  GridMapperOptions g;
  g.laser.max_range_m = std::nan("");
  EXPECT_THROW(g.validate(), std::invalid_argument);
  try {
    g.validate();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("laser.max_range_m", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace pfs
