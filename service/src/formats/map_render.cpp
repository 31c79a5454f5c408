#include "pfsd/formats/map_render.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

#include "pfs/bspline.hpp"

namespace pfsd {
namespace {

// Sub-pixel precision for OpenCV's drawing functions (coordinates are scaled by 2^kShift).
constexpr int kShift = 4;
constexpr double kShiftScale = 1 << kShift;

cv::Point fixed(const cv::Point2d& p) {
  return {static_cast<int>(std::lround(p.x * kShiftScale)),
          static_cast<int>(std::lround(p.y * kShiftScale))};
}

void check_grid(const pfs::GridView& g) {
  if (g.free_probability == nullptr || g.width <= 0 || g.height <= 0 || g.stride < g.width ||
      !(g.resolution_m > 0.0)) {
    throw std::invalid_argument("render_map: invalid grid view");
  }
}

const cv::Scalar& colour(const RenderOptions& o, pfs::BoundaryAttribute a) {
  return a == pfs::BoundaryAttribute::kObstacle ? o.obstacle_bgr : o.unknown_bgr;
}

}  // namespace

int render_scale(const pfs::GridView& grid, const RenderOptions& options) {
  if (options.pixels_per_cell > 0) return options.pixels_per_cell;
  const int larger = std::max(grid.width, grid.height);
  return std::clamp(1000 / std::max(larger, 1), 1, 8);
}

cv::Point2d to_pixel(const pfs::GridView& grid, int scale, const pfs::Vec2& p_m) {
  const double col = (p_m.x() - grid.origin_m.x()) / grid.resolution_m;
  const double row = (p_m.y() - grid.origin_m.y()) / grid.resolution_m;
  return {col * scale, (grid.height - row) * scale};
}

cv::Mat render_map(const pfs::GridView& grid, const pfs::PfsMap& map,
                   const std::optional<pfs::Pose2>& ego_in_grid, const RenderOptions& options) {
  check_grid(grid);
  if (options.curve_samples_per_segment < 1 || options.line_thickness_px < 1 ||
      options.pixels_per_cell < 0) {
    throw std::invalid_argument("render_map: invalid render options");
  }
  if (map.attributes.size() != map.control_points.size()) {
    throw std::invalid_argument("render_map: map has " + std::to_string(map.control_points.size()) +
                                " control points but " + std::to_string(map.attributes.size()) +
                                " attributes");
  }
  const int s = render_scale(grid, options);
  if (static_cast<long long>(grid.width) * grid.height * s * s > 400LL * 1000 * 1000) {
    throw std::invalid_argument("render_map: image would be too large; lower pixels_per_cell");
  }

  // The grid: one gray cell per s x s block, image row 0 = the grid's top row.
  cv::Mat cells(grid.height, grid.width, CV_8UC1);
  for (int r = 0; r < grid.height; ++r) {
    unsigned char* out = cells.ptr<unsigned char>(grid.height - 1 - r);
    for (int c = 0; c < grid.width; ++c) {
      const float f = grid.at(c, r);
      const float clamped = std::isfinite(f) ? std::clamp(f, 0.0F, 1.0F) : 0.5F;
      out[c] = static_cast<unsigned char>(std::lround(255.0F * clamped));
    }
  }
  cv::Mat gray;
  cv::resize(cells, gray, cv::Size(grid.width * s, grid.height * s), 0, 0, cv::INTER_NEAREST);
  cv::Mat image;
  cv::cvtColor(gray, image, cv::COLOR_GRAY2BGR);

  const int thick = options.line_thickness_px;
  // Primitives first, so the boundary stays visible where they touch it.
  for (const pfs::Primitive& p : map.primitives) {
    if (p.kind == pfs::Primitive::Kind::kCircle) {
      const int radius_px = static_cast<int>(std::lround(p.radius_m / grid.resolution_m * s *
                                                         kShiftScale));
      cv::circle(image, fixed(to_pixel(grid, s, p.center_m)), std::max(radius_px, 1),
                 options.primitive_bgr, thick, cv::LINE_AA, kShift);
    } else {
      const double c = std::cos(p.yaw_rad), sn = std::sin(p.yaw_rad);
      const pfs::Vec2 ax(c * p.length_m / 2, sn * p.length_m / 2);
      const pfs::Vec2 ay(-sn * p.width_m / 2, c * p.width_m / 2);
      const std::vector<cv::Point> corners = {
          fixed(to_pixel(grid, s, p.center_m + ax + ay)),
          fixed(to_pixel(grid, s, p.center_m - ax + ay)),
          fixed(to_pixel(grid, s, p.center_m - ax - ay)),
          fixed(to_pixel(grid, s, p.center_m + ax - ay))};
      cv::polylines(image, corners, true, options.primitive_bgr, thick, cv::LINE_AA, kShift);
    }
  }

  const int n = static_cast<int>(map.control_points.size());
  if (n > 0) {
    // The curve, in short straight pieces, each in the colour of its dominant control point.
    const int m = options.curve_samples_per_segment;
    for (int k = 0; k < n; ++k) {
      for (int i = 0; i < m; ++i) {
        const double t0 = static_cast<double>(i) / m, t1 = static_cast<double>(i + 1) / m;
        const pfs::Vec2 a = pfs::evaluate_closed_bspline(map.control_points, map.degree, k, t0);
        const pfs::Vec2 b = pfs::evaluate_closed_bspline(map.control_points, map.degree, k, t1);
        const int j = pfs::dominant_basis_offset(map.degree, 0.5 * (t0 + t1));
        const auto attr = map.attributes[static_cast<std::size_t>((k + j) % n)];
        cv::line(image, fixed(to_pixel(grid, s, a)), fixed(to_pixel(grid, s, b)),
                 colour(options, attr), thick, cv::LINE_AA, kShift);
      }
    }
    const int dot_px = static_cast<int>(std::lround((thick + 2) * kShiftScale));
    for (int k = 0; k < n; ++k) {
      const cv::Point p = fixed(to_pixel(grid, s, map.control_points[static_cast<std::size_t>(k)]));
      cv::circle(image, p, dot_px, colour(options, map.attributes[static_cast<std::size_t>(k)]),
                 cv::FILLED, cv::LINE_AA, kShift);
      cv::circle(image, p, dot_px, cv::Scalar(0, 0, 0), 1, cv::LINE_AA, kShift);
    }
  }

  if (ego_in_grid && pfs::is_finite(*ego_in_grid)) {
    // An arrow one vehicle length (about 4 m, at least 6 pixels) along the heading.
    const pfs::Vec2 from = ego_in_grid->position();
    const double len_m = std::max(4.0, 6.0 * grid.resolution_m / s);
    const pfs::Vec2 to = ego_in_grid->transform(pfs::Vec2(len_m, 0.0));
    cv::arrowedLine(image, fixed(to_pixel(grid, s, from)), fixed(to_pixel(grid, s, to)),
                    options.ego_bgr, thick, cv::LINE_AA, kShift, 0.3);
  }
  return image;
}

void write_png(const std::string& path, const cv::Mat& image) {
  // Encoded here and written by hand so the file is PNG whatever its name ends with.
  std::vector<unsigned char> bytes;
  try {
    if (!cv::imencode(".png", image, bytes)) throw std::runtime_error("encoding failed");
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot encode PNG for '" + path + "': " + e.what());
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw std::runtime_error("cannot write PNG file '" + path + "'");
}

}  // namespace pfsd
