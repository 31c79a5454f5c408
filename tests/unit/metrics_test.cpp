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

}  // namespace
}  // namespace pfs
