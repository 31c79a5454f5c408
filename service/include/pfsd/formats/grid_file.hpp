// Loading of occupancy grid files in the ROS map_server format: a YAML file naming an image (PGM
// or PNG) and its geometry. The grid is turned into free probabilities, the extractor's input.
#pragma once

#include <string>
#include <vector>

#include "pfs/grid_view.hpp"
#include "pfs/types.hpp"

namespace pfsd {

/// How pixel values become occupancy (map_server's `mode`).
enum class GridMode { kTrinary, kScale, kRaw };

/// An occupancy grid loaded from a file, owning its free probabilities.
struct GridFile {
  std::string yaml_path;
  std::string image_path;       ///< resolved: relative `image` paths are taken from the YAML's folder
  double resolution_m = 0.0;    ///< cell size [m/cell]
  pfs::Vec2 origin_m = pfs::Vec2::Zero();  ///< lower-left corner of the lower-left cell
  /// Rotation of the image's axes in the map frame about origin_m (map_server's origin yaw,
  /// counter-clockwise); the cell (c, r) has its lower-left corner at
  /// origin_m + R(yaw) (c, r) resolution_m.
  double origin_yaw_rad = 0.0;
  bool negate = false;
  double occupied_thresh = 0.65;
  double free_thresh = 0.196;
  GridMode mode = GridMode::kTrinary;
  int width = 0;   ///< cells along x (image columns)
  int height = 0;  ///< cells along y (image rows)
  /// Free probability per cell, row-major, row 0 at the origin (the image's bottom row).
  std::vector<float> free_probability;

  /// A view for the extractor; valid while this object lives and is not modified. It is in
  /// the grid's aligned frame: the map frame rotated by -origin_yaw_rad about origin_m (the map
  /// frame itself when the yaw is 0); aligned_in_map() converts.
  pfs::GridView view() const;
  /// Extent of the grid in its aligned frame: [origin_m.x, max_x) x [origin_m.y, max_y).
  double max_x_m() const { return origin_m.x() + width * resolution_m; }
  double max_y_m() const { return origin_m.y() + height * resolution_m; }
  /// The aligned frame's pose in the map frame (the identity when the yaw is 0):
  /// transform() takes aligned coordinates to the map frame, inverse_transform() and between()
  /// the other way.
  pfs::Pose2 aligned_in_map() const {
    if (origin_yaw_rad == 0.0) return {};
    const pfs::Vec2 t = origin_m - pfs::Pose2{0.0, 0.0, origin_yaw_rad}.transform(origin_m);
    return {t.x(), t.y(), origin_yaw_rad};
  }
  /// Whether a map-frame point lies on the grid.
  bool contains(const pfs::Vec2& p_m) const {
    const pfs::Vec2 p = aligned_in_map().inverse_transform(p_m);
    return p.x() >= origin_m.x() && p.x() < max_x_m() && p.y() >= origin_m.y() &&
           p.y() < max_y_m();
  }
};

/// Largest accepted image, in cells: refuses absurd inputs before allocating for them.
inline constexpr long long kMaxGridCells = 64LL * 1024 * 1024;

/// Loads a map_server YAML file and its image. Keys: image (required), resolution (required,
/// > 0), origin (required, [x, y, yaw]), negate (0/1 or bool, default 0),
/// occupied_thresh (default 0.65), free_thresh (default 0.196), mode (trinary|scale|raw,
/// default trinary). Throws ConfigError naming the file, line and key for a missing or
/// unreadable file, an unknown key, a wrong type or a bad value, and naming the image file when
/// the image cannot be read or is not 8-bit gray/RGB/RGBA.
GridFile load_grid_file(const std::string& yaml_path);

/// Free probability of one pixel by map_server's rules. `channels` are the 8-bit channel values
/// (gray, gray+alpha, RGB or RGBA: the last one is alpha when `has_alpha`).
float pixel_free_probability(const unsigned char* channels, int count, bool has_alpha,
                             bool negate, double occupied_thresh, double free_thresh,
                             GridMode mode);

}  // namespace pfsd
