// A read-only view of an occupancy grid as free probabilities, the extractor's input.
#pragma once

#include <cstddef>

#include "pfs/types.hpp"

namespace pfs {

/// Free probability per cell in [0, 1] (0 = occupied, 0.5 = unknown, 1 = free), row-major.
/// Row 0 is the row at the origin, rows grow in +y, columns in +x (the nav_msgs/OccupancyGrid
/// memory layout; an image file read top-down must be flipped). Cell (col, row) covers
/// [origin + col*res, origin + (col+1)*res) x [origin + row*res, origin + (row+1)*res).
/// The view does not own the data.
struct GridView {
  const float* free_probability = nullptr;
  int width = 0;         ///< cells along x
  int height = 0;        ///< cells along y
  std::ptrdiff_t stride = 0;  ///< elements between the starts of consecutive rows (>= width)
  double resolution_m = 0.0;  ///< cell size [m/cell]
  Vec2 origin_m = Vec2::Zero();  ///< lower-left corner of cell (0, 0) in the grid's frame

  float at(int col, int row) const { return free_probability[row * stride + col]; }
  bool contains_cell(int col, int row) const {
    return col >= 0 && row >= 0 && col < width && row < height;
  }
  /// Centre of a cell in the grid's frame.
  Vec2 cell_center(int col, int row) const {
    return origin_m + Vec2((col + 0.5) * resolution_m, (row + 0.5) * resolution_m);
  }
};

}  // namespace pfs
