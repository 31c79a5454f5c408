// Fidelity metrics on hand-made maps with known answers (degree 1: the curve is the polygon).
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "pfs/metrics.hpp"

namespace pfs {
namespace {

GridView geometry(const std::vector<float>& p, int w, int h) {
  GridView g;
  g.free_probability = p.data();
  g.width = w;
  g.height = h;
  g.stride = w;
  g.resolution_m = 0.5;
  g.origin_m = Vec2(-5, -5);
  return g;
}

PfsMap square(double x0, double y0, double x1, double y1) {
  PfsMap m;
  m.degree = 1;
  m.control_points = {Vec2(x0, y0), Vec2(x1, y0), Vec2(x1, y1), Vec2(x0, y1)};
  m.attributes.assign(4, BoundaryAttribute::kObstacle);
  return m;
}

TEST(Metrics, RasterisesPolygonInteriorByCellCentre) {
  std::vector<float> p(20 * 20, 1.0f);
  const GridView g = geometry(p, 20, 20);
  cv::Mat out;
  rasterize_pfs_free(square(-2, -2, 2, 3), g, out);
  EXPECT_EQ(cv::countNonZero(out), 8 * 10);  // 4 m x 5 m at 0.5 m
  EXPECT_NE(out.at<std::uint8_t>(6, 6), 0);  // cell centre (-1.75, -1.75)
  EXPECT_EQ(out.at<std::uint8_t>(5, 6), 0);  // centre y = -2.25: outside
  rasterize_pfs_free(PfsMap{}, g, out);
  EXPECT_EQ(cv::countNonZero(out), 0);
}

TEST(Metrics, PrimitivesAreRemovedFromTheRegion) {
  std::vector<float> p(20 * 20, 1.0f);
  const GridView g = geometry(p, 20, 20);
  PfsMap m = square(-5, -5, 5, 5);
  m.primitives.push_back(Primitive::rectangle(Vec2(0, 0), 2.0, 1.0, 0.0));  // 4 x 2 cells
  cv::Mat out;
  rasterize_pfs_free(m, g, out);
  EXPECT_EQ(cv::countNonZero(out), 400 - 8);
  EXPECT_EQ(out.at<std::uint8_t>(10, 10), 0);
}

TEST(Metrics, IouOccupancyAndBoundaryDistance) {
  std::vector<float> p(20 * 20, 1.0f);
  GridView g = geometry(p, 20, 20);
  // relevant: the 4 m x 4 m square [-2, 2]^2 = cells 6..13
  cv::Mat rel(20, 20, CV_8U, cv::Scalar(0));
  rel(cv::Rect(6, 6, 8, 8)).setTo(255);
  const FidelityMetrics same = evaluate_fidelity(square(-2, -2, 2, 2), g, rel);
  EXPECT_DOUBLE_EQ(same.iou, 1.0);
  EXPECT_NEAR(same.boundary_mean_m, 0.0, 0.04);  // sampling: within res / 8
  EXPECT_EQ(same.occupied_cells, 0);
  // one cell wider on the right: 8 x 9 cells; IoU = 64 / 72; boundary 0.5 m off on one side
  p[static_cast<std::size_t>(10 * 20 + 14)] = 0.0f;  // an occupied cell inside the wider map
  const FidelityMetrics wide = evaluate_fidelity(square(-2, -2, 2.5, 2), g, rel);
  EXPECT_NEAR(wide.iou, 64.0 / 72.0, 1e-12);
  EXPECT_EQ(wide.occupied_cells, 1);
  EXPECT_NEAR(wide.occupied_fraction, 1.0 / 72.0, 1e-12);
  EXPECT_NEAR(wide.boundary_p95_m, 0.5, 0.13);
  EXPECT_GT(wide.boundary_mean_m, 0.05);
  cv::Mat wrong(10, 10, CV_8U, cv::Scalar(0));
  EXPECT_THROW(evaluate_fidelity(square(-2, -2, 2, 2), g, wrong), std::invalid_argument);
}

// The boundary is the PFS free region's: an object covered by two rectangles that share a side
// (a split object) has its outline round both, not along the shared side, and a primitive
// reaching beyond the curve has no outline there.
TEST(Metrics, BoundaryIsTheFreeRegionsNotEveryOutline) {
  std::vector<float> p(20 * 20, 1.0f);
  const GridView g = geometry(p, 20, 20);
  // relevant: [-4, 4]^2 (cells 2..17) minus the object [-2, 2] x [-1, 1] (cells x 6..13,
  // y 8..11)
  cv::Mat rel(20, 20, CV_8U, cv::Scalar(0));
  rel(cv::Rect(2, 2, 16, 16)).setTo(255);
  rel(cv::Rect(6, 8, 8, 4)).setTo(0);
  PfsMap one = square(-4, -4, 4, 4);
  one.primitives.push_back(Primitive::rectangle(Vec2(0, 0), 4.0, 2.0, 0.0));
  PfsMap split = square(-4, -4, 4, 4);
  split.primitives.push_back(Primitive::rectangle(Vec2(-1, 0), 2.0, 2.0, 0.0));
  split.primitives.push_back(Primitive::rectangle(Vec2(1, 0), 2.0, 2.0, 0.0));
  const FidelityMetrics a = evaluate_fidelity(one, g, rel);
  const FidelityMetrics b = evaluate_fidelity(split, g, rel);
  EXPECT_DOUBLE_EQ(a.iou, 1.0);
  EXPECT_DOUBLE_EQ(b.iou, 1.0);
  // Both maps bound exactly the relevant region: every distance is sampling-sized (< res / 4),
  // where the shared side x = 0 would add points up to 1 m from any relevant edge.
  EXPECT_LT(a.boundary_p95_m, 0.125);
  EXPECT_LT(b.boundary_p95_m, 0.125);
  EXPECT_NEAR(b.boundary_mean_m, a.boundary_mean_m, 0.005);  // the shared side: ~+0.015 m
  // A rectangle sticking out of the curve: the part beyond it bounds nothing.
  PfsMap beyond = square(-4, -4, 4, 4);
  beyond.primitives.push_back(Primitive::rectangle(Vec2(0, -4), 4.0, 2.0, 0.0));  // y -5..-3
  cv::Mat rel2(20, 20, CV_8U, cv::Scalar(0));
  rel2(cv::Rect(2, 2, 16, 16)).setTo(255);  // [-4, 4]^2 minus [-2, 2] x [-4, -3]
  rel2(cv::Rect(6, 2, 8, 2)).setTo(0);
  const FidelityMetrics c = evaluate_fidelity(beyond, g, rel2);
  EXPECT_DOUBLE_EQ(c.iou, 1.0);
  EXPECT_LT(c.boundary_p95_m, 0.125);
}

}  // namespace
}  // namespace pfs
