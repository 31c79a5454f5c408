// Occupancy grid: log-odds batches, scrolling over the circular buffer, exports.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "pfs/mapping/occupancy_grid.hpp"

namespace pfs {
namespace {

OccupancyGridOptions small_options() {
  OccupancyGridOptions o;
  o.size_x_m = 10.0;
  o.size_y_m = 8.0;
  o.resolution_m = 0.5;  // 20 x 16 cells
  return o;
}

void mark(OccupancyGrid& g, const Vec2& p, LogOdds delta) {
  const std::int32_t i = g.storage_index(p.x(), p.y());
  ASSERT_GE(i, 0);
  g.stage(i, delta);
  g.commit();
}

TEST(OccupancyGridTest, DefaultsAre500x500CentredOnTheOrigin) {
  OccupancyGrid g({});
  EXPECT_EQ(g.width(), 500);
  EXPECT_EQ(g.height(), 500);
  EXPECT_NEAR(g.origin_in_world_m().x(), -40.0, 1e-9);
  EXPECT_NEAR(g.origin_in_world_m().y(), -40.0, 1e-9);
  EXPECT_EQ(g.log_odds(0, 0), 0);
  EXPECT_DOUBLE_EQ(g.occupancy_probability(250, 250), 0.5);
}

TEST(OccupancyGridTest, LogOddsRoundTrip) {
  for (double p : {0.12, 0.4, 0.5, 0.7, 0.97}) {
    EXPECT_NEAR(probability_from_log_odds(log_odds_from_probability(p)), p, 1e-3);
  }
  EXPECT_EQ(log_odds_from_probability(0.5), 0);
}

TEST(OccupancyGridTest, BatchCombinesOccupiedOverFreeAndClamps) {
  OccupancyGrid g(small_options());
  const LogOdds hit = log_odds_from_probability(0.7), miss = log_odds_from_probability(0.4);
  const std::int32_t i = g.storage_index(0.1, 0.1);
  ASSERT_GE(i, 0);
  // Free, then occupied, then weaker occupied, then free again: occupied (strongest) wins once.
  g.stage(i, miss);
  g.stage(i, hit);
  g.stage(i, static_cast<LogOdds>(hit / 2));
  g.stage(i, miss);
  EXPECT_EQ(g.commit(), 1);
  EXPECT_EQ(g.log_odds_at({0.1, 0.1}), hit);
  // Two free stages in one batch count once (the strongest).
  const std::int32_t j = g.storage_index(1.1, 0.1);
  g.stage(j, miss);
  g.stage(j, static_cast<LogOdds>(miss / 2));
  g.commit();
  EXPECT_EQ(g.log_odds_at({1.1, 0.1}), miss);
  // Many batches saturate at the clamp.
  for (int k = 0; k < 100; ++k) {
    g.stage(i, hit);
    g.commit();
  }
  EXPECT_EQ(g.log_odds_at({0.1, 0.1}), log_odds_from_probability(0.97));
  for (int k = 0; k < 200; ++k) {
    g.stage(i, miss);
    g.commit();
  }
  EXPECT_EQ(g.log_odds_at({0.1, 0.1}), log_odds_from_probability(0.12));
}

TEST(OccupancyGridTest, StaticWorldStaysFixedInTheWorldWhileTheGridScrolls) {
  OccupancyGrid g(small_options());
  const LogOdds hit = log_odds_from_probability(0.7);
  const Vec2 landmark(2.25, 1.75);
  mark(g, landmark, hit);
  // Drive around: positive and negative shifts on both axes, the landmark always inside.
  Vec2 pos(0.0, 0.0);
  int steps_inside = 0;
  for (int k = 0; k < 400; ++k) {
    const double t = k * 0.05;
    pos = Vec2(2.0 * std::sin(t), 1.5 * std::sin(0.7 * t));
    g.recenter(pos);
    EXPECT_NEAR(g.center_in_world_m().x(), pos.x(), g.resolution_m());
    EXPECT_NEAR(g.center_in_world_m().y(), pos.y(), g.resolution_m());
    ASSERT_EQ(g.log_odds_at(landmark), hit) << "step " << k;
    // Its neighbours stayed unknown.
    EXPECT_EQ(g.log_odds_at(landmark + Vec2(0.5, 0.0)), 0);
    EXPECT_EQ(g.log_odds_at(landmark + Vec2(0.0, -0.5)), 0);
    ++steps_inside;
  }
  EXPECT_EQ(steps_inside, 400);
  // The origin stays on the world cell lattice.
  const Vec2 o = g.origin_in_world_m();
  EXPECT_NEAR(std::remainder(o.x(), 0.5), 0.0, 1e-9);
  EXPECT_NEAR(std::remainder(o.y(), 0.5), 0.0, 1e-9);
}

TEST(OccupancyGridTest, CellsThatScrollInAreUnknown) {
  OccupancyGrid g(small_options());
  const LogOdds hit = log_odds_from_probability(0.7);
  // Fill the whole grid.
  for (int r = 0; r < g.height(); ++r) {
    for (int c = 0; c < g.width(); ++c) g.stage(g.storage_index_of_cell(c, r), hit);
  }
  g.commit();
  g.scroll_cells(3, -2);
  for (int r = 0; r < g.height(); ++r) {
    for (int c = 0; c < g.width(); ++c) {
      const bool entered = c >= g.width() - 3 || r < 2;
      EXPECT_EQ(g.log_odds(c, r), entered ? 0 : hit) << c << "," << r;
    }
  }
  // Moving far away and back: everything scrolled out and came back unknown.
  g.recenter({100.0, 0.0});
  g.recenter({0.0, 0.0});
  for (int r = 0; r < g.height(); ++r) {
    for (int c = 0; c < g.width(); ++c) ASSERT_EQ(g.log_odds(c, r), 0);
  }
}

TEST(OccupancyGridTest, RecenterRejectsNonFinitePositions) {
  OccupancyGrid g(small_options());
  EXPECT_THROW(g.recenter({std::nan(""), 0.0}), std::invalid_argument);
  EXPECT_THROW(g.recenter({0.0, 1e300}), std::invalid_argument);
  EXPECT_NO_THROW(g.recenter({1e9, -1e9}));
}

TEST(OccupancyGridTest, FreeProbabilityExportUnrollsTheRingBuffer) {
  OccupancyGrid g(small_options());
  g.scroll_cells(7, 5);  // storage offsets no longer zero
  g.scroll_cells(-2, 9);
  // A distinct value in each cell.
  for (int r = 0; r < g.height(); ++r) {
    for (int c = 0; c < g.width(); ++c) {
      g.stage(g.storage_index_of_cell(c, r), static_cast<LogOdds>((c * 7 + r * 13) % 400 - 200));
    }
  }
  g.commit();
  cv::Mat out;
  const GridView view = g.to_free_probability(out);
  ASSERT_EQ(view.width, g.width());
  ASSERT_EQ(view.height, g.height());
  EXPECT_EQ(view.origin_m, g.origin_in_world_m());
  EXPECT_DOUBLE_EQ(view.resolution_m, 0.5);
  for (int r = 0; r < g.height(); ++r) {
    for (int c = 0; c < g.width(); ++c) {
      EXPECT_NEAR(view.at(c, r), 1.0 - g.occupancy_probability(c, r), 1e-6);
      // The view's cell centre is the grid's cell centre in the world.
      EXPECT_NEAR((view.cell_center(c, r) - g.cell_center_in_world(c, r)).norm(), 0.0, 1e-9);
    }
  }
  // The buffer is reused on the next call.
  const void* data = out.data;
  g.to_free_probability(out);
  EXPECT_EQ(out.data, data);

  std::vector<std::int8_t> occ(static_cast<std::size_t>(g.width() * g.height()));
  g.to_occupancy_int8(occ);
  for (int r = 0; r < g.height(); ++r) {
    for (int c = 0; c < g.width(); ++c) {
      const std::int8_t v = occ[static_cast<std::size_t>(r * g.width() + c)];
      if (g.log_odds(c, r) == 0) {
        EXPECT_EQ(v, -1);
      } else {
        EXPECT_NEAR(v, 100.0 * g.occupancy_probability(c, r), 0.5 + 1e-9);
      }
    }
  }
  std::vector<std::int8_t> wrong(10);
  EXPECT_THROW(g.to_occupancy_int8(wrong), std::invalid_argument);
}

TEST(OccupancyGridTest, SegmentTraversalVisitsEachCrossedCellOnce) {
  OccupancyGrid g(small_options());
  const LogOdds miss = log_odds_from_probability(0.4);
  // Diagonal from (-4.9, -3.9) to (4.9, 3.9): a 4-connected chain, no gaps.
  g.stage_segment({-4.9, -3.9}, {4.9, 3.9}, miss);
  const int changed = g.commit();
  int c0, r0, c1, r1;
  ASSERT_TRUE(g.world_to_cell({-4.9, -3.9}, c0, r0));
  ASSERT_TRUE(g.world_to_cell({4.9, 3.9}, c1, r1));
  EXPECT_EQ(changed, std::abs(c1 - c0) + std::abs(r1 - r0) + 1);
  // Every marked cell is within half a diagonal of the line y = 0.8 x.
  for (int r = 0; r < g.height(); ++r) {
    for (int c = 0; c < g.width(); ++c) {
      if (g.log_odds(c, r) == 0) continue;
      const Vec2 p = g.cell_center_in_world(c, r);
      const double dist = std::abs(0.8 * p.x() - p.y()) / std::sqrt(1.0 + 0.64);
      EXPECT_LE(dist, 0.5 * std::sqrt(2.0) * 0.5 + 1e-9);
    }
  }
  // Clipped: a segment from far outside crossing the grid marks a full row of cells.
  OccupancyGrid h(small_options());
  h.stage_segment({-100.0, 0.25}, {100.0, 0.25}, miss);
  EXPECT_EQ(h.commit(), h.width());
  // Entirely outside: nothing.
  h.stage_segment({-100.0, 50.0}, {100.0, 50.0}, miss);
  EXPECT_EQ(h.commit(), 0);
}

TEST(OccupancyGridTest, DecayMovesEvidenceTowardUnknownAndReachesIt) {
  OccupancyGrid g(small_options());
  mark(g, {0.1, 0.1}, 800);  // inside the clamps (+890, -509)
  mark(g, {1.1, 0.1}, -400);
  g.decay(0.5);
  EXPECT_EQ(g.log_odds_at({0.1, 0.1}), 400);
  EXPECT_EQ(g.log_odds_at({1.1, 0.1}), -200);
  for (int k = 0; k < 20; ++k) g.decay(0.7);
  EXPECT_EQ(g.log_odds_at({0.1, 0.1}), 0);
  EXPECT_EQ(g.log_odds_at({1.1, 0.1}), 0);
  EXPECT_THROW(g.decay(1.5), std::invalid_argument);
}

TEST(OccupancyGridOptionsTest, ValidateNamesTheField) {
  const auto field_of = [](const OccupancyGridOptions& o) -> std::string {
    try {
      o.validate();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  OccupancyGridOptions o;
  o.resolution_m = 0.0;
  EXPECT_NE(field_of(o).find("resolution_m"), std::string::npos);
  o = {};
  o.max_occupancy_probability = 0.4;
  EXPECT_NE(field_of(o).find("max_occupancy_probability"), std::string::npos);
  o = {};
  o.size_x_m = 1e6;
  EXPECT_NE(field_of(o).find("size_x_m"), std::string::npos);
  o = {};
  o.decay_time_constant_s = -1.0;
  EXPECT_NE(field_of(o).find("decay_time_constant_s"), std::string::npos);
  EXPECT_EQ(field_of(OccupancyGridOptions{}), "");
}

}  // namespace
}  // namespace pfs
