#include "bitgrid.hpp"

#include <algorithm>
#include <cmath>

namespace pfs::extract_detail {

using u64 = std::uint64_t;

void BitGrid::resize(int w, int h) {
  width = w;
  height = h;
  words = (w + 63) / 64;
  const std::size_t n = static_cast<std::size_t>(words) * static_cast<std::size_t>(h);
  if (data.size() != n) data.assign(n, 0);
}

void BitGrid::clear() { std::fill(data.begin(), data.end(), u64{0}); }

u64 BitGrid::last_word_mask() const {
  const int r = width & 63;
  return r == 0 ? ~u64{0} : (u64{1} << r) - 1;
}

void Disc::build(double radius_cells) {
  const int r = static_cast<int>(std::floor(radius_cells + 1e-9));
  half_width.assign(static_cast<std::size_t>(r + 1), 0);
  for (int dy = 0; dy <= r; ++dy) {
    half_width[static_cast<std::size_t>(dy)] =
        static_cast<int>(std::floor(std::sqrt(std::max(0.0, radius_cells * radius_cells - dy * dy)) + 1e-9));
  }
}

void MorphScratch::reserve(int words, int height, int max_radius, int median_kernel) {
  const std::size_t w = static_cast<std::size_t>(words);
  const std::size_t h = static_cast<std::size_t>(height);
  ladder.assign(w * 17, 0);  // doubling levels for chords up to 2^16 cells
  chords.assign(w * h * static_cast<std::size_t>(max_radius + 1), 0);
  tmp.assign(w * 8, 0);
  const int kplanes = median_kernel <= 3 ? 2 : 3;
  planes.assign(w * h * static_cast<std::size_t>(kplanes), 0);
}

void shift_down(const u64* src, u64* dst, int words, int s) {
  const int q = s >> 6, b = s & 63;
  for (int i = 0; i < words; ++i) {
    const int j = i + q;
    const u64 lo = j < words ? src[j] : 0;
    const u64 hi = j + 1 < words ? src[j + 1] : 0;
    dst[i] = b == 0 ? lo : (lo >> b) | (hi << (64 - b));
  }
}

void shift_up(const u64* src, u64* dst, int words, int s) {
  const int q = s >> 6, b = s & 63;
  for (int i = words - 1; i >= 0; --i) {
    const int j = i - q;
    const u64 hi = j >= 0 ? src[j] : 0;
    const u64 lo = j - 1 >= 0 ? src[j - 1] : 0;
    dst[i] = b == 0 ? hi : (hi << b) | (lo >> (64 - b));
  }
}

namespace {

inline bool bit(const u64* row, int x) { return (row[x >> 6] >> (x & 63)) & 1u; }
inline void put(u64* row, int x, bool v) {
  const u64 m = u64{1} << (x & 63);
  row[x >> 6] = v ? (row[x >> 6] | m) : (row[x >> 6] & ~m);
}

// Adds a multi-bit number (planes a[0..na)) to the bit-sliced counter c[0..nc).
inline void add_planes(u64* c, int nc, const u64* a, int na) {
  for (int b = 0; b < na; ++b) {
    u64 carry = a[b];
    for (int j = b; j < nc && carry; ++j) {
      const u64 t = c[j] & carry;
      c[j] ^= carry;
      carry = t;
    }
  }
}

// Bit-sliced c >= t.
inline u64 greater_equal(const u64* c, int nc, int t) {
  u64 gt = 0, eq = ~u64{0};
  for (int j = nc - 1; j >= 0; --j) {
    if ((t >> j) & 1) {
      eq &= c[j];
    } else {
      gt |= eq & c[j];
      eq &= ~c[j];
    }
  }
  return gt | eq;
}

// Horizontal AND (erode) or OR (dilate) over a centred window of half-width w, for every chord
// width of the disc, from one source row: out[k] = row combined over [x - hw_k, x + hw_k].
void chords_of_row(const u64* row, int words, int width, const Disc& disc, bool erode_op,
                   u64* ladder, u64* tmp, u64* out_rows, std::size_t out_stride) {
  // ladder level l holds the combine of run length 2^l starting at x (bits x..x+2^l-1).
  const int r = disc.radius();
  const int max_len = 2 * disc.half_width[0] + 1;
  int levels = 1;
  while ((1 << levels) <= max_len) ++levels;
  std::copy(row, row + words, ladder);
  for (int l = 1; l < levels; ++l) {
    u64* prev = ladder + static_cast<std::ptrdiff_t>(l - 1) * words;
    u64* cur = ladder + static_cast<std::ptrdiff_t>(l) * words;
    shift_down(prev, tmp, words, 1 << (l - 1));
    for (int i = 0; i < words; ++i) cur[i] = erode_op ? (prev[i] & tmp[i]) : (prev[i] | tmp[i]);
  }
  const u64 last_mask = (width & 63) == 0 ? ~u64{0} : (u64{1} << (width & 63)) - 1;
  int prev_hw = -1;
  for (int dy = 0; dy <= r; ++dy) {
    const int hw = disc.half_width[static_cast<std::size_t>(dy)];
    u64* dst = out_rows + static_cast<std::size_t>(dy) * out_stride;
    if (hw == prev_hw) {
      std::copy(dst - out_stride, dst - out_stride + words, dst);
      continue;
    }
    prev_hw = hw;
    const int len = 2 * hw + 1;
    int l = 0;
    while ((2 << l) <= len) ++l;  // 2^l <= len < 2^(l+1)
    const u64* base = ladder + static_cast<std::ptrdiff_t>(l) * words;
    shift_down(base, tmp, words, len - (1 << l));
    for (int i = 0; i < words; ++i) tmp[i] = erode_op ? (base[i] & tmp[i]) : (base[i] | tmp[i]);
    // tmp bit x covers x..x+len-1; centre it: bit x covers x-hw..x+hw.
    if (erode_op) {
      shift_up(tmp, dst, words, hw);
    } else {
      // For the OR, cells left of 0 are empty anyway; run starting at x-hw may start below 0:
      // combine the shifted-up window with the clipped head explicitly.
      shift_up(tmp, dst, words, hw);
      // Head cells x < hw: window [0, x+hw]; covered by ladder combine of [0, x+hw]: the shifted
      // tmp lost runs starting at negative x. Recompute them bit by bit (at most hw cells).
      bool v = false;
      for (int k = 0; k < hw && k < width; ++k) v = v || bit(row, k);
      for (int x = 0; x < hw && x < width; ++x) {
        if (x + hw < width) v = v || bit(row, x + hw);
        put(dst, x, v);
      }
    }
    dst[words - 1] &= last_mask;
  }
}

}  // namespace

void majority_filter(const BitGrid& src, int kernel, BitGrid& dst, MorphScratch& scratch) {
  const int words = src.words, w = src.width, h = src.height;
  const int half = kernel / 2;
  if (kernel <= 1) {
    std::copy(src.data.begin(), src.data.end(), dst.data.begin());
    return;
  }
  const int np = kernel <= 3 ? 2 : 3;  // bits of a horizontal count 0..kernel
  u64* planes = scratch.planes.data();
  u64* tmp = scratch.tmp.data();
  const std::size_t row_stride = static_cast<std::size_t>(words) * static_cast<std::size_t>(np);
  const u64 last_mask = src.last_word_mask();
  const bool first_bit_of_last = true;
  (void)first_bit_of_last;
  // Horizontal counts with replicated edges.
  for (int y = 0; y < h; ++y) {
    const u64* row = src.row(y);
    u64* pl = planes + static_cast<std::size_t>(y) * row_stride;
    std::fill(pl, pl + row_stride, u64{0});
    const bool left_v = bit(row, 0), right_v = bit(row, w - 1);
    for (int dx = -half; dx <= half; ++dx) {
      if (dx == 0) {
        std::copy(row, row + words, tmp);
      } else if (dx > 0) {
        shift_down(row, tmp, words, dx);
        for (int k = 0; k < dx && k < w; ++k) put(tmp, w - 1 - k, right_v);
      } else {
        shift_up(row, tmp, words, -dx);
        tmp[words - 1] &= last_mask;
        for (int k = 0; k < -dx && k < w; ++k) put(tmp, k, left_v);
      }
      for (int i = 0; i < words; ++i) {
        u64 carry = tmp[i];
        for (int j = 0; j < np && carry; ++j) {
          u64& c = pl[static_cast<std::size_t>(j) * static_cast<std::size_t>(words) +
                      static_cast<std::size_t>(i)];
          const u64 t = c & carry;
          c ^= carry;
          carry = t;
        }
      }
    }
  }
  const int need = (kernel * kernel + 1) / 2;
  for (int y = 0; y < h; ++y) {
    u64* out = dst.row(y);
    for (int i = 0; i < words; ++i) {
      u64 c[5] = {0, 0, 0, 0, 0};
      for (int dy = -half; dy <= half; ++dy) {
        const int sy = std::clamp(y + dy, 0, h - 1);
        const u64* pl = planes + static_cast<std::size_t>(sy) * row_stride;
        u64 a[3];
        for (int j = 0; j < np; ++j) {
          a[j] = pl[static_cast<std::size_t>(j) * static_cast<std::size_t>(words) +
                    static_cast<std::size_t>(i)];
        }
        add_planes(c, 5, a, np);
      }
      out[i] = greater_equal(c, 5, need);
    }
    out[words - 1] &= last_mask;
  }
}

void erode(const BitGrid& src, const Disc& disc, BitGrid& dst, MorphScratch& scratch) {
  const int words = src.words, h = src.height, r = disc.radius();
  const std::size_t rw = static_cast<std::size_t>(words);
  // chords layout: [y][dy][word]
  const std::size_t per_row = rw * static_cast<std::size_t>(r + 1);
  for (int y = 0; y < h; ++y) {
    chords_of_row(src.row(y), words, src.width, disc, true, scratch.ladder.data(),
                  scratch.tmp.data(), scratch.chords.data() + static_cast<std::size_t>(y) * per_row,
                  rw);
  }
  for (int y = 0; y < h; ++y) {
    u64* out = dst.row(y);
    if (y - r < 0 || y + r >= h) {  // the disc reaches outside the grid: nothing survives
      std::fill(out, out + words, u64{0});
      continue;
    }
    const u64* c0 = scratch.chords.data() + static_cast<std::size_t>(y) * per_row;
    std::copy(c0, c0 + words, out);
    for (int dy = 1; dy <= r; ++dy) {
      const u64* up = scratch.chords.data() + static_cast<std::size_t>(y + dy) * per_row +
                      static_cast<std::size_t>(dy) * rw;
      const u64* dn = scratch.chords.data() + static_cast<std::size_t>(y - dy) * per_row +
                      static_cast<std::size_t>(dy) * rw;
      for (int i = 0; i < words; ++i) out[i] &= up[i] & dn[i];
    }
  }
}

void dilate(const BitGrid& src, const Disc& disc, int y0, int y1, BitGrid& dst,
            MorphScratch& scratch) {
  const int words = src.words, h = src.height, r = disc.radius();
  const std::size_t rw = static_cast<std::size_t>(words);
  const std::size_t per_row = rw * static_cast<std::size_t>(r + 1);
  y0 = std::max(0, y0);
  y1 = std::min(h, y1);
  const int s0 = std::max(0, y0 - r), s1 = std::min(h, y1 + r);
  for (int y = s0; y < s1; ++y) {
    chords_of_row(src.row(y), words, src.width, disc, false, scratch.ladder.data(),
                  scratch.tmp.data(), scratch.chords.data() + static_cast<std::size_t>(y) * per_row,
                  rw);
  }
  for (int y = 0; y < h; ++y) {
    u64* out = dst.row(y);
    std::fill(out, out + words, u64{0});
    if (y < y0 || y >= y1) continue;
    for (int dy = -r; dy <= r; ++dy) {
      const int sy = y + dy;
      if (sy < s0 || sy >= s1) continue;
      const int ady = dy < 0 ? -dy : dy;
      const u64* c = scratch.chords.data() + static_cast<std::size_t>(sy) * per_row +
                     static_cast<std::size_t>(ady) * rw;
      for (int i = 0; i < words; ++i) out[i] |= c[i];
    }
  }
}

std::size_t flood_stack_capacity(int width, int height) {
  return 4 * static_cast<std::size_t>(width + 2) * static_cast<std::size_t>(height + 2) + 16;
}

int run_left(const u64* row, int x) {
  int wi = x >> 6;
  const int b = x & 63;
  // zeros at or below x in this word
  u64 z = ~row[wi] & (b == 63 ? ~u64{0} : ((u64{1} << (b + 1)) - 1));
  while (true) {
    if (z) return wi * 64 + (63 - __builtin_clzll(z)) + 1;
    if (wi == 0) return 0;
    --wi;
    z = ~row[wi];
  }
}

int run_right(const u64* row, int x, int width) {
  int wi = x >> 6;
  const int b = x & 63;
  const int words = (width + 63) / 64;
  u64 z = ~row[wi] & (~u64{0} << b);
  while (true) {
    if (z) {
      const int r = wi * 64 + __builtin_ctzll(z) - 1;
      return r < width - 1 ? r : width - 1;
    }
    if (wi == words - 1) return width - 1;
    ++wi;
    z = ~row[wi];
  }
}

void set_run(u64* row, int x0, int x1) {
  const int w0 = x0 >> 6, w1 = x1 >> 6;
  for (int wi = w0; wi <= w1; ++wi) {
    u64 m = ~u64{0};
    if (wi == w0) m &= ~u64{0} << (x0 & 63);
    if (wi == w1 && (x1 & 63) != 63) m &= (u64{1} << ((x1 & 63) + 1)) - 1;
    row[wi] |= m;
  }
}

}  // namespace pfs::extract_detail
