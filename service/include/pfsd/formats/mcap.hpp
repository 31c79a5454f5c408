// MCAP (https://mcap.dev, format version 0) writer and reader, written from the public
// specification. Depends on the standard library and libzstd only. docs/mcap.md describes the
// records the writer emits, what the reader tolerates and how truncated files are read.
//
// Writer and Reader are thread-compatible: one thread at a time per object.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#ifndef PFS_VERSION
#define PFS_VERSION "unknown"
#endif

namespace pfsd::mcap {

// The 8 bytes at both ends of a file: 0x89 "MCAP" major version '0' "\r\n".
inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// A malformed file or a failed read/write. what() is "<path>: <what> at offset <offset>: ...".
class McapError : public std::runtime_error {
 public:
  McapError(const std::string& path, std::uint64_t offset, const std::string& what);
  std::uint64_t offset() const { return offset_; }

 private:
  std::uint64_t offset_;
};

// CRC-32 (IEEE 802.3, the zlib one) as MCAP uses it; pass the previous result to continue.
std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc = 0);

struct Header {
  std::string profile;
  std::string library;
};

struct Schema {
  std::uint16_t id = 0;  // never 0 in a valid file
  std::string name;
  std::string encoding;
  std::vector<std::uint8_t> data;
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  // 0: no schema
  std::string topic;
  std::string message_encoding;
  std::map<std::string, std::string> metadata;
};

// An owned message.
struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;
  std::uint64_t publish_time_ns = 0;
  std::vector<std::uint8_t> data;
};

// A message as the reader hands it out: `data` is valid only during the callback.
struct MessageView {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;
  std::uint64_t publish_time_ns = 0;
  std::span<const std::uint8_t> data;

  Message to_message() const {
    return {channel_id, sequence, log_time_ns, publish_time_ns, {data.begin(), data.end()}};
  }
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time_ns = 0;  // 0 when there are no messages
  std::uint64_t message_end_time_ns = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

struct ChunkIndex {
  std::uint64_t message_start_time_ns = 0;
  std::uint64_t message_end_time_ns = 0;
  std::uint64_t chunk_start_offset = 0;  // of the Chunk record, from the start of the file
  std::uint64_t chunk_length = 0;        // of the whole record, opcode and length included
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;  // channel id -> file offset
  std::uint64_t message_index_length = 0;
  std::string compression;  // "zstd" or "" (none)
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
};

struct WriterOptions {
  std::string profile = "ros2";
  std::string library = std::string("pfsd ") + PFS_VERSION;
  // A chunk is closed once its records reach this many uncompressed bytes.
  std::size_t chunk_size = 1024 * 1024;
  int zstd_level = 3;
  bool compress = true;  // false: chunks are stored with compression ""
  // false: DataEnd is followed directly by a Footer with no summary (readers scan linearly).
  bool write_summary = true;
};

// Writes one MCAP file. Layout: magic, Header, then Schema and Channel records in the data section
// as they are added (so they precede every chunk that uses them), Chunks each followed by their
// MessageIndex records, DataEnd, the summary (Schema, Channel, Statistics, ChunkIndex groups, then
// SummaryOffset records), Footer, magic. Every closed chunk is fflush()ed, so a process killed at
// any point leaves a file whose complete chunks the Reader reads.
class Writer {
 public:
  // Creates (truncates) `path` and writes the magic and Header. Throws McapError on I/O failure.
  Writer(const std::string& path, WriterOptions options = {});
  ~Writer();  // close(), errors swallowed (call close() to see them)
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Ids count up from 1. Throw std::logic_error after close(), std::invalid_argument for an
  // unknown schema id (0 means "no schema" and is always accepted), McapError on I/O failure.
  std::uint16_t add_schema(const std::string& name, const std::string& encoding,
                           std::span<const std::uint8_t> data);
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic,
                            const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata = {});

  // Appends a message to the current chunk (std::invalid_argument for an unknown channel).
  void write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
             std::uint64_t publish_time_ns, const std::uint8_t* data, std::size_t size);

  // Writes the current chunk (if it holds anything) and its indexes, then fflush()es.
  void flush_chunk();
  // Flushes the chunk, writes DataEnd, summary, Footer and magic, closes the file. Idempotent.
  void close();
  bool is_open() const;

  // What has been written so far (also what the summary's Statistics record will hold).
  const Statistics& statistics() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct ReaderOptions {
  // false: ignore the summary and scan the data section (as for a file without one).
  bool use_summary = true;
  // Check each chunk's CRC (when it has one, i.e. not 0); a mismatch throws McapError.
  bool verify_crc = true;
  // Largest chunk (compressed or uncompressed) or record the reader will hold in memory.
  std::uint64_t max_chunk_bytes = 256ull * 1024 * 1024;
};

enum class Order {
  kFile,     // as stored
  kLogTime,  // by log time; equal times in file order
};

struct ChunkCrcReport {
  std::size_t verified = 0;  // chunks whose CRC matched
  std::size_t absent = 0;    // chunks stored without a CRC (0), or with verify_crc off
};

// Reads one MCAP file. The constructor checks the magic and Header, then reads the summary through
// the Footer when there is one; otherwise (no summary, no Footer, or use_summary = false) it scans
// the data section record by record, decompressing chunks, up to DataEnd or the end of the file.
// A file that ends inside a record (a killed writer) is not an error: everything before that
// record is read and truncated() is true. Anything else malformed throws McapError naming the
// offset. Unknown opcodes and records the reader does not need are skipped.
class Reader {
 public:
  explicit Reader(const std::string& path, ReaderOptions options = {});
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  const Header& header() const;
  const std::map<std::uint16_t, Schema>& schemas() const;
  const std::map<std::uint16_t, Channel>& channels() const;
  // From the summary's Statistics record, or counted by the scan; empty when the summary was
  // used and has no Statistics record.
  const std::optional<Statistics>& statistics() const;
  // From the summary; empty when the file was scanned.
  const std::vector<ChunkIndex>& chunk_indexes() const;

  bool used_summary() const;  // true: messages are found through ChunkIndex records
  bool truncated() const;
  // Why the file counts as truncated and where, "" when it is not.
  const std::string& truncation() const;
  // Chunk CRCs checked so far (by the scan and by for_each_message).
  ChunkCrcReport chunk_crcs() const;

  // Calls `fn` for every message, in the given order, until it returns false. Throws McapError
  // on a malformed chunk or record.
  void for_each_message(const std::function<bool(const MessageView&)>& fn,
                        Order order = Order::kFile);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pfsd::mcap
