// MCAP writer and reader; the format is in the public specification
// (https://mcap.dev/spec), the choices made here in docs/mcap.md.
#include "pfsd/formats/mcap.hpp"

#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <queue>
#include <utility>

namespace pfsd::mcap {

namespace {

// Opcode and content length in front of every record.
constexpr std::uint64_t kRecordPrefix = 1 + 8;
// Footer content: summary_start, summary_offset_start (uint64 each), summary_crc (uint32).
constexpr std::uint64_t kFooterContent = 8 + 8 + 4;
constexpr std::uint64_t kFooterRecord = kRecordPrefix + kFooterContent;
// Message record content before the data: channel id, sequence, log time, publish time.
constexpr std::uint64_t kMessageFixed = 2 + 4 + 8 + 8;

// The table is built once, at first use (slicing by 8: a few GB/s, so the CRCs stay cheap).
struct CrcTables {
  std::uint32_t t[8][256];
  CrcTables() {
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[0][i] = c;
    }
    for (std::uint32_t i = 0; i < 256; ++i)
      for (int s = 1; s < 8; ++s) t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xFFu];
  }
};

const CrcTables& crc_tables() {
  static const CrcTables tables;
  return tables;
}

// ---- little-endian encoding ------------------------------------------------------------------

void put_u8(std::vector<std::uint8_t>& b, std::uint8_t v) { b.push_back(v); }
void put_u16(std::vector<std::uint8_t>& b, std::uint16_t v) {
  b.push_back(static_cast<std::uint8_t>(v));
  b.push_back(static_cast<std::uint8_t>(v >> 8));
}
void put_u32(std::vector<std::uint8_t>& b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put_u64(std::vector<std::uint8_t>& b, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void patch_u64(std::vector<std::uint8_t>& b, std::size_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void patch_u32(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_bytes(std::vector<std::uint8_t>& b, const std::uint8_t* p, std::size_t n) {
  if (n > 0) b.insert(b.end(), p, p + n);
}
void put_string(std::vector<std::uint8_t>& b, const std::string& s) {
  if (s.size() > UINT32_MAX) throw std::invalid_argument("mcap: string longer than 4 GiB");
  put_u32(b, static_cast<std::uint32_t>(s.size()));
  put_bytes(b, reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
}
// Map and Array fields: a uint32 byte length in front of the entries.
std::size_t begin_sized(std::vector<std::uint8_t>& b) {
  put_u32(b, 0);
  return b.size();
}
void end_sized(std::vector<std::uint8_t>& b, std::size_t start) {
  patch_u32(b, start - 4, static_cast<std::uint32_t>(b.size() - start));
}
void put_string_map(std::vector<std::uint8_t>& b, const std::map<std::string, std::string>& m) {
  const std::size_t start = begin_sized(b);
  for (const auto& [k, v] : m) {
    put_string(b, k);
    put_string(b, v);
  }
  end_sized(b, start);
}
void put_u16_u64_map(std::vector<std::uint8_t>& b,
                     const std::map<std::uint16_t, std::uint64_t>& m) {
  const std::size_t start = begin_sized(b);
  for (const auto& [k, v] : m) {
    put_u16(b, k);
    put_u64(b, v);
  }
  end_sized(b, start);
}
// A record: opcode, then its length, patched by end_record once the content is written.
std::size_t begin_record(std::vector<std::uint8_t>& b, Opcode op) {
  put_u8(b, static_cast<std::uint8_t>(op));
  put_u64(b, 0);
  return b.size();
}
void end_record(std::vector<std::uint8_t>& b, std::size_t start) {
  patch_u64(b, start - 8, b.size() - start);
}

void put_schema(std::vector<std::uint8_t>& b, const Schema& s) {
  const std::size_t r = begin_record(b, Opcode::kSchema);
  put_u16(b, s.id);
  put_string(b, s.name);
  put_string(b, s.encoding);
  if (s.data.size() > UINT32_MAX) throw std::invalid_argument("mcap: schema larger than 4 GiB");
  put_u32(b, static_cast<std::uint32_t>(s.data.size()));
  put_bytes(b, s.data.data(), s.data.size());
  end_record(b, r);
}
void put_channel(std::vector<std::uint8_t>& b, const Channel& c) {
  const std::size_t r = begin_record(b, Opcode::kChannel);
  put_u16(b, c.id);
  put_u16(b, c.schema_id);
  put_string(b, c.topic);
  put_string(b, c.message_encoding);
  put_string_map(b, c.metadata);
  end_record(b, r);
}

// ---- decoding ----------------------------------------------------------------------------------

std::uint64_t get_le(const std::uint8_t* p, int n) {
  std::uint64_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

// Reads fields out of one record's content. Every read checks the bytes left, so a length in the
// file can never make it read outside the content. `where` names the record for error messages.
class Cursor {
 public:
  Cursor(std::span<const std::uint8_t> data, const std::string& path, std::uint64_t file_offset,
         std::string where)
      : data_(data), path_(path), offset_(file_offset), where_(std::move(where)) {}

  std::uint8_t u8() { return static_cast<std::uint8_t>(get_le(take(1, "uint8"), 1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(get_le(take(2, "uint16"), 2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(get_le(take(4, "uint32"), 4)); }
  std::uint64_t u64() { return get_le(take(8, "uint64"), 8); }
  std::string string() {
    const std::uint32_t n = u32();
    const std::uint8_t* p = take(n, "string");
    if (n == 0) return {};
    return std::string(reinterpret_cast<const char*>(p), n);
  }
  std::span<const std::uint8_t> bytes(std::uint64_t n, const char* what) {
    return {take(n, what), static_cast<std::size_t>(n)};
  }
  std::span<const std::uint8_t> rest() { return bytes(left(), "bytes"); }
  std::map<std::string, std::string> string_map() {
    Cursor m = sub(u32(), "map");
    std::map<std::string, std::string> out;
    while (m.left() > 0) {
      std::string k = m.string();
      out[std::move(k)] = m.string();
    }
    return out;
  }
  std::map<std::uint16_t, std::uint64_t> u16_u64_map() {
    Cursor m = sub(u32(), "map");
    std::map<std::uint16_t, std::uint64_t> out;
    while (m.left() > 0) {
      const std::uint16_t k = m.u16();
      out[k] = m.u64();
    }
    return out;
  }
  std::uint64_t left() const { return data_.size() - pos_; }
  [[noreturn]] void fail(const std::string& what) const {
    throw McapError(path_, offset_, where_ + ": " + what);
  }

 private:
  Cursor sub(std::uint64_t n, const char* what) {
    return Cursor(bytes(n, what), path_, offset_, where_);
  }
  const std::uint8_t* take(std::uint64_t n, const char* what) {
    if (n > left())
      fail(std::string(what) + " of " + std::to_string(n) + " bytes, only " +
           std::to_string(left()) + " left in the record");
    const std::uint8_t* p = data_.data() + pos_;
    pos_ += static_cast<std::size_t>(n);
    return p;
  }

  std::span<const std::uint8_t> data_;
  std::size_t pos_ = 0;
  const std::string& path_;
  std::uint64_t offset_;
  std::string where_;
};

std::string opcode_name(std::uint8_t op) {
  switch (static_cast<Opcode>(op)) {
    case Opcode::kHeader:
      return "header";
    case Opcode::kFooter:
      return "footer";
    case Opcode::kSchema:
      return "schema";
    case Opcode::kChannel:
      return "channel";
    case Opcode::kMessage:
      return "message";
    case Opcode::kChunk:
      return "chunk";
    case Opcode::kMessageIndex:
      return "message index";
    case Opcode::kChunkIndex:
      return "chunk index";
    case Opcode::kAttachment:
      return "attachment";
    case Opcode::kAttachmentIndex:
      return "attachment index";
    case Opcode::kStatistics:
      return "statistics";
    case Opcode::kMetadata:
      return "metadata";
    case Opcode::kMetadataIndex:
      return "metadata index";
    case Opcode::kSummaryOffset:
      return "summary offset";
    case Opcode::kDataEnd:
      return "data end";
  }
  char buf[16];
  std::snprintf(buf, sizeof buf, "opcode 0x%02x", op);
  return buf;
}

Schema parse_schema(Cursor& c) {
  Schema s;
  s.id = c.u16();
  s.name = c.string();
  s.encoding = c.string();
  const std::span<const std::uint8_t> d = c.bytes(c.u32(), "schema data");
  s.data.assign(d.begin(), d.end());
  return s;
}

Channel parse_channel(Cursor& c) {
  Channel ch;
  ch.id = c.u16();
  ch.schema_id = c.u16();
  ch.topic = c.string();
  ch.message_encoding = c.string();
  ch.metadata = c.string_map();
  return ch;
}

MessageView parse_message(Cursor& c) {
  MessageView m;
  m.channel_id = c.u16();
  m.sequence = c.u32();
  m.log_time_ns = c.u64();
  m.publish_time_ns = c.u64();
  m.data = c.rest();
  return m;
}

// Decompresses one zstd chunk into `out`, growing it only as output appears (so a bogus declared
// size allocates nothing up front) and never beyond `declared`. Returns an error text or "".
std::string decompress_zstd(ZSTD_DCtx* dctx, std::span<const std::uint8_t> in_bytes,
                            std::uint64_t declared, std::vector<std::uint8_t>& out) {
  if (in_bytes.empty() && declared == 0) {
    out.clear();
    return "";
  }
  ZSTD_DCtx_reset(dctx, ZSTD_reset_session_only);
  ZSTD_inBuffer in{in_bytes.data(), in_bytes.size(), 0};
  const std::uint64_t first = std::max<std::uint64_t>(64 * 1024, 4 * in_bytes.size());
  out.resize(static_cast<std::size_t>(std::min(declared, first)));
  std::size_t produced = 0;
  std::size_t ret = 1;
  while (true) {
    if (produced == out.size()) {
      if (out.size() < declared) {
        out.resize(static_cast<std::size_t>(std::min<std::uint64_t>(declared, 2 * out.size())));
      } else {
        // Full at the declared size: the frame may still have its epilogue to consume, but it
        // must not produce another byte.
        if (ret == 0 && in.pos == in.size) break;
        std::uint8_t probe = 0;
        ZSTD_outBuffer ob{&probe, 1, 0};
        const std::size_t before = in.pos;
        ret = ZSTD_decompressStream(dctx, &ob, &in);
        if (ZSTD_isError(ret)) return std::string("zstd: ") + ZSTD_getErrorName(ret);
        if (ob.pos > 0)
          return "decompresses to more than its declared " + std::to_string(declared) + " bytes";
        if (ret == 0 && in.pos == in.size) break;
        if (in.pos == before) return "zstd data ends in the middle of a frame";
        continue;
      }
    }
    ZSTD_outBuffer ob{out.data(), out.size(), produced};
    const std::size_t before = in.pos;
    ret = ZSTD_decompressStream(dctx, &ob, &in);
    if (ZSTD_isError(ret)) return std::string("zstd: ") + ZSTD_getErrorName(ret);
    const bool progress = ob.pos > produced || in.pos > before;
    produced = ob.pos;
    if (ret == 0 && in.pos == in.size) break;
    if (!progress || (in.pos == in.size && produced < out.size()))
      return "zstd data ends in the middle of a frame";
  }
  if (produced != declared)
    return "decompresses to " + std::to_string(produced) + " bytes, declared " +
           std::to_string(declared);
  return "";
}

}  // namespace

McapError::McapError(const std::string& path, std::uint64_t offset, const std::string& what)
    : std::runtime_error(path + ": at offset " + std::to_string(offset) + ": " + what),
      offset_(offset) {}

std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc) {
  const auto& t = crc_tables().t;
  std::uint32_t c = ~crc;
  while (size >= 8) {
    const std::uint32_t lo = c ^ static_cast<std::uint32_t>(get_le(data, 4));
    const std::uint32_t hi = static_cast<std::uint32_t>(get_le(data + 4, 4));
    c = t[7][lo & 0xFF] ^ t[6][(lo >> 8) & 0xFF] ^ t[5][(lo >> 16) & 0xFF] ^ t[4][lo >> 24] ^
        t[3][hi & 0xFF] ^ t[2][(hi >> 8) & 0xFF] ^ t[1][(hi >> 16) & 0xFF] ^ t[0][hi >> 24];
    data += 8;
    size -= 8;
  }
  while (size-- > 0) c = t[0][(c ^ *data++) & 0xFF] ^ (c >> 8);
  return ~c;
}

// ================================================================================================
// Writer
// ================================================================================================

struct Writer::Impl {
  std::string path;
  WriterOptions opt;
  std::FILE* file = nullptr;
  std::uint64_t offset = 0;  // bytes written so far
  std::uint32_t crc = 0;     // of everything written since `crc` was last reset
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  Statistics stats;

  // The open chunk: its uncompressed records and, per channel, (log time, offset in records).
  std::vector<std::uint8_t> chunk;
  std::uint64_t chunk_start_ns = 0, chunk_end_ns = 0;
  std::uint64_t chunk_messages = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_entries;
  std::vector<ChunkIndex> chunk_indexes;

  std::vector<std::uint8_t> scratch, compressed;
  ZSTD_CCtx* cctx = nullptr;

  ~Impl() {
    if (file) std::fclose(file);
    ZSTD_freeCCtx(cctx);
  }

  void emit(const std::uint8_t* p, std::size_t n) {
    if (n == 0) return;
    if (std::fwrite(p, 1, n, file) != n)
      throw McapError(path, offset, std::string("write failed: ") + std::strerror(errno));
    crc = crc32(p, n, crc);
    offset += n;
  }
  void emit(const std::vector<std::uint8_t>& b) { emit(b.data(), b.size()); }

  void check_open(const char* what) const {
    if (!file) throw std::logic_error(std::string("mcap::Writer::") + what + " after close()");
  }

  void write_chunk() {
    if (chunk.empty()) return;
    const std::uint32_t records_crc = crc32(chunk.data(), chunk.size());
    const std::uint8_t* records = chunk.data();
    std::size_t records_size = chunk.size();
    const std::string compression = opt.compress ? "zstd" : "";
    if (opt.compress) {
      if (!cctx) cctx = ZSTD_createCCtx();
      if (!cctx) throw std::bad_alloc();
      compressed.resize(ZSTD_compressBound(chunk.size()));
      const std::size_t n = ZSTD_compressCCtx(cctx, compressed.data(), compressed.size(),
                                              chunk.data(), chunk.size(), opt.zstd_level);
      if (ZSTD_isError(n))
        throw McapError(path, offset, std::string("zstd: ") + ZSTD_getErrorName(n));
      records = compressed.data();
      records_size = n;
    }

    ChunkIndex ci;
    ci.message_start_time_ns = chunk_start_ns;
    ci.message_end_time_ns = chunk_end_ns;
    ci.chunk_start_offset = offset;
    ci.compression = compression;
    ci.compressed_size = records_size;
    ci.uncompressed_size = chunk.size();

    scratch.clear();
    put_u8(scratch, static_cast<std::uint8_t>(Opcode::kChunk));
    const std::uint64_t content = 8 + 8 + 8 + 4 + 4 + compression.size() + 8 + records_size;
    put_u64(scratch, content);
    put_u64(scratch, chunk_start_ns);
    put_u64(scratch, chunk_end_ns);
    put_u64(scratch, chunk.size());
    put_u32(scratch, records_crc);
    put_string(scratch, compression);
    put_u64(scratch, records_size);
    emit(scratch);
    emit(records, records_size);
    ci.chunk_length = kRecordPrefix + content;

    // One MessageIndex record per channel that has messages in the chunk, right after it.
    const std::uint64_t index_start = offset;
    for (auto& [channel_id, entries] : chunk_entries) {
      if (entries.empty()) continue;
      ci.message_index_offsets[channel_id] = offset;
      scratch.clear();
      const std::size_t r = begin_record(scratch, Opcode::kMessageIndex);
      put_u16(scratch, channel_id);
      const std::size_t a = begin_sized(scratch);
      for (const auto& [log_time, at] : entries) {
        put_u64(scratch, log_time);
        put_u64(scratch, at);
      }
      end_sized(scratch, a);
      end_record(scratch, r);
      emit(scratch);
      entries.clear();
    }
    ci.message_index_length = offset - index_start;
    chunk_indexes.push_back(std::move(ci));
    ++stats.chunk_count;

    chunk.clear();
    chunk_messages = 0;
    chunk_start_ns = chunk_end_ns = 0;
    if (std::fflush(file) != 0)
      throw McapError(path, offset, std::string("flush failed: ") + std::strerror(errno));
  }

  void write_summary_and_footer() {
    std::uint64_t summary_start = 0, summary_offset_start = 0;
    crc = 0;  // the summary CRC runs from the summary's first byte through the footer's offsets
    if (opt.write_summary) {
      summary_start = offset;
      struct Group {
        Opcode op;
        std::uint64_t start, length;
      };
      std::vector<Group> groups;
      auto group = [&](Opcode op, const std::vector<std::uint8_t>& bytes) {
        if (bytes.empty()) return;
        groups.push_back({op, offset, bytes.size()});
        emit(bytes);
      };
      scratch.clear();
      for (const auto& [id, s] : schemas) put_schema(scratch, s);
      group(Opcode::kSchema, scratch);
      scratch.clear();
      for (const auto& [id, c] : channels) put_channel(scratch, c);
      group(Opcode::kChannel, scratch);

      scratch.clear();
      const std::size_t r = begin_record(scratch, Opcode::kStatistics);
      put_u64(scratch, stats.message_count);
      put_u16(scratch, stats.schema_count);
      put_u32(scratch, stats.channel_count);
      put_u32(scratch, stats.attachment_count);
      put_u32(scratch, stats.metadata_count);
      put_u32(scratch, stats.chunk_count);
      put_u64(scratch, stats.message_start_time_ns);
      put_u64(scratch, stats.message_end_time_ns);
      put_u16_u64_map(scratch, stats.channel_message_counts);
      end_record(scratch, r);
      group(Opcode::kStatistics, scratch);

      scratch.clear();
      for (const ChunkIndex& ci : chunk_indexes) {
        const std::size_t ri = begin_record(scratch, Opcode::kChunkIndex);
        put_u64(scratch, ci.message_start_time_ns);
        put_u64(scratch, ci.message_end_time_ns);
        put_u64(scratch, ci.chunk_start_offset);
        put_u64(scratch, ci.chunk_length);
        put_u16_u64_map(scratch, ci.message_index_offsets);
        put_u64(scratch, ci.message_index_length);
        put_string(scratch, ci.compression);
        put_u64(scratch, ci.compressed_size);
        put_u64(scratch, ci.uncompressed_size);
        end_record(scratch, ri);
      }
      group(Opcode::kChunkIndex, scratch);

      summary_offset_start = offset;
      scratch.clear();
      for (const Group& g : groups) {
        const std::size_t ro = begin_record(scratch, Opcode::kSummaryOffset);
        put_u8(scratch, static_cast<std::uint8_t>(g.op));
        put_u64(scratch, g.start);
        put_u64(scratch, g.length);
        end_record(scratch, ro);
      }
      emit(scratch);
    }
    scratch.clear();
    put_u8(scratch, static_cast<std::uint8_t>(Opcode::kFooter));
    put_u64(scratch, kFooterContent);
    put_u64(scratch, summary_start);
    put_u64(scratch, summary_offset_start);
    const std::uint32_t summary_crc =
        opt.write_summary ? crc32(scratch.data(), scratch.size(), crc) : 0;
    put_u32(scratch, summary_crc);
    put_bytes(scratch, kMagic.data(), kMagic.size());
    emit(scratch);
  }
};

Writer::Writer(const std::string& path, WriterOptions options) : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  w.path = path;
  w.opt = std::move(options);
  if (w.opt.chunk_size == 0) w.opt.chunk_size = 1;
  // Grown once here rather than by doubling inside the first chunk.
  w.chunk.reserve(std::min<std::size_t>(w.opt.chunk_size, 64 * 1024 * 1024) + 4096);
  w.file = std::fopen(path.c_str(), "wb");
  if (!w.file) throw McapError(path, 0, std::string("cannot create: ") + std::strerror(errno));
  w.scratch.clear();
  put_bytes(w.scratch, kMagic.data(), kMagic.size());
  const std::size_t r = begin_record(w.scratch, Opcode::kHeader);
  put_string(w.scratch, w.opt.profile);
  put_string(w.scratch, w.opt.library);
  end_record(w.scratch, r);
  w.emit(w.scratch);
}

Writer::~Writer() {
  try {
    close();
  } catch (...) {
    // A destructor cannot report; close() explicitly to see the error.
  }
}

std::uint16_t Writer::add_schema(const std::string& name, const std::string& encoding,
                                 std::span<const std::uint8_t> data) {
  Impl& w = *impl_;
  w.check_open("add_schema");
  if (w.schemas.size() >= UINT16_MAX) throw std::length_error("mcap: more than 65535 schemas");
  Schema s;
  s.id = static_cast<std::uint16_t>(w.schemas.size() + 1);
  s.name = name;
  s.encoding = encoding;
  s.data.assign(data.begin(), data.end());
  // Into the data section now, ahead of the chunk that will first use it.
  w.scratch.clear();
  put_schema(w.scratch, s);
  w.emit(w.scratch);
  ++w.stats.schema_count;
  const std::uint16_t id = s.id;
  w.schemas.emplace(id, std::move(s));
  return id;
}

std::uint16_t Writer::add_channel(std::uint16_t schema_id, const std::string& topic,
                                  const std::string& message_encoding,
                                  const std::map<std::string, std::string>& metadata) {
  Impl& w = *impl_;
  w.check_open("add_channel");
  if (schema_id != 0 && !w.schemas.count(schema_id))
    throw std::invalid_argument("mcap: unknown schema id " + std::to_string(schema_id));
  if (w.channels.size() >= UINT16_MAX) throw std::length_error("mcap: more than 65535 channels");
  Channel c;
  c.id = static_cast<std::uint16_t>(w.channels.size() + 1);
  c.schema_id = schema_id;
  c.topic = topic;
  c.message_encoding = message_encoding;
  c.metadata = metadata;
  w.scratch.clear();
  put_channel(w.scratch, c);
  w.emit(w.scratch);
  ++w.stats.channel_count;
  const std::uint16_t id = c.id;
  w.channels.emplace(id, std::move(c));
  return id;
}

void Writer::write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                   std::uint64_t publish_time_ns, const std::uint8_t* data, std::size_t size) {
  Impl& w = *impl_;
  w.check_open("write");
  if (!w.channels.count(channel_id))
    throw std::invalid_argument("mcap: unknown channel id " + std::to_string(channel_id));
  const std::uint64_t at = w.chunk.size();
  put_u8(w.chunk, static_cast<std::uint8_t>(Opcode::kMessage));
  put_u64(w.chunk, kMessageFixed + size);
  put_u16(w.chunk, channel_id);
  put_u32(w.chunk, sequence);
  put_u64(w.chunk, log_time_ns);
  put_u64(w.chunk, publish_time_ns);
  put_bytes(w.chunk, data, size);
  w.chunk_entries[channel_id].emplace_back(log_time_ns, at);
  if (w.chunk_messages == 0 || log_time_ns < w.chunk_start_ns) w.chunk_start_ns = log_time_ns;
  if (w.chunk_messages == 0 || log_time_ns > w.chunk_end_ns) w.chunk_end_ns = log_time_ns;
  ++w.chunk_messages;

  Statistics& st = w.stats;
  if (st.message_count == 0 || log_time_ns < st.message_start_time_ns)
    st.message_start_time_ns = log_time_ns;
  if (st.message_count == 0 || log_time_ns > st.message_end_time_ns)
    st.message_end_time_ns = log_time_ns;
  ++st.message_count;
  ++st.channel_message_counts[channel_id];

  if (w.chunk.size() >= w.opt.chunk_size) w.write_chunk();
}

void Writer::flush_chunk() {
  Impl& w = *impl_;
  if (!w.file) return;
  w.write_chunk();
  if (std::fflush(w.file) != 0)
    throw McapError(w.path, w.offset, std::string("flush failed: ") + std::strerror(errno));
}

void Writer::close() {
  Impl& w = *impl_;
  if (!w.file) return;
  // Whatever happens below, the file is closed once: a second close() is a no-op.
  std::FILE* f = w.file;
  try {
    w.write_chunk();
    w.scratch.clear();
    const std::size_t r = begin_record(w.scratch, Opcode::kDataEnd);
    put_u32(w.scratch, w.crc);  // CRC of every byte before the DataEnd record
    end_record(w.scratch, r);
    w.emit(w.scratch);
    w.write_summary_and_footer();
  } catch (...) {
    w.file = nullptr;
    std::fclose(f);
    throw;
  }
  w.file = nullptr;
  if (std::fclose(f) != 0)
    throw McapError(w.path, w.offset, std::string("close failed: ") + std::strerror(errno));
}

bool Writer::is_open() const { return impl_->file != nullptr; }

const Statistics& Writer::statistics() const { return impl_->stats; }

// ================================================================================================
// Reader
// ================================================================================================

namespace {

// Where messages live: a Chunk record, or a Message record outside chunks.
struct Segment {
  std::uint64_t offset = 0;  // of the record
  std::uint64_t length = 0;  // whole record
  std::uint64_t start_ns = 0;
  bool chunk = true;
};

// A segment read into memory, its messages pointing into `buffer`.
struct Loaded {
  std::vector<std::uint8_t> buffer;
  std::vector<std::uint8_t> records;  // decompressed chunk records (unused when stored plain)
  std::vector<MessageView> messages;
};

}  // namespace

struct Reader::Impl {
  std::string path;
  ReaderOptions opt;
  std::ifstream in;
  std::uint64_t size = 0;
  std::uint64_t data_start = 0;  // first record after the Header
  Header header;
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::optional<Statistics> stats;
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<Segment> segments;  // in file order
  bool used_summary = false;
  bool truncated = false;
  std::string truncation;
  ChunkCrcReport crcs;
  ZSTD_DCtx* dctx = nullptr;

  ~Impl() { ZSTD_freeDCtx(dctx); }

  [[noreturn]] void fail(std::uint64_t at, const std::string& what) const {
    throw McapError(path, at, what);
  }

  // Small reads (record prefixes, small records) are served from a read-ahead window, so a scan
  // costs one system call per window rather than a seek and a read per record.
  static constexpr std::uint64_t kWindow = 64 * 1024;
  std::vector<std::uint8_t> window;
  std::uint64_t window_at = 0;

  void read_raw(std::uint64_t at, std::uint8_t* out, std::uint64_t n) {
    in.clear();
    in.seekg(static_cast<std::streamoff>(at));
    in.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(n));
    if (!in || static_cast<std::uint64_t>(in.gcount()) != n)
      fail(at, "read of " + std::to_string(n) + " bytes failed");
  }
  void read_at(std::uint64_t at, std::uint8_t* out, std::uint64_t n) {
    if (n == 0) return;
    if (at >= window_at && n <= window.size() && at - window_at <= window.size() - n) {
      std::memcpy(out, window.data() + (at - window_at), static_cast<std::size_t>(n));
      return;
    }
    if (n >= kWindow / 2 || at >= size) {
      read_raw(at, out, n);
      return;
    }
    window.resize(static_cast<std::size_t>(std::min(kWindow, size - at)));
    window_at = at;
    read_raw(at, window.data(), window.size());
    if (n > window.size()) fail(at, "read of " + std::to_string(n) + " bytes beyond the file");
    std::memcpy(out, window.data(), static_cast<std::size_t>(n));
  }

  // Opcode and length of the record at `at`; std::nullopt when fewer than 9 bytes are left.
  std::optional<std::pair<std::uint8_t, std::uint64_t>> record_prefix(std::uint64_t at,
                                                                      std::uint64_t end) {
    if (at > end || end - at < kRecordPrefix) return std::nullopt;
    std::uint8_t p[kRecordPrefix];
    read_at(at, p, kRecordPrefix);
    return std::make_pair(p[0], get_le(p + 1, 8));
  }

  void read_content(std::uint64_t at, std::uint8_t op, std::uint64_t len,
                    std::vector<std::uint8_t>& out) {
    if (len > opt.max_chunk_bytes)
      fail(at, opcode_name(op) + " record of " + std::to_string(len) +
                   " bytes is larger than the reader's limit of " +
                   std::to_string(opt.max_chunk_bytes));
    out.resize(static_cast<std::size_t>(len));
    read_at(at + kRecordPrefix, out.data(), len);
  }

  // The first record of an id wins (the specification requires all of them to be identical).
  void add_schema(Schema s) {
    if (s.id == 0) return;  // invalid per the specification; readers ignore it
    schemas.emplace(s.id, std::move(s));
  }
  void add_channel(Channel c) { channels.emplace(c.id, std::move(c)); }

  // Reads the Chunk record at `at` (`length` bytes in all) into `l`, checks its CRC, and lists
  // its messages. Schema and Channel records inside are registered when `learn` is set.
  void load_chunk(std::uint64_t at, std::uint64_t end, Loaded& l, bool learn) {
    const auto prefix = record_prefix(at, end);
    if (!prefix || prefix->first != static_cast<std::uint8_t>(Opcode::kChunk))
      fail(at, "no chunk record where the index points");
    const std::uint64_t len = prefix->second;
    if (len > end - at - kRecordPrefix)
      fail(at, "chunk length " + std::to_string(len) + " does not fit the " +
                   std::to_string(end - at - kRecordPrefix) + " bytes the chunk index gives it");
    read_content(at, prefix->first, len, l.buffer);
    Cursor c(l.buffer, path, at, "chunk");
    c.u64();  // message_start_time
    c.u64();  // message_end_time
    const std::uint64_t uncompressed_size = c.u64();
    const std::uint32_t stored_crc = c.u32();
    const std::string compression = c.string();
    const std::uint64_t records_size = c.u64();
    const std::span<const std::uint8_t> records = c.bytes(records_size, "chunk records");
    if (uncompressed_size > opt.max_chunk_bytes)
      c.fail("uncompressed size " + std::to_string(uncompressed_size) +
             " is larger than the reader's limit of " + std::to_string(opt.max_chunk_bytes));
    std::span<const std::uint8_t> plain;
    if (compression.empty()) {
      if (records_size != uncompressed_size)
        c.fail("uncompressed chunk of " + std::to_string(records_size) + " bytes declares " +
               std::to_string(uncompressed_size));
      plain = records;
    } else if (compression == "zstd") {
      if (!dctx) dctx = ZSTD_createDCtx();
      if (!dctx) throw std::bad_alloc();
      const std::string err = decompress_zstd(dctx, records, uncompressed_size, l.records);
      if (!err.empty()) c.fail(err);
      plain = l.records;
    } else {
      c.fail("unsupported compression \"" + compression + "\"");
    }
    if (stored_crc != 0 && opt.verify_crc) {
      const std::uint32_t actual = crc32(plain.data(), plain.size());
      if (actual != stored_crc) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "CRC mismatch: stored 0x%08x, records give 0x%08x",
                      stored_crc, actual);
        c.fail(buf);
      }
      ++crcs.verified;
    } else {
      ++crcs.absent;
    }

    std::uint64_t pos = 0;
    l.messages.clear();
    while (pos < plain.size()) {
      const std::string where = "record at +" + std::to_string(pos) + " in chunk records";
      if (plain.size() - pos < kRecordPrefix)
        fail(at, where + ": " + std::to_string(plain.size() - pos) + " bytes, too short");
      const std::uint8_t op = plain[pos];
      const std::uint64_t rlen = get_le(plain.data() + pos + 1, 8);
      if (rlen > plain.size() - pos - kRecordPrefix)
        fail(at, where + ": " + opcode_name(op) + " length " + std::to_string(rlen) +
                     " beyond the end of the chunk");
      Cursor rc(plain.subspan(pos + kRecordPrefix, rlen), path, at, where);
      if (op == static_cast<std::uint8_t>(Opcode::kMessage)) {
        l.messages.push_back(parse_message(rc));
      } else if (learn && op == static_cast<std::uint8_t>(Opcode::kSchema)) {
        add_schema(parse_schema(rc));
      } else if (learn && op == static_cast<std::uint8_t>(Opcode::kChannel)) {
        add_channel(parse_channel(rc));
      } else if (op == 0) {
        fail(at, where + ": opcode 0x00 is not valid");
      }
      pos += kRecordPrefix + rlen;
    }
  }

  void load(const Segment& s, Loaded& l) {
    if (s.chunk) {
      load_chunk(s.offset, s.offset + s.length, l, false);
      return;
    }
    read_content(s.offset, static_cast<std::uint8_t>(Opcode::kMessage), s.length - kRecordPrefix,
                 l.buffer);
    Cursor c(l.buffer, path, s.offset, "message");
    l.messages.assign(1, parse_message(c));
  }

  // The Footer's fields when the file ends in a Footer and the magic; nullopt otherwise.
  struct Footer {
    std::uint64_t offset, summary_start, summary_offset_start;
    std::uint32_t summary_crc;
  };
  std::optional<Footer> read_footer() {
    if (size < data_start + kFooterRecord + kMagic.size()) return std::nullopt;
    std::uint8_t b[kFooterRecord + 8];
    const std::uint64_t at = size - sizeof b;
    read_at(at, b, sizeof b);
    if (!std::equal(kMagic.begin(), kMagic.end(), b + kFooterRecord)) return std::nullopt;
    if (b[0] != static_cast<std::uint8_t>(Opcode::kFooter) || get_le(b + 1, 8) != kFooterContent)
      fail(at, "file ends in the magic but not after a footer record");
    return Footer{at, get_le(b + 9, 8), get_le(b + 17, 8),
                  static_cast<std::uint32_t>(get_le(b + 25, 4))};
  }

  // Reads the summary section; returns false when it holds no ChunkIndex (then the data section
  // is scanned for the messages).
  bool read_summary(const Footer& f) {
    if (f.summary_start == 0) return false;
    if (f.summary_start < data_start || f.summary_start > f.offset)
      fail(f.offset, "footer summary_start " + std::to_string(f.summary_start) +
                         " outside the file's records");
    const std::uint64_t end = f.summary_offset_start != 0 ? f.summary_offset_start : f.offset;
    if (end < f.summary_start || end > f.offset)
      fail(f.offset, "footer summary_offset_start " + std::to_string(f.summary_offset_start) +
                         " outside the summary");
    std::vector<std::uint8_t> summary;
    const std::uint64_t crc_len = f.offset + kRecordPrefix + 16 - f.summary_start;
    if (crc_len > opt.max_chunk_bytes) fail(f.summary_start, "summary larger than the limit");
    summary.resize(static_cast<std::size_t>(crc_len));
    read_at(f.summary_start, summary.data(), crc_len);
    if (f.summary_crc != 0) {
      const std::uint32_t actual = crc32(summary.data(), summary.size());
      if (actual != f.summary_crc) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "summary CRC mismatch: footer 0x%08x, summary gives 0x%08x",
                      f.summary_crc, actual);
        fail(f.summary_start, buf);
      }
    }
    std::uint64_t pos = 0;
    const std::uint64_t n = end - f.summary_start;
    Statistics st;
    bool have_stats = false;
    while (pos < n) {
      const std::uint64_t at = f.summary_start + pos;
      if (n - pos < kRecordPrefix) fail(at, "summary ends inside a record prefix");
      const std::uint8_t op = summary[pos];
      const std::uint64_t len = get_le(summary.data() + pos + 1, 8);
      if (len > n - pos - kRecordPrefix)
        fail(at,
             opcode_name(op) + " length " + std::to_string(len) + " beyond the end of the summary");
      Cursor c(std::span<const std::uint8_t>(summary).subspan(pos + kRecordPrefix, len), path, at,
               opcode_name(op));
      switch (static_cast<Opcode>(op)) {
        case Opcode::kSchema:
          add_schema(parse_schema(c));
          break;
        case Opcode::kChannel:
          add_channel(parse_channel(c));
          break;
        case Opcode::kStatistics:
          st.message_count = c.u64();
          st.schema_count = c.u16();
          st.channel_count = c.u32();
          st.attachment_count = c.u32();
          st.metadata_count = c.u32();
          st.chunk_count = c.u32();
          st.message_start_time_ns = c.u64();
          st.message_end_time_ns = c.u64();
          st.channel_message_counts = c.u16_u64_map();
          have_stats = true;
          break;
        case Opcode::kChunkIndex: {
          ChunkIndex ci;
          ci.message_start_time_ns = c.u64();
          ci.message_end_time_ns = c.u64();
          ci.chunk_start_offset = c.u64();
          ci.chunk_length = c.u64();
          ci.message_index_offsets = c.u16_u64_map();
          ci.message_index_length = c.u64();
          ci.compression = c.string();
          ci.compressed_size = c.u64();
          ci.uncompressed_size = c.u64();
          if (ci.chunk_start_offset < data_start || ci.chunk_length < kRecordPrefix ||
              ci.chunk_start_offset > f.summary_start ||
              ci.chunk_length > f.summary_start - ci.chunk_start_offset)
            c.fail("chunk at " + std::to_string(ci.chunk_start_offset) + " of " +
                   std::to_string(ci.chunk_length) + " bytes is outside the data section");
          chunk_indexes.push_back(std::move(ci));
          break;
        }
        default:
          if (op == 0) fail(at, "opcode 0x00 is not valid");
          break;  // SummaryOffset, indexes of attachments and metadata, unknown: not needed
      }
      pos += kRecordPrefix + len;
    }
    if (have_stats) stats = std::move(st);
    if (chunk_indexes.empty()) return false;
    std::stable_sort(chunk_indexes.begin(), chunk_indexes.end(),
                     [](const ChunkIndex& a, const ChunkIndex& b) {
                       return a.chunk_start_offset < b.chunk_start_offset;
                     });
    for (const ChunkIndex& ci : chunk_indexes)
      segments.push_back({ci.chunk_start_offset, ci.chunk_length, ci.message_start_time_ns, true});
    return true;
  }

  // Walks the data section record by record. `end` is where the data section must end when the
  // file has a Footer; without one the file may stop anywhere and that is truncation.
  void scan(std::uint64_t end, bool has_footer) {
    Statistics st;
    st.attachment_count = 0;
    Loaded l;
    std::uint64_t at = data_start;
    bool data_end = false;
    auto note = [&](std::uint64_t t) {
      if (st.message_count == 0 || t < st.message_start_time_ns) st.message_start_time_ns = t;
      if (st.message_count == 0 || t > st.message_end_time_ns) st.message_end_time_ns = t;
      ++st.message_count;
    };
    auto truncate = [&](const std::string& why) {
      truncated = true;
      truncation = path + ": truncated at offset " + std::to_string(at) + ": " + why;
    };
    while (true) {
      if (at >= end) {
        if (!has_footer) truncate("the file ends without a data end record or footer");
        break;
      }
      const auto prefix = record_prefix(at, end);
      if (!prefix) {
        if (has_footer) fail(at, "data section ends inside a record prefix");
        truncate("the file ends inside a record prefix");
        break;
      }
      const auto [op, len] = *prefix;
      if (len > end - at - kRecordPrefix) {
        const std::string what = opcode_name(op) + " length " + std::to_string(len) +
                                 " beyond the end of the file (" +
                                 std::to_string(end - at - kRecordPrefix) + " bytes left)";
        if (has_footer) fail(at, what);
        truncate(what);
        break;
      }
      const std::uint64_t next = at + kRecordPrefix + len;
      switch (static_cast<Opcode>(op)) {
        case Opcode::kSchema:
        case Opcode::kChannel: {
          std::vector<std::uint8_t> content;
          read_content(at, op, len, content);
          Cursor c(content, path, at, opcode_name(op));
          if (op == static_cast<std::uint8_t>(Opcode::kSchema))
            add_schema(parse_schema(c));
          else
            add_channel(parse_channel(c));
          break;
        }
        case Opcode::kMessage: {
          Segment s{at, kRecordPrefix + len, 0, false};
          load(s, l);
          s.start_ns = l.messages[0].log_time_ns;
          note(s.start_ns);
          ++st.channel_message_counts[l.messages[0].channel_id];
          segments.push_back(s);
          break;
        }
        case Opcode::kChunk: {
          load_chunk(at, next, l, true);
          Segment s{at, kRecordPrefix + len, 0, true};
          bool first = true;
          for (const MessageView& m : l.messages) {
            if (first || m.log_time_ns < s.start_ns) s.start_ns = m.log_time_ns;
            first = false;
            note(m.log_time_ns);
            ++st.channel_message_counts[m.channel_id];
          }
          ++st.chunk_count;
          segments.push_back(s);
          break;
        }
        case Opcode::kAttachment:
          ++st.attachment_count;
          break;
        case Opcode::kMetadata:
          ++st.metadata_count;
          break;
        case Opcode::kDataEnd:
          data_end = true;
          break;
        case Opcode::kFooter:
          data_end = true;
          break;  // a file with no DataEnd record
        default:
          if (op == 0) fail(at, "opcode 0x00 is not valid");
          break;  // MessageIndex, records only the summary holds, unknown opcodes: skipped
      }
      if (data_end) break;
      at = next;
    }
    if (data_end && !has_footer)
      truncate("the file ends after the data section, without its footer");
    st.schema_count = static_cast<std::uint16_t>(std::min<std::size_t>(schemas.size(), UINT16_MAX));
    st.channel_count = static_cast<std::uint32_t>(channels.size());
    stats = std::move(st);
  }
};

Reader::Reader(const std::string& path, ReaderOptions options) : impl_(std::make_unique<Impl>()) {
  Impl& r = *impl_;
  r.path = path;
  r.opt = options;
  std::error_code ec;
  r.size = std::filesystem::file_size(path, ec);
  if (ec) throw McapError(path, 0, "cannot open: " + ec.message());
  r.in.open(path, std::ios::binary);
  if (!r.in) throw McapError(path, 0, "cannot open");

  std::uint8_t magic[8];
  if (r.size < kMagic.size()) r.fail(0, "too short for the MCAP magic");
  r.read_at(0, magic, 8);
  if (!std::equal(kMagic.begin(), kMagic.end(), magic)) r.fail(0, "not an MCAP file (bad magic)");

  const std::uint64_t at = kMagic.size();
  const auto prefix = r.record_prefix(at, r.size);
  if (!prefix || prefix->second > r.size - at - kRecordPrefix) {
    r.truncated = true;
    r.truncation = path + ": truncated at offset 8: the file ends inside the header record";
    r.data_start = r.size;
    r.stats = Statistics{};
    return;
  }
  if (prefix->first != static_cast<std::uint8_t>(Opcode::kHeader))
    r.fail(at, "first record is " + opcode_name(prefix->first) + ", not a header");
  {
    std::vector<std::uint8_t> content;
    r.read_content(at, prefix->first, prefix->second, content);
    Cursor c(content, path, at, "header");
    r.header.profile = c.string();
    r.header.library = c.string();
  }
  r.data_start = at + kRecordPrefix + prefix->second;

  const std::optional<Impl::Footer> footer = r.read_footer();
  if (footer && r.opt.use_summary && r.read_summary(*footer)) {
    r.used_summary = true;
    return;
  }
  // Scanned instead: whatever the summary held is recounted from the data section.
  r.chunk_indexes.clear();
  r.segments.clear();
  r.stats.reset();
  std::uint64_t end = r.size;
  if (footer) end = footer->summary_start != 0 ? footer->summary_start : footer->offset;
  r.scan(end, footer.has_value());
}

Reader::~Reader() = default;

const Header& Reader::header() const { return impl_->header; }
const std::map<std::uint16_t, Schema>& Reader::schemas() const { return impl_->schemas; }
const std::map<std::uint16_t, Channel>& Reader::channels() const { return impl_->channels; }
const std::optional<Statistics>& Reader::statistics() const { return impl_->stats; }
const std::vector<ChunkIndex>& Reader::chunk_indexes() const { return impl_->chunk_indexes; }
bool Reader::used_summary() const { return impl_->used_summary; }
bool Reader::truncated() const { return impl_->truncated; }
const std::string& Reader::truncation() const { return impl_->truncation; }
ChunkCrcReport Reader::chunk_crcs() const { return impl_->crcs; }

void Reader::for_each_message(const std::function<bool(const MessageView&)>& fn, Order order) {
  Impl& r = *impl_;
  const std::vector<Segment>& segs = r.segments;
  if (order == Order::kFile) {
    Loaded l;
    for (const Segment& s : segs) {
      r.load(s, l);
      for (const MessageView& m : l.messages)
        if (!fn(m)) return;
    }
    return;
  }

  // Log-time order: a k-way merge over the segments. A segment is read once the merge reaches its
  // start time, and dropped when its last message is out, so memory stays at the overlapping ones.
  std::vector<std::size_t> by_start(segs.size());
  for (std::size_t i = 0; i < segs.size(); ++i) by_start[i] = i;
  std::stable_sort(by_start.begin(), by_start.end(), [&](std::size_t a, std::size_t b) {
    return segs[a].start_ns < segs[b].start_ns;
  });
  std::vector<std::unique_ptr<Loaded>> loaded(segs.size());
  struct Head {
    std::uint64_t log_time_ns;
    std::size_t segment;  // index in file order, so equal times come out in file order
    std::size_t message;
    bool operator>(const Head& o) const {
      if (log_time_ns != o.log_time_ns) return log_time_ns > o.log_time_ns;
      if (segment != o.segment) return segment > o.segment;
      return message > o.message;
    }
  };
  std::priority_queue<Head, std::vector<Head>, std::greater<Head>> heads;
  std::size_t next = 0;
  auto open = [&](std::size_t seg) {
    auto l = std::make_unique<Loaded>();
    r.load(segs[seg], *l);
    std::stable_sort(
        l->messages.begin(), l->messages.end(),
        [](const MessageView& a, const MessageView& b) { return a.log_time_ns < b.log_time_ns; });
    if (!l->messages.empty()) {
      heads.push({l->messages[0].log_time_ns, seg, 0});
      loaded[seg] = std::move(l);
    }
  };
  while (true) {
    if (heads.empty()) {
      if (next == by_start.size()) break;
      open(by_start[next++]);
      continue;
    }
    while (next < by_start.size() && segs[by_start[next]].start_ns <= heads.top().log_time_ns)
      open(by_start[next++]);
    const Head h = heads.top();
    heads.pop();
    Loaded& l = *loaded[h.segment];
    if (!fn(l.messages[h.message])) return;
    if (h.message + 1 < l.messages.size())
      heads.push({l.messages[h.message + 1].log_time_ns, h.segment, h.message + 1});
    else
      loaded[h.segment].reset();
  }
}

}  // namespace pfsd::mcap
