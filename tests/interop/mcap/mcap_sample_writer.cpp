// Writes the sample files of the MCAP interoperability test (check_mcap.mjs reads them with
// @mcap/core) and expected.json, what every one of them holds: header, schemas, channels and
// every message, payloads in hex.
//
// --describe: copies files the project's commands wrote (pfs record, pfs replay --offline) into
// OUT_DIR and writes expected.json for them as pfsd::mcap::Reader reads them: per file its
// header, schemas, channels, statistics, chunk indexes and every message in file order. A file
// after --truncated must read as truncated (a killed recorder: check_mcap.mjs then reads it with
// the stream reader only, up to its last complete record); every other one must not. A file
// without messages is refused (an empty recording would check nothing).
//
// Usage: mcap_sample_writer OUT_DIR
//        mcap_sample_writer --describe OUT_DIR [--truncated] FILE [[--truncated] FILE]...
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "pfsd/formats/mcap.hpp"

namespace {

using pfsd::mcap::Message;
using pfsd::mcap::Writer;
using pfsd::mcap::WriterOptions;

struct SchemaSpec {
  std::string name, encoding, data;
};
struct ChannelSpec {
  int schema;  // index into the schemas, -1: none
  std::string topic, encoding;
  std::map<std::string, std::string> metadata;
};

const std::vector<SchemaSpec> kSchemas = {
    {"pfs_msgs/msg/PfsMap", "ros2idl",
     "module pfs_msgs { module msg { struct PfsMap { long x; }; }; };"},
    {"pfs_msgs/msg/Status", "ros2msg", "uint32 maps\nfloat32 latency_ms\n"},
};
const std::vector<ChannelSpec> kChannels = {
    {0, "/pfs/map", "cdr", {{"offered_qos_profiles", "- history: keep_last\n  depth: 1"}}},
    {1, "/pfs/status", "cdr", {}},
    {-1, "/pfs/raw", "", {{"note", "no schema"}}},
};

// 2000 messages: most 0..300 B, every 10th 5 kB; log times unique, out of file order across
// channels so the log-time readers have to merge chunks.
std::vector<Message> make_messages() {
  std::mt19937 rng(2024);
  std::vector<Message> out;
  for (std::uint32_t i = 0; i < 2000; ++i) {
    Message m;
    m.channel_id = static_cast<std::uint16_t>(1 + i % kChannels.size());
    m.sequence = i / 3;
    m.log_time_ns = 1'700'000'000'000'000'000ull + 1'000'000ull * i - 10'000ull * (i % 3) * 37;
    m.publish_time_ns = m.log_time_ns - 123;
    m.data.resize(i % 10 == 9 ? 5000 : rng() % 301);
    for (auto& b : m.data) b = static_cast<std::uint8_t>(rng() % 7 == 0 ? rng() : i);
    out.push_back(std::move(m));
  }
  return out;
}

std::string hex(const std::uint8_t* p, std::size_t n) {
  static const char* d = "0123456789abcdef";
  std::string s;
  s.reserve(2 * n);
  for (std::size_t i = 0; i < n; ++i) {
    s += d[p[i] >> 4];
    s += d[p[i] & 15];
  }
  return s;
}
std::string json_string(const std::string& s) {
  std::string o = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      o += buf;
    } else {
      o += c;
    }
  }
  return o + "\"";
}

void write_file(const std::string& path, const WriterOptions& opt,
                const std::vector<Message>& messages) {
  Writer w(path, opt);
  std::vector<std::uint16_t> schema_ids;
  for (const SchemaSpec& s : kSchemas)
    schema_ids.push_back(w.add_schema(
        s.name, s.encoding, {reinterpret_cast<const std::uint8_t*>(s.data.data()), s.data.size()}));
  for (const ChannelSpec& c : kChannels)
    w.add_channel(c.schema < 0 ? 0 : schema_ids[static_cast<std::size_t>(c.schema)], c.topic,
                  c.encoding, c.metadata);
  for (const Message& m : messages)
    w.write(m.channel_id, m.sequence, m.log_time_ns, m.publish_time_ns, m.data.data(),
            m.data.size());
  w.close();
}

// One file as pfsd::mcap::Reader sees it, as a member of expected.json's "files".
void describe(std::ostream& j, const std::string& name, const std::string& path,
              bool want_truncated) {
  pfsd::mcap::Reader r(path);
  if (r.truncated() != want_truncated)
    throw std::runtime_error(path + (want_truncated ? ": expected a truncated file, pfsd's reader "
                                                      "reads it as complete"
                                                    : ": pfsd's reader finds it truncated: " +
                                                          r.truncation()));
  std::vector<Message> messages;
  r.for_each_message([&](const pfsd::mcap::MessageView& m) {
    messages.push_back(m.to_message());
    return true;
  });
  if (messages.empty()) throw std::runtime_error(path + ": no messages");
  // The summary of a complete file; a truncated one was scanned (no summary, no chunk indexes).
  const bool summary = r.used_summary();
  if (!want_truncated && (!summary || !r.statistics() || r.chunk_indexes().empty()))
    throw std::runtime_error(path + ": a complete file without summary, statistics or chunk indexes");

  j << "{\"name\": " << json_string(name) << ", \"summary\": " << (summary ? "true" : "false")
    << ", \"truncated\": " << (want_truncated ? "true" : "false")
    << ", \"truncation\": " << json_string(r.truncation())
    << ",\n \"profile\": " << json_string(r.header().profile)
    << ", \"library\": " << json_string(r.header().library) << ",\n \"schemas\": [";
  bool first = true;
  for (const auto& [id, s] : r.schemas()) {
    j << (first ? "\n  " : ",\n  ") << "{\"id\": " << id << ", \"name\": " << json_string(s.name)
      << ", \"encoding\": " << json_string(s.encoding)
      << ", \"dataHex\": \"" << hex(s.data.data(), s.data.size()) << "\"}";
    first = false;
  }
  j << "],\n \"channels\": [";
  first = true;
  for (const auto& [id, c] : r.channels()) {
    j << (first ? "\n  " : ",\n  ") << "{\"id\": " << id << ", \"schemaId\": " << c.schema_id
      << ", \"topic\": " << json_string(c.topic)
      << ", \"messageEncoding\": " << json_string(c.message_encoding) << ", \"metadata\": {";
    bool first_kv = true;
    for (const auto& [k, v] : c.metadata) {
      j << (first_kv ? "" : ", ") << json_string(k) << ": " << json_string(v);
      first_kv = false;
    }
    j << "}}";
    first = false;
  }
  j << "]";
  if (summary && r.statistics()) {
    const pfsd::mcap::Statistics& st = *r.statistics();
    j << ",\n \"statistics\": {\"messageCount\": \"" << st.message_count
      << "\", \"schemaCount\": " << st.schema_count << ", \"channelCount\": " << st.channel_count
      << ", \"chunkCount\": " << st.chunk_count << ", \"messageStartTime\": \""
      << st.message_start_time_ns << "\", \"messageEndTime\": \"" << st.message_end_time_ns
      << "\", \"channelMessageCounts\": {";
    bool first_kv = true;
    for (const auto& [id, n] : st.channel_message_counts) {
      j << (first_kv ? "" : ", ") << "\"" << id << "\": \"" << n << "\"";
      first_kv = false;
    }
    j << "}}";
  }
  if (summary) {
    j << ",\n \"chunkIndexes\": [";
    first = true;
    for (const pfsd::mcap::ChunkIndex& c : r.chunk_indexes()) {
      j << (first ? "\n  " : ",\n  ") << "{\"messageStartTime\": \"" << c.message_start_time_ns
        << "\", \"messageEndTime\": \"" << c.message_end_time_ns << "\", \"chunkStartOffset\": \""
        << c.chunk_start_offset << "\", \"chunkLength\": \"" << c.chunk_length
        << "\", \"messageIndexLength\": \"" << c.message_index_length
        << "\", \"compression\": " << json_string(c.compression) << ", \"compressedSize\": \""
        << c.compressed_size << "\", \"uncompressedSize\": \"" << c.uncompressed_size
        << "\", \"messageIndexOffsets\": {";
      bool first_kv = true;
      for (const auto& [id, off] : c.message_index_offsets) {
        j << (first_kv ? "" : ", ") << "\"" << id << "\": \"" << off << "\"";
        first_kv = false;
      }
      j << "}}";
      first = false;
    }
    j << "]";
  }
  j << ",\n \"messages\": [";
  for (std::size_t i = 0; i < messages.size(); ++i) {
    const Message& m = messages[i];
    j << (i ? ",\n  " : "\n  ") << "{\"channelId\": " << m.channel_id
      << ", \"sequence\": " << m.sequence << ", \"logTime\": \"" << m.log_time_ns
      << "\", \"publishTime\": \"" << m.publish_time_ns << "\", \"data\": \""
      << hex(m.data.data(), m.data.size()) << "\"}";
  }
  j << "]}";
  std::cout << name << ": " << messages.size() << " messages on " << r.channels().size()
            << " channels, " << (summary ? std::to_string(r.chunk_indexes().size()) + " chunks"
                                         : "truncated: " + r.truncation())
            << "\n";
}

int describe_main(int argc, char** argv) {
  if (argc < 4) {
    std::cerr << "usage: mcap_sample_writer --describe OUT_DIR [--truncated] FILE...\n";
    return 2;
  }
  const std::filesystem::path dir = argv[2];
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  const std::string json = (dir / "expected.json").string();
  std::ofstream j(json);
  j << "{\"files\": [";
  bool first = true, truncated = false;
  try {
    for (int i = 3; i < argc; ++i) {
      const std::string arg = argv[i];
      if (arg == "--truncated") {
        truncated = true;
        continue;
      }
      const std::filesystem::path from = arg;
      const std::string name = from.filename().string();
      if (std::filesystem::exists(dir / name))
        throw std::runtime_error(arg + ": a second file named " + name);
      std::filesystem::copy_file(from, dir / name);
      j << (first ? "\n" : ",\n");
      describe(j, name, (dir / name).string(), truncated);
      first = false;
      truncated = false;
    }
  } catch (const std::exception& e) {
    std::cerr << "mcap_sample_writer --describe: " << e.what() << "\n";
    return 1;
  }
  if (first) {
    std::cerr << "mcap_sample_writer --describe: no file given\n";
    return 2;
  }
  j << "\n]}\n";
  j.close();
  if (!j) {
    std::cerr << "mcap_sample_writer: cannot write " << json << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::string(argv[1]) == "--describe") return describe_main(argc, argv);
  if (argc != 2) {
    std::cerr << "usage: mcap_sample_writer OUT_DIR\n"
                 "       mcap_sample_writer --describe OUT_DIR [--truncated] FILE...\n";
    return 2;
  }
  const std::string dir = argv[1];
  const std::vector<Message> messages = make_messages();
  struct File {
    std::string name;
    WriterOptions opt;
    bool summary;
  };
  std::vector<File> files;
  WriterOptions zstd;
  zstd.chunk_size = 64 * 1024;
  files.push_back({"zstd.mcap", zstd, true});
  WriterOptions plain;
  plain.compress = false;
  plain.chunk_size = 8 * 1024;
  files.push_back({"plain.mcap", plain, true});
  WriterOptions one_chunk;  // the default 1 MiB chunk holds everything
  files.push_back({"defaults.mcap", one_chunk, true});
  WriterOptions no_summary;
  no_summary.write_summary = false;
  no_summary.chunk_size = 32 * 1024;
  files.push_back({"nosummary.mcap", no_summary, false});

  try {
    for (const File& f : files) write_file(dir + "/" + f.name, f.opt, messages);
  } catch (const std::exception& e) {
    std::cerr << "mcap_sample_writer: " << e.what() << "\n";
    return 1;
  }

  std::ofstream j(dir + "/expected.json");
  j << "{\n\"profile\": " << json_string(zstd.profile)
    << ",\n\"library\": " << json_string(zstd.library) << ",\n\"files\": [";
  for (std::size_t i = 0; i < files.size(); ++i)
    j << (i ? ", " : "") << "{\"name\": " << json_string(files[i].name)
      << ", \"summary\": " << (files[i].summary ? "true" : "false")
      << ", \"compression\": " << json_string(files[i].opt.compress ? "zstd" : "") << "}";
  j << "],\n\"schemas\": [";
  for (std::size_t i = 0; i < kSchemas.size(); ++i)
    j << (i ? ",\n  " : "\n  ") << "{\"id\": " << i + 1
      << ", \"name\": " << json_string(kSchemas[i].name)
      << ", \"encoding\": " << json_string(kSchemas[i].encoding)
      << ", \"data\": " << json_string(kSchemas[i].data) << "}";
  j << "],\n\"channels\": [";
  for (std::size_t i = 0; i < kChannels.size(); ++i) {
    const ChannelSpec& c = kChannels[i];
    j << (i ? ",\n  " : "\n  ") << "{\"id\": " << i + 1
      << ", \"schemaId\": " << (c.schema < 0 ? 0 : c.schema + 1)
      << ", \"topic\": " << json_string(c.topic)
      << ", \"messageEncoding\": " << json_string(c.encoding) << ", \"metadata\": {";
    bool first = true;
    for (const auto& [k, v] : c.metadata) {
      j << (first ? "" : ", ") << json_string(k) << ": " << json_string(v);
      first = false;
    }
    j << "}}";
  }
  j << "],\n\"messages\": [";
  for (std::size_t i = 0; i < messages.size(); ++i) {
    const Message& m = messages[i];
    // Times as strings: they exceed a JSON number's exact range.
    j << (i ? ",\n  " : "\n  ") << "{\"channelId\": " << m.channel_id
      << ", \"sequence\": " << m.sequence << ", \"logTime\": \"" << m.log_time_ns
      << "\", \"publishTime\": \"" << m.publish_time_ns << "\", \"data\": \""
      << hex(m.data.data(), m.data.size()) << "\"}";
  }
  j << "]\n}\n";
  j.close();
  if (!j) {
    std::cerr << "mcap_sample_writer: cannot write " << dir << "/expected.json\n";
    return 1;
  }
  return 0;
}
