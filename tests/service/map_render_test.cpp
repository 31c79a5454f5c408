#include "pfsd/formats/map_render.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <vector>

#include "pfs/bspline.hpp"
#include "test_files.hpp"

namespace pfsd {
namespace {

using pfs::BoundaryAttribute;

// A 40 x 20 cell grid, 0.5 m cells, origin (-5, -2): columns 0..9 free, 10..19 unknown,
// 20..39 occupied; so x in [-5, 0) free, [0, 5) unknown, [5, 15) occupied.
struct TestGrid {
  std::vector<float> cells;
  pfs::GridView view;
  TestGrid() : cells(40 * 20) {
    for (int r = 0; r < 20; ++r) {
      for (int c = 0; c < 40; ++c) {
        cells[static_cast<std::size_t>(r * 40 + c)] = c < 10 ? 1.0F : c < 20 ? 0.5F : 0.0F;
      }
    }
    view.free_probability = cells.data();
    view.width = 40;
    view.height = 20;
    view.stride = 40;
    view.resolution_m = 0.5;
    view.origin_m = {-5.0, -2.0};
  }
};

cv::Vec3b pixel_at(const cv::Mat& img, const pfs::GridView& g, int scale, const pfs::Vec2& p) {
  const cv::Point2d px = to_pixel(g, scale, p);
  return img.at<cv::Vec3b>(static_cast<int>(px.y), static_cast<int>(px.x));
}

// True when the pixel is within `tol` of `bgr` in every channel (anti-aliasing blends edges).
bool near(const cv::Vec3b& px, const cv::Scalar& bgr, int tol = 40) {
  for (int i = 0; i < 3; ++i) {
    if (std::abs(px[i] - static_cast<int>(bgr[i])) > tol) return false;
  }
  return true;
}

RenderOptions options() {
  RenderOptions o;
  o.line_thickness_px = 3;
  return o;
}

// A square from (-4, -1) to (4, 7) as a degree-1 spline (a polygon), obstacle on P0, P1.
pfs::PfsMap square_map() {
  pfs::PfsMap m;
  m.degree = 1;
  m.control_points = {{-4, -1}, {4, -1}, {4, 7}, {-4, 7}};
  m.attributes = {BoundaryAttribute::kObstacle, BoundaryAttribute::kObstacle,
                  BoundaryAttribute::kUnknown, BoundaryAttribute::kUnknown};
  return m;
}

TEST(MapRender, GridIsGrayscaleWithRowZeroAtTheBottom) {
  TestGrid g;
  g.cells[0] = 0.0F;  // cell (0, 0): the lower-left corner becomes black
  const pfs::PfsMap empty;
  const cv::Mat img = render_map(g.view, empty, std::nullopt, options());
  const int s = render_scale(g.view, options());
  EXPECT_EQ(s, 8);  // 1000 / 40 = 25, clamped to 8
  ASSERT_EQ(img.type(), CV_8UC3);
  EXPECT_EQ(img.cols, 40 * s);
  EXPECT_EQ(img.rows, 20 * s);
  EXPECT_EQ(img.at<cv::Vec3b>(img.rows - 1, 0), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(img.at<cv::Vec3b>(0, 0), cv::Vec3b(255, 255, 255));
  EXPECT_EQ(pixel_at(img, g.view, s, {2.0, 3.0}), cv::Vec3b(128, 128, 128));
  EXPECT_EQ(pixel_at(img, g.view, s, {10.0, 3.0}), cv::Vec3b(0, 0, 0));
}

TEST(MapRender, CurveStretchesTakeTheirControlPointsAttributeColour) {
  TestGrid g;
  const RenderOptions o = options();
  const cv::Mat img = render_map(g.view, square_map(), std::nullopt, o);
  const int s = render_scale(g.view, o);
  // Degree 1: edge P0 -> P1 is obstacle at both ends; edge P2 -> P3 is unknown at both ends.
  EXPECT_TRUE(near(pixel_at(img, g.view, s, {0.0, -1.0}), o.obstacle_bgr));
  EXPECT_TRUE(near(pixel_at(img, g.view, s, {0.0, 7.0}), o.unknown_bgr));
  // Edge P1 -> P2: first half belongs to P1 (obstacle), second half to P2 (unknown).
  EXPECT_TRUE(near(pixel_at(img, g.view, s, {4.0, 1.0}), o.obstacle_bgr));
  EXPECT_TRUE(near(pixel_at(img, g.view, s, {4.0, 5.0}), o.unknown_bgr));
  // Control points are dots in their attribute's colour.
  EXPECT_TRUE(near(pixel_at(img, g.view, s, {-4.0, -1.0}), o.obstacle_bgr));
  EXPECT_TRUE(near(pixel_at(img, g.view, s, {-4.0, 7.0}), o.unknown_bgr));
  // Inside the square, away from the curve, the grid shows through.
  EXPECT_EQ(pixel_at(img, g.view, s, {-2.0, 3.0}), cv::Vec3b(255, 255, 255));
}

TEST(MapRender, QuadraticCurvePassesThroughTheEvaluatedSpline) {
  TestGrid g;
  pfs::PfsMap m = square_map();
  m.degree = 2;
  const RenderOptions o = options();
  const cv::Mat img = render_map(g.view, m, std::nullopt, o);
  const int s = render_scale(g.view, o);
  // Segment 0 (P0, P1, P2) at t = 0.5 is dominated by P1 (obstacle); segment 2 by P3 (unknown).
  EXPECT_TRUE(near(pixel_at(img, g.view, s, pfs::evaluate_closed_bspline(m.control_points, 2, 0, 0.5)),
                   o.obstacle_bgr));
  EXPECT_TRUE(near(pixel_at(img, g.view, s, pfs::evaluate_closed_bspline(m.control_points, 2, 2, 0.5)),
                   o.unknown_bgr));
  // A quadratic spline cuts the corners: the corner P1 itself holds only its dot, not the curve,
  // and halfway between the corner and the curve the grid is visible.
  const pfs::Vec2 on_curve = pfs::evaluate_closed_bspline(m.control_points, 2, 0, 0.5);
  const pfs::Vec2 between = 0.5 * (on_curve + m.control_points[1]);
  EXPECT_EQ(pixel_at(img, g.view, s, between), cv::Vec3b(128, 128, 128));
}

TEST(MapRender, PrimitivesAreBlue) {
  TestGrid g;
  pfs::PfsMap m;
  m.primitives = {pfs::Primitive::circle({-3.0, 4.0}, 1.0),
                  pfs::Primitive::rectangle({1.0, 4.0}, 3.0, 1.0, M_PI / 2)};
  const RenderOptions o = options();
  const cv::Mat img = render_map(g.view, m, std::nullopt, o);
  const int s = render_scale(g.view, o);
  EXPECT_TRUE(near(pixel_at(img, g.view, s, {-2.0, 4.0}), o.primitive_bgr));  // circle rim
  EXPECT_TRUE(near(pixel_at(img, g.view, s, {-3.0, 5.0}), o.primitive_bgr));
  EXPECT_EQ(pixel_at(img, g.view, s, {-3.0, 4.0}), cv::Vec3b(255, 255, 255));  // centre
  // Rotated by 90 degrees: the long sides run along y at x = 1 -+ 0.5, the ends at y = 4 -+ 1.5.
  EXPECT_TRUE(near(pixel_at(img, g.view, s, {1.5, 4.0}), o.primitive_bgr));
  EXPECT_TRUE(near(pixel_at(img, g.view, s, {1.0, 5.5}), o.primitive_bgr));
  EXPECT_EQ(pixel_at(img, g.view, s, {1.0, 4.0}), cv::Vec3b(128, 128, 128));
  EXPECT_EQ(pixel_at(img, g.view, s, {2.5, 4.0}), cv::Vec3b(128, 128, 128));
}

TEST(MapRender, EgoArrowPointsAlongTheHeading) {
  TestGrid g;
  const RenderOptions o = options();
  const pfs::PfsMap empty;
  const cv::Mat img = render_map(g.view, empty, pfs::Pose2{-4.0, 0.0, M_PI / 2}, o);
  const int s = render_scale(g.view, o);
  EXPECT_TRUE(near(pixel_at(img, g.view, s, {-4.0, 2.0}), o.ego_bgr));
  EXPECT_EQ(pixel_at(img, g.view, s, {-2.0, 0.0}), cv::Vec3b(255, 255, 255));
}

TEST(MapRender, ExplicitScaleAndBadInputs) {
  TestGrid g;
  RenderOptions o = options();
  o.pixels_per_cell = 2;
  EXPECT_EQ(render_map(g.view, square_map(), std::nullopt, o).cols, 80);
  pfs::PfsMap bad = square_map();
  bad.attributes.pop_back();
  EXPECT_THROW(render_map(g.view, bad, std::nullopt, o), std::invalid_argument);
  pfs::GridView broken = g.view;
  broken.free_probability = nullptr;
  EXPECT_THROW(render_map(broken, square_map(), std::nullopt, o), std::invalid_argument);
  o.curve_samples_per_segment = 0;
  EXPECT_THROW(render_map(g.view, square_map(), std::nullopt, o), std::invalid_argument);
}

TEST(MapRender, PngRoundTrip) {
  TestGrid g;
  pfsd::testing::TempDir dir;
  const cv::Mat img = render_map(g.view, square_map(), std::nullopt, options());
  // The name does not decide the format: the file is PNG regardless.
  const std::string path = dir.file("map.image");
  write_png(path, img);
  EXPECT_EQ(pfsd::testing::read_file(path).substr(1, 3), "PNG");
  const cv::Mat back = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_EQ(back.size(), img.size());
  EXPECT_EQ(cv::norm(back, img, cv::NORM_INF), 0.0);
  EXPECT_THROW(write_png(dir.file("no/such/folder/map.png"), img), std::runtime_error);
}

}  // namespace
}  // namespace pfsd
