// pfsd::mcap writer and reader: known answers on bytes built by hand from the specification,
// round trips, truncation at every few bytes, corruption, and random mutations.
#include "pfsd/formats/mcap.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "test_files.hpp"

namespace pfsd::mcap {
namespace {

using Bytes = std::vector<std::uint8_t>;

// ---- building files by hand, field by field as the specification lays them out ---------------

void u16(Bytes& b, std::uint16_t v) {
  b.push_back(static_cast<std::uint8_t>(v));
  b.push_back(static_cast<std::uint8_t>(v >> 8));
}
void u32(Bytes& b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void u64(Bytes& b, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void str(Bytes& b, const std::string& s) {
  u32(b, static_cast<std::uint32_t>(s.size()));
  b.insert(b.end(), s.begin(), s.end());
}
void append(Bytes& b, const Bytes& more) { b.insert(b.end(), more.begin(), more.end()); }
Bytes record(std::uint8_t op, const Bytes& content) {
  Bytes r{op};
  u64(r, content.size());
  append(r, content);
  return r;
}
Bytes magic() { return Bytes(kMagic.begin(), kMagic.end()); }
Bytes header_record(const std::string& profile, const std::string& library) {
  Bytes c;
  str(c, profile);
  str(c, library);
  return record(0x01, c);
}
Bytes schema_record(std::uint16_t id, const std::string& name, const std::string& enc,
                    const std::string& data) {
  Bytes c;
  u16(c, id);
  str(c, name);
  str(c, enc);
  str(c, data);  // uint32 length-prefixed bytes, laid out as a string
  return record(0x03, c);
}
Bytes channel_record(std::uint16_t id, std::uint16_t schema, const std::string& topic) {
  Bytes c;
  u16(c, id);
  u16(c, schema);
  str(c, topic);
  str(c, "cdr");
  Bytes map;
  str(map, "k");
  str(map, "v");
  u32(c, static_cast<std::uint32_t>(map.size()));
  append(c, map);
  return record(0x04, c);
}
Bytes message_record(std::uint16_t channel, std::uint32_t seq, std::uint64_t t,
                     const std::string& data) {
  Bytes c;
  u16(c, channel);
  u32(c, seq);
  u64(c, t);
  u64(c, t + 1);
  c.insert(c.end(), data.begin(), data.end());
  return record(0x05, c);
}
Bytes chunk_record(const Bytes& records, std::uint64_t start, std::uint64_t end, bool with_crc) {
  Bytes c;
  u64(c, start);
  u64(c, end);
  u64(c, records.size());
  u32(c, with_crc ? crc32(records.data(), records.size()) : 0);
  str(c, "");
  u64(c, records.size());
  append(c, records);
  return record(0x06, c);
}
Bytes footer_and_magic(std::uint64_t summary_start, std::uint64_t summary_offset_start) {
  Bytes c;
  u64(c, summary_start);
  u64(c, summary_offset_start);
  u32(c, 0);
  Bytes b = record(0x02, c);
  append(b, magic());
  return b;
}
Bytes data_end(std::uint32_t crc) {
  Bytes c;
  u32(c, crc);
  return record(0x0F, c);
}

std::string write_bytes(const pfsd::testing::TempDir& dir, const std::string& name,
                        const Bytes& b) {
  return dir.write(name, std::string(b.begin(), b.end()));
}
Bytes read_bytes(const std::string& path) {
  const std::string s = pfsd::testing::read_file(path);
  return Bytes(s.begin(), s.end());
}
std::uint64_t le(const Bytes& b, std::size_t at, int n) {
  std::uint64_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | b[at + i];
  return v;
}

std::vector<Message> read_all(Reader& r, Order order = Order::kFile) {
  std::vector<Message> out;
  r.for_each_message(
      [&](const MessageView& m) {
        out.push_back(m.to_message());
        return true;
      },
      order);
  return out;
}

bool same(const Message& a, const Message& b) {
  return a.channel_id == b.channel_id && a.sequence == b.sequence &&
         a.log_time_ns == b.log_time_ns && a.publish_time_ns == b.publish_time_ns &&
         a.data == b.data;
}

// A recording with three channels, message sizes 0..599 B and log times that jitter backwards
// across channels, so file order and log-time order differ.
struct Sample {
  std::vector<Message> messages;
  std::string path;
};
Sample write_sample(const std::string& path, int count, WriterOptions opt) {
  Sample s;
  s.path = path;
  std::mt19937 rng(42);
  Writer w(path, opt);
  const std::string idl = "module pfs_msgs { struct A { long x; }; };";
  const std::uint16_t sa = w.add_schema(
      "pfs_msgs/msg/A", "ros2idl", {reinterpret_cast<const std::uint8_t*>(idl.data()), idl.size()});
  const std::uint16_t sb = w.add_schema("pfs_msgs/msg/B", "ros2msg", {});
  const std::uint16_t c1 = w.add_channel(sa, "/pfs/map", "cdr", {{"offered_qos_profiles", "x"}});
  const std::uint16_t c2 = w.add_channel(sb, "/pfs/status", "cdr");
  const std::uint16_t c3 = w.add_channel(0, "/raw", "");
  const std::uint16_t ch[3] = {c1, c2, c3};
  for (int i = 0; i < count; ++i) {
    Message m;
    m.channel_id = ch[i % 3];
    m.sequence = static_cast<std::uint32_t>(i);
    m.log_time_ns = 1'000'000'000ull + 1000ull * static_cast<std::uint64_t>(i) -
                    (i % 3) * 2500ull;  // later channels lag: not sorted in file order
    m.publish_time_ns = m.log_time_ns - 7;
    m.data.resize(rng() % 600);
    for (auto& byte : m.data) byte = static_cast<std::uint8_t>(rng());
    w.write(m.channel_id, m.sequence, m.log_time_ns, m.publish_time_ns, m.data.data(),
            m.data.size());
    s.messages.push_back(std::move(m));
  }
  w.close();
  return s;
}

// ---- known answers
// -------------------------------------------------------------------------------

TEST(McapCrc, KnownAnswerAndContinuation) {
  const std::string s = "123456789";
  const auto* p = reinterpret_cast<const std::uint8_t*>(s.data());
  EXPECT_EQ(crc32(p, s.size()), 0xCBF43926u);  // the CRC-32 check value
  EXPECT_EQ(crc32(p + 4, s.size() - 4, crc32(p, 4)), 0xCBF43926u);
  EXPECT_EQ(crc32(p, 0), 0u);
  Bytes long_input(1000);
  for (std::size_t i = 0; i < long_input.size(); ++i)
    long_input[i] = static_cast<std::uint8_t>(i * 7);
  std::uint32_t bytewise = 0;
  for (std::uint8_t b : long_input) bytewise = crc32(&b, 1, bytewise);
  EXPECT_EQ(crc32(long_input.data(), long_input.size()), bytewise);  // slicing == byte by byte
}

TEST(McapWriter, EmptyFileWithoutSummaryIsExactlyTheSpecifiedBytes) {
  pfsd::testing::TempDir dir;
  const std::string path = dir.file("empty.mcap");
  WriterOptions opt;
  opt.profile = "ros2";
  opt.library = "unit";
  opt.write_summary = false;
  Writer(path, opt).close();

  Bytes expect = magic();
  // Header: opcode 0x01, uint64 length 16, then two length-prefixed strings.
  const Bytes header = {0x01, 16,  0,   0,   0, 0, 0, 0, 0,   4,   0,   0,  0,
                        'r',  'o', 's', '2', 4, 0, 0, 0, 'u', 'n', 'i', 't'};
  append(expect, header);
  append(expect, data_end(crc32(expect.data(), expect.size())));
  append(expect, footer_and_magic(0, 0));
  EXPECT_EQ(read_bytes(path), expect);
}

TEST(McapWriter, ChunkRecordAndMessageIndexLayout) {
  pfsd::testing::TempDir dir;
  const std::string path = dir.file("one.mcap");
  WriterOptions opt;
  opt.library = "unit";
  opt.compress = false;
  {
    Writer w(path, opt);
    const std::uint16_t s = w.add_schema("S", "ros2msg", {});
    const std::uint16_t c = w.add_channel(s, "/t", "cdr", {{"k", "v"}});
    EXPECT_EQ(s, 1);
    EXPECT_EQ(c, 1);
    const std::uint8_t data[3] = {7, 8, 9};
    w.write(c, 5, 100, 101, data, 3);
    w.close();
  }
  const Bytes b = read_bytes(path);
  Bytes prefix = magic();
  append(prefix, header_record("ros2", "unit"));
  append(prefix, schema_record(1, "S", "ros2msg", ""));
  append(prefix, channel_record(1, 1, "/t"));
  ASSERT_GT(b.size(), prefix.size());
  EXPECT_TRUE(std::equal(prefix.begin(), prefix.end(), b.begin()));

  // The chunk: exactly the one message record, stored plain, with the records' CRC.
  Bytes msg = message_record(1, 5, 100, "\x07\x08\x09");
  Bytes chunk = chunk_record(msg, 100, 100, true);
  EXPECT_TRUE(std::equal(chunk.begin(), chunk.end(), b.begin() + prefix.size()));
  // Then its MessageIndex: channel 1, one (log time 100, offset 0) entry.
  Bytes idx_content;
  u16(idx_content, 1);
  u32(idx_content, 16);
  u64(idx_content, 100);
  u64(idx_content, 0);
  const Bytes idx = record(0x07, idx_content);
  EXPECT_TRUE(std::equal(idx.begin(), idx.end(), b.begin() + prefix.size() + chunk.size()));
  // Then DataEnd with the CRC of everything before it.
  const std::size_t de = prefix.size() + chunk.size() + idx.size();
  const Bytes end = data_end(crc32(b.data(), de));
  EXPECT_TRUE(std::equal(end.begin(), end.end(), b.begin() + de));

  // Footer: the summary starts right after DataEnd; its CRC covers up to summary_offset_start.
  const std::size_t footer = b.size() - 8 - 29;
  EXPECT_EQ(b[footer], 0x02);
  EXPECT_EQ(le(b, footer + 1, 8), 20u);
  const std::uint64_t summary_start = le(b, footer + 9, 8);
  const std::uint64_t summary_offset_start = le(b, footer + 17, 8);
  EXPECT_EQ(summary_start, de + end.size());
  EXPECT_GT(summary_offset_start, summary_start);
  EXPECT_EQ(le(b, footer + 25, 4), crc32(b.data() + summary_start, footer + 25 - summary_start));
  EXPECT_TRUE(std::equal(kMagic.begin(), kMagic.end(), b.end() - 8));
  // Summary groups: Schema, Channel, Statistics, ChunkIndex, one SummaryOffset record each.
  std::vector<std::uint8_t> ops;
  for (std::uint64_t at = summary_start; at < footer; at += 9 + le(b, at + 1, 8))
    ops.push_back(b[at]);
  EXPECT_EQ(ops, (std::vector<std::uint8_t>{0x03, 0x04, 0x0B, 0x08, 0x0E, 0x0E, 0x0E, 0x0E}));
}

TEST(McapReader, ReadsAHandMadeFileWithLooseRecordsAndUnknownOpcodes) {
  pfsd::testing::TempDir dir;
  Bytes f = magic();
  append(f, header_record("ros2", "by hand"));
  append(f, record(0x80, {1, 2, 3}));  // a private record
  append(f, schema_record(1, "S", "ros2msg", "int32 x"));
  append(f, channel_record(3, 1, "/a"));
  append(f, record(0x7E, {}));  // reserved, unknown to this reader
  append(f, message_record(3, 1, 50, "hello"));
  // A chunk holding an unknown record and a message.
  Bytes inner = record(0x90, {9, 9});
  append(inner, message_record(3, 2, 40, "in chunk"));
  append(f, chunk_record(inner, 40, 40, true));
  append(f, data_end(0));
  append(f, footer_and_magic(0, 0));
  const std::string path = write_bytes(dir, "hand.mcap", f);

  Reader r(path);
  EXPECT_EQ(r.header().profile, "ros2");
  EXPECT_EQ(r.header().library, "by hand");
  EXPECT_FALSE(r.truncated()) << r.truncation();
  EXPECT_FALSE(r.used_summary());
  ASSERT_EQ(r.schemas().size(), 1u);
  EXPECT_EQ(r.schemas().at(1).name, "S");
  EXPECT_EQ(std::string(r.schemas().at(1).data.begin(), r.schemas().at(1).data.end()), "int32 x");
  ASSERT_EQ(r.channels().size(), 1u);
  EXPECT_EQ(r.channels().at(3).topic, "/a");
  EXPECT_EQ(r.channels().at(3).metadata.at("k"), "v");
  const auto file_order = read_all(r);
  ASSERT_EQ(file_order.size(), 2u);
  EXPECT_EQ(std::string(file_order[0].data.begin(), file_order[0].data.end()), "hello");
  EXPECT_EQ(file_order[0].publish_time_ns, 51u);
  EXPECT_EQ(std::string(file_order[1].data.begin(), file_order[1].data.end()), "in chunk");
  const auto by_time = read_all(r, Order::kLogTime);
  ASSERT_EQ(by_time.size(), 2u);
  EXPECT_EQ(by_time[0].log_time_ns, 40u);
  EXPECT_EQ(by_time[1].log_time_ns, 50u);
  ASSERT_TRUE(r.statistics().has_value());
  EXPECT_EQ(r.statistics()->message_count, 2u);
  EXPECT_EQ(r.statistics()->chunk_count, 1u);
  EXPECT_EQ(r.chunk_crcs().verified, 3u);  // by the scan and by the two passes
}

// ---- round trips
// ---------------------------------------------------------------------------------

class McapRoundTrip : public ::testing::TestWithParam<bool> {};

TEST_P(McapRoundTrip, ManyMessagesOverSeveralChunks) {
  pfsd::testing::TempDir dir;
  WriterOptions opt;
  opt.compress = GetParam();
  opt.chunk_size = 16 * 1024;
  const Sample s = write_sample(dir.file("rt.mcap"), 3000, opt);

  for (const bool use_summary : {true, false}) {
    SCOPED_TRACE(use_summary ? "with summary" : "scanned");
    ReaderOptions ro;
    ro.use_summary = use_summary;
    Reader r(s.path, ro);
    EXPECT_EQ(r.used_summary(), use_summary);
    EXPECT_FALSE(r.truncated()) << r.truncation();
    EXPECT_EQ(r.header().profile, "ros2");
    EXPECT_EQ(r.header().library, std::string("pfsd ") + PFS_VERSION);
    ASSERT_EQ(r.schemas().size(), 2u);
    EXPECT_EQ(r.schemas().at(1).encoding, "ros2idl");
    EXPECT_EQ(r.schemas().at(2).name, "pfs_msgs/msg/B");
    ASSERT_EQ(r.channels().size(), 3u);
    EXPECT_EQ(r.channels().at(1).metadata.at("offered_qos_profiles"), "x");
    EXPECT_EQ(r.channels().at(3).schema_id, 0);

    const auto got = read_all(r);
    ASSERT_EQ(got.size(), s.messages.size());
    for (std::size_t i = 0; i < got.size(); ++i)
      ASSERT_TRUE(same(got[i], s.messages[i])) << "message " << i;

    const auto by_time = read_all(r, Order::kLogTime);
    ASSERT_EQ(by_time.size(), s.messages.size());
    std::vector<Message> expect = s.messages;
    std::stable_sort(expect.begin(), expect.end(), [](const Message& a, const Message& b) {
      return a.log_time_ns < b.log_time_ns;
    });
    for (std::size_t i = 0; i < by_time.size(); ++i)
      ASSERT_TRUE(same(by_time[i], expect[i])) << "message " << i << " by log time";

    ASSERT_TRUE(r.statistics().has_value());
    const Statistics& st = *r.statistics();
    EXPECT_EQ(st.message_count, s.messages.size());
    EXPECT_EQ(st.schema_count, 2);
    EXPECT_EQ(st.channel_count, 3u);
    EXPECT_GT(st.chunk_count, 5u);
    EXPECT_EQ(st.channel_message_counts.at(2), 1000u);
    EXPECT_EQ(st.message_start_time_ns, expect.front().log_time_ns);
    EXPECT_EQ(st.message_end_time_ns, expect.back().log_time_ns);
    // Every chunk was read twice (file order, log-time order), once more by the scan.
    EXPECT_EQ(r.chunk_crcs().verified, st.chunk_count * (use_summary ? 2u : 3u));
    EXPECT_EQ(r.chunk_crcs().absent, 0u);
    if (use_summary) {
      ASSERT_EQ(r.chunk_indexes().size(), st.chunk_count);
      for (const ChunkIndex& ci : r.chunk_indexes()) {
        EXPECT_EQ(ci.compression, GetParam() ? "zstd" : "");
        EXPECT_EQ(ci.message_index_offsets.size(), 3u);
        EXPECT_LE(ci.uncompressed_size, opt.chunk_size + 700);
        if (GetParam()) {
          EXPECT_LT(ci.compressed_size, ci.uncompressed_size);
        }
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Compression, McapRoundTrip, ::testing::Values(true, false),
                         [](const auto& param) { return param.param ? "Zstd" : "Plain"; });

TEST(McapReader, FileWithoutSummaryIsScanned) {
  pfsd::testing::TempDir dir;
  WriterOptions opt;
  opt.write_summary = false;
  opt.chunk_size = 4096;
  const Sample s = write_sample(dir.file("nosum.mcap"), 500, opt);
  Reader r(s.path);
  EXPECT_FALSE(r.used_summary());
  EXPECT_FALSE(r.truncated()) << r.truncation();
  EXPECT_TRUE(r.chunk_indexes().empty());
  const auto got = read_all(r);
  ASSERT_EQ(got.size(), s.messages.size());
  for (std::size_t i = 0; i < got.size(); ++i) ASSERT_TRUE(same(got[i], s.messages[i]));
  EXPECT_EQ(r.statistics()->message_count, 500u);
}

TEST(McapReader, CallbackReturningFalseStops) {
  pfsd::testing::TempDir dir;
  const Sample s = write_sample(dir.file("stop.mcap"), 100, {});
  Reader r(s.path);
  for (const Order order : {Order::kFile, Order::kLogTime}) {
    int seen = 0;
    r.for_each_message([&](const MessageView&) { return ++seen < 10; }, order);
    EXPECT_EQ(seen, 10);
  }
}

// ---- the writer's contract ----------------------------------------------------------------------

TEST(McapWriter, CloseIsIdempotentAndMisuseThrows) {
  pfsd::testing::TempDir dir;
  Writer w(dir.file("w.mcap"));
  EXPECT_THROW(w.add_channel(9, "/x", "cdr"), std::invalid_argument);
  const std::uint16_t c = w.add_channel(0, "/x", "cdr");
  EXPECT_THROW(w.write(static_cast<std::uint16_t>(c + 1), 0, 0, 0, nullptr, 0),
               std::invalid_argument);
  w.write(c, 0, 1, 1, nullptr, 0);
  EXPECT_TRUE(w.is_open());
  w.close();
  const Bytes once = read_bytes(dir.file("w.mcap"));
  w.close();
  w.flush_chunk();
  EXPECT_FALSE(w.is_open());
  EXPECT_EQ(read_bytes(dir.file("w.mcap")), once);
  EXPECT_THROW(w.write(c, 0, 1, 1, nullptr, 0), std::logic_error);
  Reader r(dir.file("w.mcap"));
  EXPECT_EQ(read_all(r).size(), 1u);
}

TEST(McapWriter, KilledAfterFlushChunkLeavesItsChunksReadable) {
  pfsd::testing::TempDir dir;
  const std::string path = dir.file("live.mcap");
  Writer w(path);
  const std::uint16_t c = w.add_channel(0, "/x", "cdr");
  const std::uint8_t payload[10] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  for (std::uint32_t i = 0; i < 100; ++i) w.write(c, i, i, i, payload, sizeof payload);
  w.flush_chunk();
  for (std::uint32_t i = 100; i < 150; ++i) w.write(c, i, i, i, payload, sizeof payload);
  // What a kill now would leave on disk: the file as it stands, the open chunk lost.
  const std::string snapshot = write_bytes(dir, "snapshot.mcap", read_bytes(path));
  Reader r(snapshot);
  EXPECT_TRUE(r.truncated());
  EXPECT_FALSE(r.used_summary());
  EXPECT_EQ(r.channels().size(), 1u);
  const auto got = read_all(r);
  ASSERT_EQ(got.size(), 100u);
  EXPECT_EQ(got.back().sequence, 99u);
  w.close();
  Reader full(path);
  EXPECT_EQ(read_all(full).size(), 150u);
}

// ---- truncation ---------------------------------------------------------------------------------

TEST(McapReader, TruncatedAtEveryFewBytesReadsExactlyTheCompleteChunks) {
  pfsd::testing::TempDir dir;
  WriterOptions opt;
  opt.chunk_size = 1024;
  const Sample s = write_sample(dir.file("full.mcap"), 120, opt);
  const Bytes full = read_bytes(s.path);

  // Where each chunk ends and how many messages are complete by then, from the intact file.
  std::vector<std::pair<std::uint64_t, std::size_t>> chunk_ends;
  {
    Reader r(s.path);
    ASSERT_TRUE(r.used_summary());
    std::size_t total = 0;
    for (const ChunkIndex& ci : r.chunk_indexes()) {
      Bytes one(full.begin() + static_cast<long>(ci.chunk_start_offset),
                full.begin() + static_cast<long>(ci.chunk_start_offset + ci.chunk_length));
      std::size_t n = 0;
      for (const auto& [ch, off] : ci.message_index_offsets) {
        n += le(full, off + 9 + 2, 4) / 16;  // MessageIndex entries are 16 bytes each
        (void)ch;
      }
      total += n;
      chunk_ends.emplace_back(ci.chunk_start_offset + ci.chunk_length, total);
    }
    ASSERT_GT(chunk_ends.size(), 10u);
    ASSERT_EQ(total, s.messages.size());
  }

  const std::string cut_path = dir.file("cut.mcap");
  std::vector<std::size_t> cuts;
  for (std::size_t cut = 0; cut < full.size(); cut += 11) cuts.push_back(cut);
  cuts.push_back(full.size() - 1);
  cuts.push_back(full.size());
  for (const std::size_t cut : cuts) {
    std::ofstream(cut_path, std::ios::binary | std::ios::trunc)
        .write(reinterpret_cast<const char*>(full.data()), static_cast<std::streamsize>(cut));
    if (cut < kMagic.size()) {
      EXPECT_THROW(Reader{cut_path}, McapError) << cut;
      continue;
    }
    std::size_t expect = 0;
    for (const auto& [end, n] : chunk_ends)
      if (end <= cut) expect = n;
    try {
      Reader r(cut_path);
      EXPECT_EQ(r.truncated(), cut != full.size()) << cut;
      if (r.truncated()) {
        EXPECT_NE(r.truncation().find("truncated at offset"), std::string::npos);
      }
      const auto got = read_all(r);
      ASSERT_EQ(got.size(), expect) << "cut at " << cut;
      for (std::size_t i = 0; i < got.size(); ++i) ASSERT_TRUE(same(got[i], s.messages[i]));
      EXPECT_EQ(read_all(r, Order::kLogTime).size(), expect);
    } catch (const McapError& e) {
      ADD_FAILURE() << "cut at " << cut << ": " << e.what();
    }
  }
  EXPECT_GT(cuts.size(), 100u);
}

// ---- corruption ---------------------------------------------------------------------------------

struct Corrupt {
  pfsd::testing::TempDir dir;
  Sample s;
  Bytes bytes;
  std::vector<ChunkIndex> chunks;
  explicit Corrupt(bool compress) {
    WriterOptions opt;
    opt.compress = compress;
    opt.chunk_size = 4096;
    s = write_sample(dir.file("ok.mcap"), 200, opt);
    bytes = read_bytes(s.path);
    chunks = Reader(s.path).chunk_indexes();
  }
  std::string with(const std::function<void(Bytes&)>& change) {
    Bytes b = bytes;
    change(b);
    return write_bytes(dir, "bad.mcap", b);
  }
};

void set_u64(Bytes& b, std::uint64_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

// Opens and reads everything; returns the McapError's text, or "" when the file was read.
std::string read_error(const std::string& path, ReaderOptions ro = {},
                       std::uint64_t* offset = nullptr) {
  try {
    Reader r(path, ro);
    read_all(r);
    read_all(r, Order::kLogTime);
    return "";
  } catch (const McapError& e) {
    if (offset) *offset = e.offset();
    return e.what();
  }
}

TEST(McapReader, BogusChunkLengthIsAnErrorNamingTheOffset) {
  Corrupt c(true);
  const std::uint64_t at = c.chunks[2].chunk_start_offset;
  const std::string bad = c.with([&](Bytes& b) { set_u64(b, at + 1, 99999999); });
  for (const bool use_summary : {true, false}) {
    ReaderOptions ro;
    ro.use_summary = use_summary;
    std::uint64_t off = 0;
    const std::string err = read_error(bad, ro, &off);
    EXPECT_EQ(off, at) << err;
    EXPECT_NE(err.find("at offset " + std::to_string(at)), std::string::npos) << err;
    EXPECT_NE(err.find("chunk length 99999999"), std::string::npos) << err;
    EXPECT_NE(err.find(bad), std::string::npos) << "names the file: " << err;
  }
}

TEST(McapReader, ChunkCrcMismatchIsDetected) {
  Corrupt c(false);
  const ChunkIndex& ci = c.chunks[1];
  // The last byte of the chunk's records: message payload, stored plain.
  const std::uint64_t at = ci.chunk_start_offset + ci.chunk_length - 1;
  const std::string bad = c.with([&](Bytes& b) { b[at] ^= 0x40; });
  std::uint64_t off = 0;
  const std::string err = read_error(bad, {}, &off);
  EXPECT_NE(err.find("CRC mismatch"), std::string::npos) << err;
  EXPECT_EQ(off, ci.chunk_start_offset);
  // Without the check the file reads, the flipped byte included.
  ReaderOptions ro;
  ro.verify_crc = false;
  EXPECT_EQ(read_error(bad, ro), "");
  Reader r(bad, ro);
  EXPECT_EQ(read_all(r).size(), c.s.messages.size());
  EXPECT_EQ(r.chunk_crcs().verified, 0u);
  EXPECT_EQ(r.chunk_crcs().absent, c.chunks.size());
}

TEST(McapReader, FlippedCompressedByteIsAnError) {
  Corrupt c(true);
  const ChunkIndex& ci = c.chunks[0];
  const std::uint64_t at = ci.chunk_start_offset + ci.chunk_length - ci.compressed_size / 2;
  const std::string bad = c.with([&](Bytes& b) { b[at] ^= 0x01; });
  std::uint64_t off = 0;
  const std::string err = read_error(bad, {}, &off);
  EXPECT_FALSE(err.empty());
  EXPECT_EQ(off, ci.chunk_start_offset) << err;
}

TEST(McapReader, AbsurdDeclaredSizesAreRejectedBeforeAllocating) {
  Corrupt c(true);
  const std::uint64_t at = c.chunks[0].chunk_start_offset;
  // uncompressed_size sits after the opcode, the length and two timestamps.
  const std::string bad = c.with([&](Bytes& b) { set_u64(b, at + 9 + 16, 1ull << 60); });
  const std::string err = read_error(bad);
  EXPECT_NE(err.find("larger than the reader's limit"), std::string::npos) << err;
  // A declared size a little too small: zstd produces more than that, which is refused.
  const std::string small =
      c.with([&](Bytes& b) { set_u64(b, at + 9 + 16, c.chunks[0].uncompressed_size - 1); });
  EXPECT_NE(read_error(small).find("more than its declared"), std::string::npos)
      << read_error(small);
  // An inner record length beyond the chunk, in a plain chunk (CRC off to reach the parser).
  Corrupt p(false);
  const ChunkIndex& ci = p.chunks[0];
  const std::uint64_t records =
      ci.chunk_start_offset + ci.chunk_length - ci.uncompressed_size;  // first inner record
  const std::string inner = p.with([&](Bytes& b) { set_u64(b, records + 1, 1ull << 62); });
  ReaderOptions ro;
  ro.verify_crc = false;
  const std::string err2 = read_error(inner, ro);
  EXPECT_NE(err2.find("beyond the end of the chunk"), std::string::npos) << err2;
}

TEST(McapReader, BadMagicSummaryAndHeaderAreErrors) {
  Corrupt c(true);
  std::uint64_t off = 99;
  EXPECT_NE(read_error(c.with([](Bytes& b) { b[1] = 'X'; }), {}, &off).find("bad magic"),
            std::string::npos);
  EXPECT_EQ(off, 0u);
  EXPECT_NE(read_error(c.with([](Bytes& b) { b[8] = 0x05; })).find("not a header"),
            std::string::npos);
  // A flipped byte in the summary fails its CRC.
  const std::uint64_t summary_start = le(c.bytes, c.bytes.size() - 8 - 29 + 9, 8);
  EXPECT_NE(read_error(c.with([&](Bytes& b) { b[summary_start + 12] ^= 1; }), {}, &off)
                .find("summary CRC mismatch"),
            std::string::npos);
  EXPECT_EQ(off, summary_start);
  EXPECT_NE(read_error(write_bytes(c.dir, "tiny.mcap", {0x89, 'M'})).find("too short"),
            std::string::npos);
}

// ---- random mutations
// ----------------------------------------------------------------------------

TEST(McapReader, RandomMutationsNeverCrash) {
  pfsd::testing::TempDir dir;
  std::vector<Bytes> seeds;
  for (const bool compress : {true, false}) {
    for (const bool summary : {true, false}) {
      WriterOptions opt;
      opt.compress = compress;
      opt.write_summary = summary;
      opt.chunk_size = 1024;
      seeds.push_back(read_bytes(write_sample(dir.file("seed.mcap"), 40, opt).path));
    }
  }
  std::mt19937_64 rng(7);
  const std::string path = dir.file("mut.mcap");
  int errors = 0, read_ok = 0;
  for (int iter = 0; iter < 1500; ++iter) {
    Bytes b = seeds[iter % seeds.size()];
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits && !b.empty(); ++e) {
      const std::size_t at = rng() % b.size();
      switch (rng() % 5) {
        case 0:
          b[at] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
          break;
        case 1:
          b[at] = static_cast<std::uint8_t>(rng());
          break;
        case 2:  // a random or extreme length-sized value
          for (std::size_t i = 0; i < 8 && at + i < b.size(); ++i)
            b[at + i] = static_cast<std::uint8_t>(((rng() % 2) ? rng() : ~0ull) >> (8 * i));
          break;
        case 3:
          b.resize(at);
          break;
        default:
          b.insert(b.begin() + static_cast<long>(at), static_cast<std::uint8_t>(rng()));
          break;
      }
    }
    write_bytes(dir, "mut.mcap", b);
    try {
      Reader r(path);
      std::size_t n = 0;
      r.for_each_message([&](const MessageView& m) { return n += m.data.size() + 1, true; });
      r.for_each_message([&](const MessageView&) { return true; }, Order::kLogTime);
      ++read_ok;
    } catch (const McapError&) {
      ++errors;  // a clear error is fine; a crash, hang or other exception is not
    }
  }
  EXPECT_GT(errors, 0);
  EXPECT_GT(read_ok, 0);
}

}  // namespace
}  // namespace pfsd::mcap
