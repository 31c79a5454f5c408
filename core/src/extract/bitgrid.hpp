// Bit-packed binary images and the morphology the extractor needs on them. One bit per cell,
// 64 cells per word, so a 500-cell row is 8 words: thresholding, the median (a majority vote on
// bits), erosion and dilation with a disc all run on whole words. Bits at x >= width are kept
// zero (an invariant every operation maintains).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace pfs::extract_detail {

struct BitGrid {
  int width = 0;
  int height = 0;
  int words = 0;  ///< words per row
  std::vector<std::uint64_t> data;

  void resize(int w, int h);  ///< allocates only when the size changes; content is undefined
  void clear();
  std::uint64_t* row(int y) { return data.data() + static_cast<std::ptrdiff_t>(y) * words; }
  const std::uint64_t* row(int y) const {
    return data.data() + static_cast<std::ptrdiff_t>(y) * words;
  }
  bool get(int x, int y) const {
    return (row(y)[x >> 6] >> (x & 63)) & 1u;
  }
  void set(int x, int y) { row(y)[x >> 6] |= std::uint64_t{1} << (x & 63); }
  void reset(int x, int y) { row(y)[x >> 6] &= ~(std::uint64_t{1} << (x & 63)); }
  std::uint64_t last_word_mask() const;
};

/// Half-widths of the chords of a disc of radius `radius_cells`: a cell (dx, dy) is in the disc
/// when |dx| <= half_width[|dy|]; dy runs over 0..radius().
struct Disc {
  std::vector<int> half_width;
  void build(double radius_cells);
  int radius() const { return static_cast<int>(half_width.size()) - 1; }
};

/// Scratch buffers for the morphology, sized once per grid size.
struct MorphScratch {
  std::vector<std::uint64_t> ladder;  ///< doubling ladder of one row
  std::vector<std::uint64_t> chords;  ///< per distinct chord width: eroded/dilated rows
  std::vector<std::uint64_t> tmp;
  std::vector<std::uint64_t> planes;  ///< majority filter: per-row horizontal counts
  void reserve(int words, int height, int max_radius, int median_kernel);
};

/// dst bit x = src bit x + s (s >= 0), zero-filled from above.
void shift_down(const std::uint64_t* src, std::uint64_t* dst, int words, int s);
/// dst bit x = src bit x - s (s >= 0), zero-filled from below; bits >= width must be masked.
void shift_up(const std::uint64_t* src, std::uint64_t* dst, int words, int s);

/// Median of a kernel x kernel window (odd kernel) on a binary image = majority vote. Borders
/// replicate the edge cells, like cv::medianBlur.
void majority_filter(const BitGrid& src, int kernel, BitGrid& dst, MorphScratch& scratch);

/// Erosion by the disc; cells outside the grid count as not set. Rows [y0, y1) only, others of
/// dst are cleared.
void erode(const BitGrid& src, const Disc& disc, BitGrid& dst, MorphScratch& scratch);

/// Dilation by the disc, computed for output rows [y0, y1) (rows outside are cleared) and
/// reading source rows [y0 - r, y1 + r) only.
void dilate(const BitGrid& src, const Disc& disc, int y0, int y1, BitGrid& dst,
            MorphScratch& scratch);

/// Bounding box and size of a flood-filled region.
struct FillStats {
  long long area = 0;
  int x_min = 0, x_max = -1, y_min = 0, y_max = -1;
};

/// Scanline flood fill of the set bits of `mask` reachable from (x, y), written into `out`
/// (which must not already contain those cells). eight = 8-connectivity, else 4. `on_run(y, x0,
/// x1)` is called for every filled run (inclusive). `stack` must have capacity for the fill
/// (see flood_stack_capacity); it is never grown.
struct Seed {
  int x, y;
};
std::size_t flood_stack_capacity(int width, int height);

template <class OnRun>
FillStats flood_fill(const BitGrid& mask, int x, int y, bool eight, BitGrid& out,
                     std::vector<Seed>& stack, OnRun&& on_run);

// ---- implementation of the template -----------------------------------------------------------

int run_left(const std::uint64_t* row, int x);              ///< first x' <= x of the run
int run_right(const std::uint64_t* row, int x, int width);  ///< last x' >= x of the run
void set_run(std::uint64_t* row, int x0, int x1);

template <class OnRun>
FillStats flood_fill(const BitGrid& mask, int x, int y, bool eight, BitGrid& out,
                     std::vector<Seed>& stack, OnRun&& on_run) {
  FillStats st;
  st.x_min = mask.width;
  st.y_min = mask.height;
  stack.clear();
  stack.push_back({x, y});
  const int words = mask.words;
  while (!stack.empty()) {
    const Seed s = stack.back();
    stack.pop_back();
    if (out.get(s.x, s.y) || !mask.get(s.x, s.y)) continue;
    const std::uint64_t* mrow = mask.row(s.y);
    const int x0 = run_left(mrow, s.x);
    const int x1 = run_right(mrow, s.x, mask.width);
    set_run(out.row(s.y), x0, x1);
    on_run(s.y, x0, x1);
    st.area += x1 - x0 + 1;
    if (x0 < st.x_min) st.x_min = x0;
    if (x1 > st.x_max) st.x_max = x1;
    if (s.y < st.y_min) st.y_min = s.y;
    if (s.y > st.y_max) st.y_max = s.y;
    const int a = eight ? (x0 > 0 ? x0 - 1 : 0) : x0;
    const int b = eight ? (x1 + 1 < mask.width ? x1 + 1 : x1) : x1;
    for (int ny = s.y - 1; ny <= s.y + 1; ny += 2) {
      if (ny < 0 || ny >= mask.height) continue;
      const std::uint64_t* m = mask.row(ny);
      const std::uint64_t* o = out.row(ny);
      std::uint64_t carry = 0;
      for (int wi = a >> 6; wi <= (b >> 6) && wi < words; ++wi) {
        std::uint64_t v = m[wi] & ~o[wi];
        if (wi == (a >> 6)) v &= ~std::uint64_t{0} << (a & 63);
        if (wi == (b >> 6) && (b & 63) != 63) v &= (std::uint64_t{1} << ((b & 63) + 1)) - 1;
        std::uint64_t starts = v & ~((v << 1) | carry);
        carry = v >> 63;
        while (starts) {
          const int bit = __builtin_ctzll(starts);
          starts &= starts - 1;
          stack.push_back({wi * 64 + bit, ny});
        }
      }
    }
  }
  return st;
}

}  // namespace pfs::extract_detail
