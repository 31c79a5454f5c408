// Drawing a PFS map over its occupancy grid, the way the paper's Fig. 4 shows it: the output of
// `pfs extract --png` (legend: docs/pfs-extract.md).
#pragma once

#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>

#include "pfs/grid_view.hpp"
#include "pfs/pfs_map.hpp"
#include "pfs/types.hpp"

namespace pfsd {

/// Colours (OpenCV BGR) and sizes of the drawing.
struct RenderOptions {
  /// Image pixels per grid cell; 0 picks one so the larger side is about 1000 pixels (1..8).
  int pixels_per_cell = 0;
  int curve_samples_per_segment = 16;  ///< evaluation density of the B-spline
  int line_thickness_px = 2;
  cv::Scalar obstacle_bgr{0, 0, 230};      ///< red: obstacle stretches and their control points
  cv::Scalar unknown_bgr{0, 150, 255};     ///< orange: unknown stretches and their control points
  cv::Scalar primitive_bgr{230, 80, 0};    ///< blue: circles and rectangles
  cv::Scalar ego_bgr{0, 170, 0};           ///< green: the ego pose, when given
};

/// Draws `map` (geometry in the grid's frame) over `grid` and returns a CV_8UC3 image of
/// (height * s) x (width * s) pixels, s = pixels per cell, north (+y) up: grid row 0 is the
/// image's bottom. Grid cells are gray levels 255 * free probability (white free, black
/// occupied, mid-gray unknown). The curve stretch around each parameter value is coloured by the
/// attribute of the control point with the largest B-spline weight there; control points are
/// small dots outlined in black, in their attribute's colour. Throws std::invalid_argument for
/// an invalid grid view or options, or attributes that do not match the control points.
cv::Mat render_map(const pfs::GridView& grid, const pfs::PfsMap& map,
                   const std::optional<pfs::Pose2>& ego_in_grid = std::nullopt,
                   const RenderOptions& options = {});

/// Pixels per cell render_map uses for `grid` and `options`.
int render_scale(const pfs::GridView& grid, const RenderOptions& options);

/// Pixel (x right, y down; centre of the pixel at integer + 0.5) of a point in the grid's frame,
/// for an image rendered at `scale` pixels per cell.
cv::Point2d to_pixel(const pfs::GridView& grid, int scale, const pfs::Vec2& p_m);

/// Writes `image` as PNG; throws std::runtime_error naming the path when it cannot.
void write_png(const std::string& path, const cv::Mat& image);

}  // namespace pfsd
