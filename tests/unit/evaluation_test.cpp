// The independent evaluator of issue #19 (pfs/evaluation.hpp) on small hand-drawn grids.
#include <gtest/gtest.h>

#include <vector>

#include <opencv2/imgproc.hpp>

#include "pfs/evaluation.hpp"

namespace pfs::eval {
namespace {

struct Grid {
  int w, h;
  double res;
  std::vector<float> v;
  Grid(int w_, int h_, double res_, float fill)
      : w(w_), h(h_), res(res_), v(static_cast<std::size_t>(w_ * h_), fill) {}
  void rect(int c0, int r0, int c1, int r1, float value) {  // cells [c0, c1) x [r0, r1)
    for (int r = r0; r < r1; ++r)
      for (int c = c0; c < c1; ++c) v[static_cast<std::size_t>(r * w + c)] = value;
  }
  GridView view() const {
    GridView g;
    g.free_probability = v.data();
    g.width = w, g.height = h, g.stride = w, g.resolution_m = res;
    return g;
  }
};

TEST(Evaluation, DiscKernelIsTrueDisc) {
  // 1.1 m at 0.16 m: 6.875 cells. Row dy holds the cells with dx^2 <= r^2 - dy^2.
  const cv::Mat k = disc_kernel(6.875);
  ASSERT_EQ(k.rows, 13);
  const int expected_half_width[] = {6, 6, 6, 6, 5, 4, 3};  // dy = 0..6 (sqrt(47.27 - dy^2))
  for (int dy = 0; dy <= 6; ++dy) {
    int n = 0;
    for (int c = 0; c < 13; ++c) n += k.at<std::uint8_t>(6 + dy, c);
    EXPECT_EQ(n, 2 * expected_half_width[dy] + 1) << "dy " << dy;
  }
  // OpenCV's ellipse of the same box is not this disc (it fills its corners differently).
  const cv::Mat e = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(13, 13));
  EXPECT_GT(cv::countNonZero(e != k), 0);
}

// Two free rooms joined by a passage: 5 cells wide (0.80 m) is closed by a 0.5 m disc (3.125
// cells: the disc reaches 3 cells up and down), 7 cells wide (1.12 m) is not.
TEST(Evaluation, PassageNarrowerThanTheVehicleSeparatesTheRooms) {
  for (const int width : {5, 7}) {
    Grid g(60, 30, 0.16, 0.5f);
    g.rect(2, 2, 25, 28, 1.0f);
    g.rect(35, 2, 58, 28, 1.0f);
    g.rect(25, 15 - width / 2, 35, 15 - width / 2 + width, 1.0f);
    RelevantFreeSpaceOptions o;
    o.vehicle_radius_m = 0.5;
    cv::Mat rel;
    relevant_free_space(g.view(), Pose2{10 * 0.16, 15 * 0.16, 0.0}, o, rel);
    EXPECT_GT(rel.at<std::uint8_t>(15, 10), 0);
    EXPECT_EQ(rel.at<std::uint8_t>(15, 50) > 0, width == 7) << "passage " << width;
  }
}

// The component ahead when the vehicle's own cell is not in the eroded free space.
TEST(Evaluation, ComponentAheadWhenTheVehicleCellIsNotFree) {
  Grid g(60, 30, 0.16, 0.5f);
  g.rect(30, 5, 55, 25, 1.0f);
  RelevantFreeSpaceOptions o;
  o.vehicle_radius_m = 0.3;
  cv::Mat rel;
  relevant_free_space(g.view(), Pose2{10 * 0.16, 15 * 0.16, 0.0}, o, rel);
  EXPECT_GT(rel.at<std::uint8_t>(15, 40), 0);
  relevant_free_space(g.view(), Pose2{10 * 0.16, 15 * 0.16, M_PI}, o, rel);  // facing away
  EXPECT_EQ(cv::countNonZero(rel), 0);
}

// A square map over a free room with an unknown strip and an occupied block inside it.
TEST(Evaluation, ScoreCountsUnknownAndOccupiedInsideTheRegion) {
  Grid g(40, 40, 0.1, 0.5f);
  g.rect(5, 5, 35, 35, 1.0f);    // 900 free cells
  g.rect(10, 20, 30, 23, 0.5f);  // 60 unknown cells, 3 rows (the 3 x 3 median keeps them)
  g.rect(20, 8, 22, 10, 0.0f);   // 4 occupied cells (the median removes them from "free")
  PfsMap m;
  m.degree = 1;  // a polygon through the control points
  m.control_points = {{0.5, 0.5}, {3.5, 0.5}, {3.5, 3.5}, {0.5, 3.5}};
  m.attributes.assign(4, BoundaryAttribute::kObstacle);
  RelevantFreeSpaceOptions o;
  o.vehicle_radius_m = 0.1;
  cv::Mat rel;
  relevant_free_space(g.view(), Pose2{1.0, 1.0, 0.0}, o, rel);
  const RegionScore s = score_region(m, g.view(), rel, o);
  EXPECT_EQ(s.region_cells, 900);
  EXPECT_EQ(s.occupied_cells, 4);
  // The median turns the strip's end cells with five free neighbours free: at most 4 per end.
  EXPECT_GE(s.unknown_cells, 60 - 8);
  EXPECT_LE(s.unknown_cells, 60);
  EXPECT_LT(s.iou, 1.0);
  EXPECT_GT(s.iou, 0.8);
}

}  // namespace
}  // namespace pfs::eval
