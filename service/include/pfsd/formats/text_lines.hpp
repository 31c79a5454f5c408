// Line-by-line reading of a text file that may be compressed: plain, gzip (.gz) or bzip2 (.bz2),
// told apart by the file's first bytes, not its name.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

namespace pfsd {

/// Thread-compatible. Throws pfsd::InputError naming the file (and line) when the file cannot be
/// opened, is corrupt, or holds a line longer than max_line_bytes.
class TextLineReader {
 public:
  static constexpr std::size_t kDefaultMaxLineBytes = 1 << 20;

  explicit TextLineReader(const std::string& path,
                          std::size_t max_line_bytes = kDefaultMaxLineBytes);
  ~TextLineReader();
  TextLineReader(const TextLineReader&) = delete;
  TextLineReader& operator=(const TextLineReader&) = delete;

  /// The next line without its end ("\n" or "\r\n"); false at the end of the file.
  bool next(std::string& line);
  /// 1-based number of the line next() returned last (0 before the first).
  std::size_t line_number() const { return line_number_; }
  const std::string& path() const { return path_; }
  /// Decompressed bytes read so far (for progress).
  std::size_t bytes_read() const { return bytes_read_; }

  class Source;  ///< a byte stream (plain, gzip or bzip2)

 private:
  bool fill();

  std::string path_;
  std::size_t max_line_bytes_;
  std::unique_ptr<Source> source_;
  std::string buffer_;
  std::size_t pos_ = 0;
  bool eof_ = false;
  std::size_t line_number_ = 0;
  std::size_t bytes_read_ = 0;
};

}  // namespace pfsd
