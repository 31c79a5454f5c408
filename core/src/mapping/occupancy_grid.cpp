#include "pfs/mapping/occupancy_grid.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

namespace pfs {

namespace {
void require(bool ok, const char* field, const char* what) {
  if (!ok) throw std::invalid_argument(std::string(field) + ": " + what);
}
constexpr int kMaxCellsPerAxis = 16384;
constexpr std::int64_t kMaxCells = 64LL * 1024 * 1024;  // storage indices stay in int32
}  // namespace

int OccupancyGridOptions::width_cells() const {
  return static_cast<int>(std::lround(size_x_m / resolution_m));
}
int OccupancyGridOptions::height_cells() const {
  return static_cast<int>(std::lround(size_y_m / resolution_m));
}

void OccupancyGridOptions::validate() const {
  require(std::isfinite(resolution_m) && resolution_m > 0.0, "resolution_m", "must be > 0");
  require(std::isfinite(size_x_m) && size_x_m >= 2.0 * resolution_m, "size_x_m",
          "must be >= 2 cells");
  require(std::isfinite(size_y_m) && size_y_m >= 2.0 * resolution_m, "size_y_m",
          "must be >= 2 cells");
  require(size_x_m / resolution_m <= kMaxCellsPerAxis, "size_x_m",
          "more than 16384 cells along x");
  require(size_y_m / resolution_m <= kMaxCellsPerAxis, "size_y_m",
          "more than 16384 cells along y");
  require(static_cast<std::int64_t>(width_cells()) * height_cells() <= kMaxCells, "size_x_m",
          "grid has more than 2^26 cells");
  require(std::isfinite(min_occupancy_probability) && min_occupancy_probability >= 1e-6 &&
              min_occupancy_probability < 0.5,
          "min_occupancy_probability", "must be in [1e-6, 0.5)");
  require(std::isfinite(max_occupancy_probability) && max_occupancy_probability > 0.5 &&
              max_occupancy_probability <= 1.0 - 1e-6,
          "max_occupancy_probability", "must be in (0.5, 1 - 1e-6]");
  require(std::isfinite(decay_time_constant_s) && decay_time_constant_s >= 0.0,
          "decay_time_constant_s", "must be >= 0 (0 = off)");
}

LogOdds log_odds_from_probability(double p) {
  p = std::clamp(p, 1e-6, 1.0 - 1e-6);
  const double l = std::round(std::log(p / (1.0 - p)) * kLogOddsScale);
  return static_cast<LogOdds>(std::clamp(l, -32767.0, 32767.0));
}

double probability_from_log_odds(LogOdds l) {
  return 1.0 / (1.0 + std::exp(-static_cast<double>(l) / kLogOddsScale));
}

OccupancyGrid::OccupancyGrid(const OccupancyGridOptions& options) : options_(options) {
  options_.validate();
  width_ = options_.width_cells();
  height_ = options_.height_cells();
  fwidth_ = static_cast<float>(width_);
  fheight_ = static_cast<float>(height_);
  resolution_m_ = options_.resolution_m;
  inv_resolution_ = 1.0 / resolution_m_;
  min_log_odds_ = log_odds_from_probability(options_.min_occupancy_probability);
  max_log_odds_ = log_odds_from_probability(options_.max_occupancy_probability);
  const std::size_t n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  cells_.assign(n, 0);
  pending_.assign(n, 0);
  touched_.assign(n, 0);
  build_lookup_tables();
  origin_col_world_ = -width_ / 2;
  origin_row_world_ = -height_ / 2;
  origin_x_m_ = static_cast<double>(origin_col_world_) * resolution_m_;
  origin_y_m_ = static_cast<double>(origin_row_world_) * resolution_m_;
}

void OccupancyGrid::build_lookup_tables() {
  const int n = max_log_odds_ - min_log_odds_ + 1;
  free_lut_.resize(static_cast<std::size_t>(n));
  int8_lut_.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const auto l = static_cast<LogOdds>(min_log_odds_ + i);
    const double p_occ = probability_from_log_odds(l);
    free_lut_[static_cast<std::size_t>(i)] = static_cast<float>(1.0 - p_occ);
    int8_lut_[static_cast<std::size_t>(i)] =
        l == 0 ? std::int8_t{-1}
               : static_cast<std::int8_t>(std::clamp(std::lround(100.0 * p_occ), 0L, 100L));
  }
}

Vec2 OccupancyGrid::origin_in_world_m() const { return {origin_x_m_, origin_y_m_}; }

Vec2 OccupancyGrid::center_in_world_m() const {
  return {origin_x_m_ + 0.5 * width_ * resolution_m_, origin_y_m_ + 0.5 * height_ * resolution_m_};
}

Eigen::Vector2i OccupancyGrid::recenter(const Vec2& center_in_world) {
  // Keeps the cell index arithmetic below far from int64 overflow.
  if (!(std::abs(center_in_world.x()) <= 1e12 && std::abs(center_in_world.y()) <= 1e12)) {
    throw std::invalid_argument("recenter: position not finite or beyond 1e12 m");
  }
  const auto target_col =
      static_cast<std::int64_t>(std::floor(center_in_world.x() * inv_resolution_)) - width_ / 2;
  const auto target_row =
      static_cast<std::int64_t>(std::floor(center_in_world.y() * inv_resolution_)) - height_ / 2;
  const std::int64_t dx = target_col - origin_col_world_;
  const std::int64_t dy = target_row - origin_row_world_;
  // A jump of more than the grid clears it; clamp so the int conversion cannot overflow.
  const auto clamp_shift = [](std::int64_t s, int n) {
    return static_cast<int>(std::clamp<std::int64_t>(s, -n, n));
  };
  const int sx = clamp_shift(dx, width_), sy = clamp_shift(dy, height_);
  if (sx == dx && sy == dy) {
    scroll_cells(sx, sy);
  } else {
    clear();
    origin_col_world_ = target_col;
    origin_row_world_ = target_row;
    origin_x_m_ = static_cast<double>(origin_col_world_) * resolution_m_;
    origin_y_m_ = static_cast<double>(origin_row_world_) * resolution_m_;
  }
  return {sx, sy};
}

void OccupancyGrid::scroll_cells(int shift_x_cells, int shift_y_cells) {
  if (std::abs(shift_x_cells) >= width_ || std::abs(shift_y_cells) >= height_) {
    clear();
    col0_ = row0_ = 0;
  } else {
    if (shift_x_cells > 0) {
      col0_ = (col0_ + shift_x_cells) % width_;
      clear_columns(width_ - shift_x_cells, shift_x_cells);
    } else if (shift_x_cells < 0) {
      col0_ = (col0_ + shift_x_cells + width_) % width_;
      clear_columns(0, -shift_x_cells);
    }
    if (shift_y_cells > 0) {
      row0_ = (row0_ + shift_y_cells) % height_;
      clear_rows(height_ - shift_y_cells, shift_y_cells);
    } else if (shift_y_cells < 0) {
      row0_ = (row0_ + shift_y_cells + height_) % height_;
      clear_rows(0, -shift_y_cells);
    }
  }
  origin_col_world_ += shift_x_cells;
  origin_row_world_ += shift_y_cells;
  origin_x_m_ = static_cast<double>(origin_col_world_) * resolution_m_;
  origin_y_m_ = static_cast<double>(origin_row_world_) * resolution_m_;
}

void OccupancyGrid::clear_columns(int first_col_logical, int count) {
  // The logical columns map to at most two contiguous storage ranges per row.
  int s = first_col_logical + col0_;
  if (s >= width_) s -= width_;
  const int first_len = std::min(count, width_ - s);
  const int second_len = count - first_len;
  for (int r = 0; r < height_; ++r) {
    LogOdds* row = cells_.data() + static_cast<std::ptrdiff_t>(r) * width_;
    std::fill_n(row + s, first_len, LogOdds{0});
    std::fill_n(row, second_len, LogOdds{0});
  }
}

void OccupancyGrid::clear_rows(int first_row_logical, int count) {
  for (int i = 0; i < count; ++i) {
    int r = first_row_logical + i + row0_;
    if (r >= height_) r -= height_;
    std::fill_n(cells_.data() + static_cast<std::ptrdiff_t>(r) * width_, width_, LogOdds{0});
  }
}

void OccupancyGrid::clear() { std::fill(cells_.begin(), cells_.end(), LogOdds{0}); }

void OccupancyGrid::decay(double factor) {
  if (!(factor >= 0.0 && factor <= 1.0)) throw std::invalid_argument("decay: factor not in [0, 1]");
  const auto f_q15 = static_cast<std::int32_t>(std::lround(factor * 32768.0));
  if (f_q15 >= 32768) return;
  // Integer division truncates toward zero, so evidence always moves toward unknown and small
  // values reach exactly 0 (unknown) instead of lingering.
  for (LogOdds& l : cells_) l = static_cast<LogOdds>((static_cast<std::int32_t>(l) * f_q15) / 32768);
}

bool OccupancyGrid::world_to_cell(const Vec2& p_world, int& col, int& row) const {
  const double fx = (p_world.x() - origin_x_m_) * inv_resolution_;
  const double fy = (p_world.y() - origin_y_m_) * inv_resolution_;
  if (!(fx >= 0.0 && fy >= 0.0 && fx < width_ && fy < height_)) return false;
  col = static_cast<int>(fx);
  row = static_cast<int>(fy);
  return true;
}

Vec2 OccupancyGrid::cell_center_in_world(int col, int row) const {
  return {origin_x_m_ + (col + 0.5) * resolution_m_, origin_y_m_ + (row + 0.5) * resolution_m_};
}

LogOdds OccupancyGrid::log_odds(int col, int row) const {
  return cells_[static_cast<std::size_t>(storage_index_of_cell(col, row))];
}

double OccupancyGrid::occupancy_probability(int col, int row) const {
  return probability_from_log_odds(log_odds(col, row));
}

LogOdds OccupancyGrid::log_odds_at(const Vec2& p_world) const {
  const std::int32_t i = storage_index(p_world.x(), p_world.y());
  return i < 0 ? LogOdds{0} : cells_[static_cast<std::size_t>(i)];
}

GridView OccupancyGrid::to_free_probability(cv::Mat& out) const {
  out.create(height_, width_, CV_32F);
  const float* lut = free_lut_.data();
  const int lmin = min_log_odds_;
  const int first_len = width_ - col0_;
  for (int r = 0; r < height_; ++r) {
    int sr = r + row0_;
    if (sr >= height_) sr -= height_;
    const LogOdds* src = cells_.data() + static_cast<std::ptrdiff_t>(sr) * width_;
    float* dst = out.ptr<float>(r);
    const LogOdds* a = src + col0_;
    for (int c = 0; c < first_len; ++c) dst[c] = lut[a[c] - lmin];
    float* dst2 = dst + first_len;
    for (int c = 0; c < col0_; ++c) dst2[c] = lut[src[c] - lmin];
  }
  GridView view;
  view.free_probability = out.ptr<float>(0);
  view.width = width_;
  view.height = height_;
  view.stride = static_cast<std::ptrdiff_t>(out.step1());
  view.resolution_m = resolution_m_;
  view.origin_m = origin_in_world_m();
  return view;
}

void OccupancyGrid::to_occupancy_int8(std::span<std::int8_t> out) const {
  if (out.size() != static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_)) {
    throw std::invalid_argument("to_occupancy_int8: out.size() != width * height");
  }
  const std::int8_t* lut = int8_lut_.data();
  const int lmin = min_log_odds_;
  const int first_len = width_ - col0_;
  for (int r = 0; r < height_; ++r) {
    int sr = r + row0_;
    if (sr >= height_) sr -= height_;
    const LogOdds* src = cells_.data() + static_cast<std::ptrdiff_t>(sr) * width_;
    std::int8_t* dst = out.data() + static_cast<std::ptrdiff_t>(r) * width_;
    const LogOdds* a = src + col0_;
    for (int c = 0; c < first_len; ++c) dst[c] = lut[a[c] - lmin];
    std::int8_t* dst2 = dst + first_len;
    for (int c = 0; c < col0_; ++c) dst2[c] = lut[src[c] - lmin];
  }
}

void OccupancyGrid::stage_segment(const Vec2& a_world, const Vec2& b_world, LogOdds delta) {
  // Continuous logical cell coordinates.
  double x0 = (a_world.x() - origin_x_m_) * inv_resolution_;
  double y0 = (a_world.y() - origin_y_m_) * inv_resolution_;
  const double dx = (b_world.x() - a_world.x()) * inv_resolution_;
  const double dy = (b_world.y() - a_world.y()) * inv_resolution_;
  // Liang-Barsky clip to [0, W) x [0, H).
  double t0 = 0.0, t1 = 1.0;
  const double xmax = width_ - 1e-9, ymax = height_ - 1e-9;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {x0, xmax - x0, y0, ymax - y0};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] < 0.0) return;
    } else {
      const double t = q[i] / p[i];
      if (p[i] < 0.0) {
        if (t > t1) return;
        t0 = std::max(t0, t);
      } else {
        if (t < t0) return;
        t1 = std::min(t1, t);
      }
    }
  }
  if (t0 > t1) return;
  const double xs = x0 + t0 * dx, ys = y0 + t0 * dy;
  const double xe = x0 + t1 * dx, ye = y0 + t1 * dy;
  int c = std::clamp(static_cast<int>(xs), 0, width_ - 1);
  int r = std::clamp(static_cast<int>(ys), 0, height_ - 1);
  const int ce = std::clamp(static_cast<int>(xe), 0, width_ - 1);
  const int re = std::clamp(static_cast<int>(ye), 0, height_ - 1);
  const int step_c = dx > 0 ? 1 : -1;
  const int step_r = dy > 0 ? 1 : -1;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // Parameter (in units of the clipped segment's direction) to the next column / row border.
  const double tdx = dx != 0.0 ? std::abs(1.0 / dx) : kInf;
  const double tdy = dy != 0.0 ? std::abs(1.0 / dy) : kInf;
  double tmx = dx > 0 ? (c + 1 - xs) * tdx : dx < 0 ? (xs - c) * tdx : kInf;
  double tmy = dy > 0 ? (r + 1 - ys) * tdy : dy < 0 ? (ys - r) * tdy : kInf;
  int n = std::abs(ce - c) + std::abs(re - r) + 1;
  while (n-- > 0) {
    stage(storage_index_of_cell(c, r), delta);
    if (tmx < tmy) {
      c += step_c;
      tmx += tdx;
    } else {
      r += step_r;
      tmy += tdy;
    }
    if (c < 0 || r < 0 || c >= width_ || r >= height_) break;
  }
}

int OccupancyGrid::commit() {
  int changed = 0;
  const int lmin = min_log_odds_, lmax = max_log_odds_;
  for (std::int32_t k = 0; k < touched_count_; ++k) {
    const auto i = static_cast<std::size_t>(touched_[static_cast<std::size_t>(k)]);
    const int v = std::clamp(static_cast<int>(cells_[i]) + pending_[i], lmin, lmax);
    if (v != cells_[i]) ++changed;
    cells_[i] = static_cast<LogOdds>(v);
    pending_[i] = 0;
  }
  touched_count_ = 0;
  return changed;
}

}  // namespace pfs
