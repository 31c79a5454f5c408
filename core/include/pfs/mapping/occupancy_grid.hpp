// Ego-centred occupancy grid in log-odds, world-aligned axes, scrolling by whole cells over a
// circular buffer (no copy on motion), as in grid_map.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "pfs/grid_view.hpp"
#include "pfs/types.hpp"

namespace pfs {

struct OccupancyGridOptions {
  double size_x_m = 80.0;       ///< extent along world x [m]
  double size_y_m = 80.0;       ///< extent along world y [m]
  double resolution_m = 0.16;   ///< cell size [m/cell]
  double min_occupancy_probability = 0.12;  ///< clamp: the most free a cell can get
  double max_occupancy_probability = 0.97;  ///< clamp: the most occupied a cell can get
  /// Time constant of the decay of evidence toward unknown [s]; 0 = no decay.
  double decay_time_constant_s = 0.0;

  int width_cells() const;   ///< round(size_x_m / resolution_m)
  int height_cells() const;  ///< round(size_y_m / resolution_m)
  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// Fixed-point log-odds of occupancy: value / kLogOddsScale = ln(p / (1 - p)). 0 = unknown.
using LogOdds = std::int16_t;
inline constexpr double kLogOddsScale = 256.0;
/// Log-odds of occupancy probability p in fixed point (p clamped to [1e-6, 1 - 1e-6]).
LogOdds log_odds_from_probability(double p);
double probability_from_log_odds(LogOdds l);

/// The grid. Logical cell (col, row) covers world [origin + col*res, +res) x [origin + row*res,
/// +res); the origin is a whole multiple of the resolution in the world frame, so cell borders
/// never drift while the grid scrolls. Storage is circular: a scroll moves two offsets and clears
/// only the cells that enter.
///
/// Updates go through a batch (stage_* then commit) so that one measurement changes each cell at
/// most once: within a batch occupied evidence beats free evidence and the strongest of each
/// kind wins, which keeps the many beams of one scan that cross the cells near a sensor from
/// counting the same observation many times. Allocates only in the constructor.
/// Thread-compatible.
class OccupancyGrid {
 public:
  explicit OccupancyGrid(const OccupancyGridOptions& options);

  int width() const { return width_; }
  int height() const { return height_; }
  double resolution_m() const { return resolution_m_; }
  const OccupancyGridOptions& options() const { return options_; }

  /// World position of the lower-left corner of logical cell (0, 0).
  Vec2 origin_in_world_m() const;
  /// World centre of the grid (where recenter() put the vehicle, to within one cell).
  Vec2 center_in_world_m() const;

  /// Scrolls by whole cells so that `center_in_world` lies in the central cell. Cells that
  /// enter are unknown. Returns the shift in cells (x, y). Throws std::invalid_argument for a
  /// non-finite position or one beyond 1e12 m.
  Eigen::Vector2i recenter(const Vec2& center_in_world);
  /// Scrolls by a given number of cells (positive: the grid moves toward +x / +y).
  void scroll_cells(int shift_x_cells, int shift_y_cells);
  /// Sets every cell to unknown (origin unchanged).
  void clear();

  /// Multiplies all evidence by `factor` in [0, 1] (rounding toward unknown).
  void decay(double factor);

  // --- reading -----------------------------------------------------------------------------
  /// Logical cell of a world point; false when outside the grid.
  bool world_to_cell(const Vec2& p_world, int& col, int& row) const;
  Vec2 cell_center_in_world(int col, int row) const;
  LogOdds log_odds(int col, int row) const;
  /// Occupancy probability of a logical cell (0.5 = unknown).
  double occupancy_probability(int col, int row) const;
  /// log_odds at a world point, 0 (unknown) outside the grid.
  LogOdds log_odds_at(const Vec2& p_world) const;

  /// Free probabilities (1 - p_occ) into a caller-owned CV_32F matrix of height() x width(),
  /// unrolled so that row 0 is the row at the origin (GridView layout). `out` is (re)allocated
  /// only when its size or type differ. Returns a view over `out` with origin in the world frame.
  GridView to_free_probability(cv::Mat& out) const;
  /// nav_msgs/OccupancyGrid data: 0..100 occupancy percent, -1 unknown, row 0 at the origin.
  /// Throws std::invalid_argument when out.size() != width() * height().
  void to_occupancy_int8(std::span<std::int8_t> out) const;

  // --- batch updates (used by the inverse sensor models) -----------------------------------
  /// Storage index of a world point, -1 when outside the grid. Hot path.
  std::int32_t storage_index(double x_world, double y_world) const {
    const double fx = (x_world - origin_x_m_) * inv_resolution_;
    const double fy = (y_world - origin_y_m_) * inv_resolution_;
    if (!(fx >= 0.0 && fy >= 0.0 && fx < width_ && fy < height_)) return -1;
    int c = static_cast<int>(fx) + col0_;
    int r = static_cast<int>(fy) + row0_;
    if (c >= width_) c -= width_;
    if (r >= height_) r -= height_;
    return r * width_ + c;
  }
  /// Storage index from continuous logical cell coordinates (x / res, y / res relative to the
  /// origin), -1 when outside. The float variant of storage_index() for per-pixel loops.
  std::int32_t storage_index_from_cells(float gx, float gy) const {
    if (!(gx >= 0.0f && gy >= 0.0f && gx < fwidth_ && gy < fheight_)) return -1;
    int c = static_cast<int>(gx) + col0_;
    int r = static_cast<int>(gy) + row0_;
    if (c >= width_) c -= width_;
    if (r >= height_) r -= height_;
    return r * width_ + c;
  }
  /// Storage index of a logical cell (no bounds check).
  std::int32_t storage_index_of_cell(int col, int row) const {
    int c = col + col0_, r = row + row0_;
    if (c >= width_) c -= width_;
    if (r >= height_) r -= height_;
    return r * width_ + c;
  }
  /// Stages evidence for one cell of the current batch (delta > 0 occupied, < 0 free).
  void stage(std::int32_t storage_index, LogOdds delta) {
    LogOdds& p = pending_[storage_index];
    if (p == 0) {
      if (delta == 0) return;
      touched_[touched_count_++] = storage_index;
      p = delta;
    } else if (delta > 0) {
      if (delta > p) p = delta;  // occupied beats free, strongest occupied wins
    } else if (p < 0 && delta < p) {
      p = delta;  // strongest free wins, never over occupied
    }
  }
  /// Stages free evidence on every cell the segment a -> b crosses (world frame), clipped to the
  /// grid. Cells are visited once each (exact grid traversal, Amanatides & Woo).
  void stage_segment(const Vec2& a_world, const Vec2& b_world, LogOdds delta);
  /// Applies the batch to the grid with clamping. Returns the number of cells changed.
  int commit();

 private:
  void clear_columns(int first_col_logical, int count);
  void clear_rows(int first_row_logical, int count);
  void build_lookup_tables();

  OccupancyGridOptions options_;
  int width_ = 0;
  int height_ = 0;
  float fwidth_ = 0.0f;
  float fheight_ = 0.0f;
  double resolution_m_ = 0.0;
  double inv_resolution_ = 0.0;
  std::int64_t origin_col_world_ = 0;  ///< world cell index of logical column 0
  std::int64_t origin_row_world_ = 0;  ///< world cell index of logical row 0
  double origin_x_m_ = 0.0;
  double origin_y_m_ = 0.0;
  int col0_ = 0;  ///< storage column of logical column 0
  int row0_ = 0;  ///< storage row of logical row 0
  LogOdds min_log_odds_ = 0;
  LogOdds max_log_odds_ = 0;

  std::vector<LogOdds> cells_;    ///< storage order, width_ * height_
  std::vector<LogOdds> pending_;  ///< the batch, storage order
  std::vector<std::int32_t> touched_;
  std::int32_t touched_count_ = 0;
  std::vector<float> free_lut_;        ///< indexed by log-odds - min_log_odds_
  std::vector<std::int8_t> int8_lut_;  ///< same index
};

}  // namespace pfs
