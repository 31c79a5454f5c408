#include "pfsd/formats/text_lines.hpp"

#include <bzlib.h>
#include <zlib.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "pfsd/formats/input_sink.hpp"

namespace pfsd {

pfs::StampNs stamp_ns_from_seconds(double seconds) {
  // 9.2e9 s is the int64 nanosecond range; stay well inside it.
  if (!std::isfinite(seconds) || std::abs(seconds) > 9.0e9)
    throw std::out_of_range("time stamp out of range");
  return static_cast<pfs::StampNs>(std::llround(seconds * 1e9));
}

class TextLineReader::Source {
 public:
  virtual ~Source() = default;
  /// Up to `size` bytes into `out`; 0 at the end. Throws std::runtime_error on corruption.
  virtual std::size_t read(char* out, std::size_t size) = 0;
};

namespace {

constexpr std::size_t kChunkBytes = 64 * 1024;

using File = std::unique_ptr<std::FILE, int (*)(std::FILE*)>;

class PlainSource final : public TextLineReader::Source {
 public:
  explicit PlainSource(File f) : f_(std::move(f)) {}
  std::size_t read(char* out, std::size_t size) override {
    const std::size_t n = std::fread(out, 1, size, f_.get());
    if (n == 0 && std::ferror(f_.get())) throw std::runtime_error(std::strerror(errno));
    return n;
  }

 private:
  File f_;
};

// zlib's inflate with gzip headers; concatenated members (as `cat a.gz b.gz`) are read on.
class GzipSource final : public TextLineReader::Source {
 public:
  explicit GzipSource(File f) : f_(std::move(f)) {
    if (inflateInit2(&z_, 15 + 32) != Z_OK) throw std::runtime_error("zlib init failed");
  }
  ~GzipSource() override { inflateEnd(&z_); }
  std::size_t read(char* out, std::size_t size) override {
    z_.next_out = reinterpret_cast<Bytef*>(out);
    z_.avail_out = static_cast<uInt>(size);
    while (z_.avail_out == size) {
      if (z_.avail_in == 0) {
        const std::size_t n = std::fread(in_.data(), 1, in_.size(), f_.get());
        if (n == 0) {
          if (std::ferror(f_.get())) throw std::runtime_error(std::strerror(errno));
          if (!ended_) throw std::runtime_error("gzip data ends early (truncated file)");
          break;
        }
        z_.next_in = reinterpret_cast<Bytef*>(in_.data());
        z_.avail_in = static_cast<uInt>(n);
      }
      if (ended_) {  // another member follows
        if (inflateReset(&z_) != Z_OK) throw std::runtime_error("zlib reset failed");
        ended_ = false;
      }
      const int rc = inflate(&z_, Z_NO_FLUSH);
      if (rc == Z_STREAM_END) {
        ended_ = true;
      } else if (rc != Z_OK && rc != Z_BUF_ERROR) {
        throw std::runtime_error(std::string("corrupt gzip data: ") + (z_.msg ? z_.msg : "?"));
      }
    }
    return size - z_.avail_out;
  }

 private:
  File f_;
  z_stream z_{};
  std::array<char, kChunkBytes> in_{};
  bool ended_ = false;
};

// libbz2's stream API; concatenated streams (pbzip2, `cat`) are read on.
class Bzip2Source final : public TextLineReader::Source {
 public:
  explicit Bzip2Source(File f) : f_(std::move(f)) { init(); }
  ~Bzip2Source() override { BZ2_bzDecompressEnd(&bz_); }
  std::size_t read(char* out, std::size_t size) override {
    const auto want = static_cast<unsigned>(std::min<std::size_t>(size, 1u << 30));
    bz_.next_out = out;
    bz_.avail_out = want;
    while (bz_.avail_out == want) {
      if (bz_.avail_in == 0) {
        const std::size_t n = std::fread(in_.data(), 1, in_.size(), f_.get());
        if (n == 0) {
          if (std::ferror(f_.get())) throw std::runtime_error(std::strerror(errno));
          if (!ended_) throw std::runtime_error("bzip2 data ends early (truncated file)");
          break;
        }
        bz_.next_in = in_.data();
        bz_.avail_in = static_cast<unsigned>(n);
      }
      if (ended_) {
        BZ2_bzDecompressEnd(&bz_);
        char* next_in = bz_.next_in;
        const unsigned avail_in = bz_.avail_in;
        init();
        bz_.next_in = next_in;
        bz_.avail_in = avail_in;
        bz_.next_out = out;
        bz_.avail_out = want;
        ended_ = false;
      }
      const int rc = BZ2_bzDecompress(&bz_);
      if (rc == BZ_STREAM_END) {
        ended_ = true;
        if (bz_.avail_out != want) break;  // hand out what this stream ended with
      } else if (rc != BZ_OK) {
        throw std::runtime_error("corrupt bzip2 data (code " + std::to_string(rc) + ")");
      }
    }
    return want - bz_.avail_out;
  }

 private:
  void init() {
    bz_ = bz_stream{};
    if (BZ2_bzDecompressInit(&bz_, 0, 0) != BZ_OK) throw std::runtime_error("bzip2 init failed");
  }
  File f_;
  bz_stream bz_{};
  std::array<char, kChunkBytes> in_{};
  bool ended_ = false;
};

}  // namespace

TextLineReader::TextLineReader(const std::string& path, std::size_t max_line_bytes)
    : path_(path), max_line_bytes_(max_line_bytes) {
  File f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw InputError(path, 0, std::string("cannot open: ") + std::strerror(errno));
  unsigned char magic[3] = {0, 0, 0};
  const std::size_t n = std::fread(magic, 1, 3, f.get());
  std::rewind(f.get());
  try {
    if (n >= 2 && magic[0] == 0x1f && magic[1] == 0x8b) {
      source_ = std::make_unique<GzipSource>(std::move(f));
    } else if (n == 3 && magic[0] == 'B' && magic[1] == 'Z' && magic[2] == 'h') {
      source_ = std::make_unique<Bzip2Source>(std::move(f));
    } else {
      source_ = std::make_unique<PlainSource>(std::move(f));
    }
  } catch (const std::runtime_error& e) {
    throw InputError(path, 0, e.what());
  }
}

TextLineReader::~TextLineReader() = default;

bool TextLineReader::fill() {
  if (eof_) return false;
  if (pos_ > 0) {
    buffer_.erase(0, pos_);
    pos_ = 0;
  }
  const std::size_t old = buffer_.size();
  buffer_.resize(old + kChunkBytes);
  std::size_t n = 0;
  try {
    n = source_->read(buffer_.data() + old, kChunkBytes);
  } catch (const std::runtime_error& e) {
    buffer_.resize(old);
    throw InputError(path_, line_number_ + 1, e.what());
  }
  buffer_.resize(old + n);
  bytes_read_ += n;
  if (n == 0) eof_ = true;
  return n > 0;
}

bool TextLineReader::next(std::string& line) {
  std::size_t searched = pos_;
  for (;;) {
    const std::size_t nl = buffer_.find('\n', searched);
    if (nl != std::string::npos) {
      std::size_t end = nl;
      if (end > pos_ && buffer_[end - 1] == '\r') --end;
      line.assign(buffer_, pos_, end - pos_);
      pos_ = nl + 1;
      ++line_number_;
      return true;
    }
    if (buffer_.size() - pos_ > max_line_bytes_)
      throw InputError(path_, line_number_ + 1,
                       "line longer than " + std::to_string(max_line_bytes_) + " bytes");
    const std::size_t before = pos_;
    searched = buffer_.size();
    if (!fill()) {
      if (buffer_.size() == pos_) return false;
      line.assign(buffer_, pos_, std::string::npos);  // last line without a newline
      pos_ = buffer_.size();
      ++line_number_;
      return true;
    }
    searched -= before - pos_;  // fill() moved the unread bytes to the front
  }
}

}  // namespace pfsd
