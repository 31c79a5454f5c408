// Bit-level helpers of the V2V codec (private to core/src/v2v): CRC-16, MSB-first bit writer,
// counter and bounds-checked reader, Rice codes with an escape, and the LOCO-I style adaptive
// Rice parameter. The writer and the counter share one interface so the encoder computes the
// exact size of a candidate with the very code that later writes it.
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>

namespace pfs::v2v_detail {

// CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection): detects every 1-, 2- and 3-bit
// error and every burst up to 16 bits in frames of this size.
constexpr std::array<std::uint16_t, 256> make_crc_table() {
  std::array<std::uint16_t, 256> t{};
  for (unsigned i = 0; i < 256; ++i) {
    unsigned c = i << 8;
    for (int b = 0; b < 8; ++b) c = (c & 0x8000u) ? ((c << 1) ^ 0x1021u) : (c << 1);
    t[i] = static_cast<std::uint16_t>(c & 0xFFFFu);
  }
  return t;
}
inline constexpr std::array<std::uint16_t, 256> kCrcTable = make_crc_table();

inline std::uint16_t crc16(std::span<const std::uint8_t> bytes) {
  unsigned crc = 0xFFFFu;
  for (const std::uint8_t b : bytes) crc = ((crc << 8) ^ kCrcTable[((crc >> 8) ^ b) & 0xFFu]) & 0xFFFFu;
  return static_cast<std::uint16_t>(crc);
}

/// Counts bits instead of writing them (size of a candidate encoding).
class BitCounter {
 public:
  void put(std::uint64_t /*value*/, int n) { bits_ += static_cast<std::size_t>(n); }
  std::size_t bits() const { return bits_; }

 private:
  std::size_t bits_ = 0;
};

/// Writes the low `n` bits of a value, most significant first, into a zeroed buffer that the
/// caller sized from a BitCounter run (so it never overflows; a guard keeps it safe anyway).
class BitWriter {
 public:
  explicit BitWriter(std::span<std::uint8_t> buf) : buf_(buf) {}
  void put(std::uint64_t value, int n) {
    for (int i = n - 1; i >= 0; --i) {
      if ((pos_ >> 3) >= buf_.size()) return;
      if ((value >> i) & 1u) buf_[pos_ >> 3] |= static_cast<std::uint8_t>(0x80u >> (pos_ & 7u));
      ++pos_;
    }
  }
  std::size_t bits() const { return pos_; }

 private:
  std::span<std::uint8_t> buf_;
  std::size_t pos_ = 0;
};

/// Reads bits MSB first; every read is bounds-checked and a failed read leaves the reader failed
/// (so a caller may check once after a group of reads).
class BitReader {
 public:
  explicit BitReader(std::span<const std::uint8_t> buf) : buf_(buf), limit_(buf.size() * 8) {}
  /// n in [0, 64].
  bool get(int n, std::uint64_t& value) {
    value = 0;
    if (failed_ || n < 0 || n > 64 || static_cast<std::size_t>(n) > limit_ - pos_) {
      failed_ = true;
      return false;
    }
    for (int i = 0; i < n; ++i) {
      const unsigned bit = (buf_[pos_ >> 3] >> (7u - (pos_ & 7u))) & 1u;
      value = (value << 1) | bit;
      ++pos_;
    }
    return true;
  }
  bool get_bit(unsigned& bit) {
    std::uint64_t v = 0;
    const bool ok = get(1, v);
    bit = static_cast<unsigned>(v);
    return ok;
  }
  bool failed() const { return failed_; }
  std::size_t remaining() const { return limit_ - pos_; }

 private:
  std::span<const std::uint8_t> buf_;
  std::size_t limit_;
  std::size_t pos_ = 0;
  bool failed_ = false;
};

/// Number of significant bits (std::bit_width returns the argument's type in libstdc++ 12).
inline int bit_len(std::uint64_t u) { return static_cast<int>(std::bit_width(u)); }

inline std::uint64_t zigzag(std::int64_t v) {
  return (static_cast<std::uint64_t>(v) << 1) ^ static_cast<std::uint64_t>(v >> 63);
}
inline std::int64_t unzigzag(std::uint64_t u) {
  return static_cast<std::int64_t>((u >> 1) ^ (~(u & 1u) + 1u));
}

/// Rice code with an Elias-gamma escape: the quotient q = u >> k in unary (ones closed by a
/// zero) while q < kUnaryLimit, else kUnaryLimit ones and q - kUnaryLimit as an order-0
/// exponential-Golomb number; then the k low bits. Small values cost what a Rice code costs, and
/// an outlier (a corner of the boundary) costs O(log u) instead of O(u): the residuals here are
/// heavy-tailed. Every code word is bounded, so are the decoder's loops.
inline constexpr int kUnaryLimit = 2;
inline constexpr int kMaxGammaZeros = 40;  ///< decoder bound on the escape's leading zeros
inline constexpr int kMaxValueBits = 62;   ///< decoder bound: values stay < 2^62
inline constexpr int kMaxRiceK = 31;

inline std::size_t rice_bits(std::uint64_t u, int k) {
  const std::uint64_t q = u >> k;
  if (q < static_cast<std::uint64_t>(kUnaryLimit))
    return static_cast<std::size_t>(q) + 1 + static_cast<std::size_t>(k);
  const int len = bit_len(q - kUnaryLimit + 1);
  return static_cast<std::size_t>(kUnaryLimit + 2 * len - 1 + k);
}

template <class Sink>
void put_rice(Sink& s, std::uint64_t u, int k) {
  const std::uint64_t q = u >> k;
  if (q < static_cast<std::uint64_t>(kUnaryLimit)) {
    const int qi = static_cast<int>(q);
    s.put(((std::uint64_t{1} << qi) - 1u) << 1, qi + 1);
  } else {
    const std::uint64_t g = q - kUnaryLimit + 1;
    const int len = bit_len(g);
    s.put((std::uint64_t{1} << kUnaryLimit) - 1u, kUnaryLimit);
    s.put(0, len - 1);
    s.put(g, len);
  }
  s.put(u & ((std::uint64_t{1} << k) - 1u), k);
}

/// Decodes a code word of put_rice; false on truncation or on a value beyond 2^62.
inline bool get_rice(BitReader& r, int k, std::uint64_t& u) {
  u = 0;
  int q = 0;
  unsigned bit = 0;
  while (q < kUnaryLimit) {
    if (!r.get_bit(bit)) return false;
    if (bit == 0) break;
    ++q;
  }
  std::uint64_t quotient = static_cast<std::uint64_t>(q);
  if (q == kUnaryLimit) {
    int zeros = 0;
    for (;;) {
      if (!r.get_bit(bit)) return false;
      if (bit == 1) break;
      if (++zeros > kMaxGammaZeros) return false;
    }
    std::uint64_t rest = 0;
    if (!r.get(zeros, rest)) return false;
    const std::uint64_t g = (std::uint64_t{1} << zeros) | rest;
    quotient = g - 1 + kUnaryLimit;
  }
  if (bit_len(quotient) + k > kMaxValueBits) return false;
  std::uint64_t low = 0;
  if (!r.get(k, low)) return false;
  u = (quotient << k) | low;
  return true;
}

/// Adaptive Rice parameter (LOCO-I / JPEG-LS): k is the smallest value with N * 2^k >= A, where
/// A sums the recent magnitudes and N counts them; both are halved when N reaches `n_max`, so the
/// parameter follows local statistics (a straight run, then a corner).
class AdaptiveK {
 public:
  /// Outliers (a corner of the boundary) count at most `outlier_cap` times the current mean
  /// plus `outlier_add`, so one corner does not inflate k for the straight run after it.
  AdaptiveK(int k0, std::uint32_t n_max, std::uint64_t outlier_cap, std::uint64_t outlier_add)
      : a_(std::uint64_t{1} << k0), n_max_(n_max), cap_(outlier_cap), add_(outlier_add) {}
  int k() const {
    const std::uint64_t ratio = (a_ - 1u) / n_;  // ceil(A/N) - 1, A >= 1
    const int k = bit_len(ratio);
    return k > kMaxRiceK ? kMaxRiceK : k;
  }
  void update(std::uint64_t u) {
    const std::uint64_t limit = cap_ * (a_ / n_) + add_;
    a_ += u < limit ? u : limit;
    ++n_;
    if (n_ >= n_max_) {
      a_ = (a_ + 1u) >> 1;
      n_ >>= 1;
    }
    if (a_ == 0) a_ = 1;
  }

 private:
  std::uint64_t a_;
  std::uint64_t n_ = 1;
  std::uint64_t n_max_;
  std::uint64_t cap_;
  std::uint64_t add_;
};

}  // namespace pfs::v2v_detail
