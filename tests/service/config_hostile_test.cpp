// Hostile configuration files (issue #18): a directory, an oversized or endless file, an empty
// file, duplicate keys, a frame id longer than subscribers accept, a QoS file that is missing, is
// not XML or lacks a profile. Each is a ConfigError naming file, key and reason, pfsd exits with
// status 2 before any DDS entity exists, and the reloader reports it without blocking anyone.
//
// Domain id of this file: 201, should a participant be created after all (none should be).
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "pfsd/config/daemon_config.hpp"
#include "pfsd/config/qos_check.hpp"
#include "pfsd/config/yaml_reader.hpp"
#include "pfsd/daemon/config_reloader.hpp"
#include "pfsd/dds/msg_bounds.hpp"

namespace pfsd {
namespace {

namespace fs = std::filesystem;
const std::string kQos = PFS_SOURCE_DIR "/config/qos/pfsd_qos.xml";

/// A scratch folder of this test, removed at the end.
class Scratch {
 public:
  Scratch() {
    std::string t = (fs::temp_directory_path() / "pfsd-hostile-XXXXXX").string();
    if (::mkdtemp(t.data()) == nullptr) throw std::runtime_error("mkdtemp");
    dir_ = t;
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string write(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  fs::path path(const std::string& name) const { return dir_ / name; }

 private:
  fs::path dir_;
};

/// The ConfigError `f` throws (fails the test when it throws none).
template <class F>
ConfigError error_of(F&& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "no ConfigError";
  return ConfigError("", 0, "", "none");
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

int pfsd_status(const std::string& args, std::string* output = nullptr) {
  const std::string cmd = std::string(PFS_BINARY_DIR) + "/service/pfsd " + args + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return -1;
  char buf[4096];
  std::string out;
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int st = ::pclose(p);
  if (output) *output = out;
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
}

TEST(HostileConfig, ADirectoryIsAnErrorAndPfsdExitsWithTwo) {
  const Scratch s;
  fs::create_directories(s.path("conf.yaml"));
  const ConfigError e = error_of([&] { load_daemon_config(s.path("conf.yaml").string()); });
  EXPECT_TRUE(contains(e.what(), "is a directory")) << e.what();
  std::string out;
  // It aborted with std::ios_base::failure (status 134).
  EXPECT_EQ(pfsd_status("--config " + s.path("conf.yaml").string(), &out), 2) << out;
  EXPECT_TRUE(contains(out, "is a directory")) << out;
  EXPECT_EQ(pfsd_status("--check-config " + s.path("conf.yaml").string(), &out), 2) << out;
}

TEST(HostileConfig, AFileAboveTheSizeLimitIsAnErrorWithoutParsing) {
  const Scratch s;
  // A valid file, padded with comments to just over the limit: it loaded (slowly) before.
  std::string text = "service:\n  vehicle_id: 3\n";
  while (text.size() <= kMaxConfigFileBytes) text += "# padding padding padding padding padding\n";
  const std::string path = s.write("big.yaml", text);
  const ConfigError e = error_of([&] { load_daemon_config(path); });
  EXPECT_EQ(e.file(), path);
  EXPECT_TRUE(contains(e.what(), "larger than 1048576 bytes")) << e.what();
  // Just under the limit still loads.
  text.resize(kMaxConfigFileBytes - 100);
  text += "\n";
  EXPECT_EQ(load_daemon_config(s.write("under.yaml", text)).service.vehicle_id, 3u);
  // A file without an end is read no further than the limit.
  const ConfigError z = error_of([] { load_daemon_config("/dev/zero"); });
  EXPECT_TRUE(contains(z.what(), "larger than")) << z.what();
}

TEST(HostileConfig, AnEmptyFileIsAnErrorAndBracesMeanAllDefaults) {
  const Scratch s;
  for (const char* text : {"", "# only a comment\n", "\n\n", "~\n"}) {
    SCOPED_TRACE(text);
    const ConfigError e = error_of([&] { load_daemon_config(s.write("empty.yaml", text)); });
    EXPECT_TRUE(contains(e.what(), "empty: write `{}` for all defaults")) << e.what();
  }
  EXPECT_TRUE(contains(error_of([] { load_daemon_config("/dev/null"); }).what(), "empty"));
  const DaemonConfig c = load_daemon_config(s.write("braces.yaml", "{}\n"));
  EXPECT_EQ(c.extractor.control_points, DaemonConfig{}.extractor.control_points);
}

TEST(HostileConfig, ADuplicateKeyAnywhereNamesItsPathAndBothLines) {
  struct Case {
    const char* text;
    const char* key;
    int line, first_line;
  };
  const Case cases[] = {
      // yaml-cpp keeps the first and drops the second: control_points 30 was silently ignored.
      {"extractor:\n  control_points: 50\n  degree: 2\n  control_points: 30\n",
       "extractor.control_points", 4, 2},
      {"service:\n  vehicle_id: 1\nv2v:\n  enabled: true\nservice:\n  domain_id: 3\n", "service",
       5, 1},
      {"laser:\n  mounting:\n    x_m: 1\n    \"x_m\": 2\n", "laser.mounting.x_m", 4, 3},
      {"{grid: {size_x_m: 10, size_x_m: 20}}\n", "grid.size_x_m", 1, 1},
  };
  const Scratch s;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    const std::string path = s.write("dup.yaml", c.text);
    const ConfigError e = error_of([&] { load_daemon_config(path); });
    EXPECT_EQ(e.key(), c.key) << e.what();
    EXPECT_EQ(e.line(), c.line) << e.what();
    EXPECT_TRUE(contains(e.what(), "duplicate key (first at line " + std::to_string(c.first_line)))
        << e.what();
  }
  // The same key in two different mappings is no duplicate; an alias is walked once.
  EXPECT_NO_THROW(load_daemon_config(
      s.write("ok.yaml", "radar_model:\n  hit_probability: 0.7\nstereo_model:\n  hit_probability: 0.7\n")));
}

TEST(HostileConfig, DuplicateKeysBelowAliasesCostTheirSizeNotTheirExpansion) {
  // Nine levels of ten aliases each: 10^9 paths if every alias were walked again.
  std::string text = "a0: &a0 {k: 1}\n";
  for (int i = 1; i <= 9; ++i) {
    text += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [";
    for (int j = 0; j < 10; ++j) text += std::string(j ? ", " : "") + "*a" + std::to_string(i - 1);
    text += "]\n";
  }
  const YAML::Node n = parse_yaml_text(text, "laughs.yaml");  // returns: no exponential walk
  EXPECT_TRUE(n.IsMap());
  EXPECT_THROW(parse_yaml_text(text + "a3: 1\n", "laughs.yaml"), ConfigError);
}

TEST(HostileConfig, TheWorldFrameIdIsBoundedLikeTheHeadersSubscribersAccept) {
  const Scratch s;
  const auto with_frame = [&](std::size_t n) {
    return s.write("frame.yaml", "service:\n  world_frame_id: \"" + std::string(n, 'f') + "\"\n");
  };
  EXPECT_EQ(load_daemon_config(with_frame(bounds::kFrameIdChars)).service.world_frame_id.size(),
            bounds::kFrameIdChars);
  // 300 characters loaded, and every map was then rejected by its subscribers.
  const ConfigError e = error_of([&] { load_daemon_config(with_frame(300)); });
  EXPECT_EQ(e.key(), "service.world_frame_id");
  EXPECT_EQ(e.line(), 2);
  EXPECT_TRUE(contains(e.what(), "300 characters long, at most 256")) << e.what();
}

DaemonConfig with_qos(const Scratch& s, const std::string& qos_line, const std::string& extra = "") {
  return load_daemon_config(s.write("qos.yaml", "service:\n  qos_file: " + qos_line + "\n" + extra));
}

TEST(HostileConfig, TheQosFileIsCheckedWithoutAParticipant) {
  const Scratch s;
  {
    DaemonConfig c = with_qos(s, kQos);
    EXPECT_NO_THROW(resolve_and_check_qos(c, QosCheck::kWithoutLoading));
    EXPECT_EQ(c.service.qos_file, kQos);
  }
  {
    DaemonConfig c = load_daemon_config(s.write("default.yaml", "{}\n"));
    EXPECT_NO_THROW(resolve_and_check_qos(c, QosCheck::kWithoutLoading));  // "" = the shipped file
    EXPECT_TRUE(contains(c.service.qos_file, "pfsd_qos.xml")) << c.service.qos_file;
  }
  {
    // Relative to the configuration file.
    fs::copy_file(kQos, s.path("mine.xml"));
    DaemonConfig c = with_qos(s, "mine.xml");
    EXPECT_NO_THROW(resolve_and_check_qos(c, QosCheck::kWithoutLoading));
    EXPECT_EQ(c.service.qos_file, s.path("mine.xml").string());
  }
  struct Case {
    std::string qos_line, extra, key, reason;
  };
  const std::string not_xml = s.write("not.xml", "this is not XML at all\n");
  const std::string other_xml = s.write("other.xml", "<?xml version=\"1.0\"?><html><p>hi</p></html>\n");
  std::string no_v2v = s.write("nov2v.xml", "");
  {
    // The shipped file without its V2V reader profile.
    std::ifstream in(kQos);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto at = text.find("<data_reader profile_name=\"pfsd.v2v.reader\">");
    ASSERT_NE(at, std::string::npos);
    const auto end = text.find("</data_reader>", at) + std::string("</data_reader>").size();
    no_v2v = s.write("nov2v.xml", text.erase(at, end - at));
  }
  fs::create_directories(s.path("qosdir"));
  const Case cases[] = {
      {s.path("missing.xml").string(), "", "service.qos_file", "cannot open file"},
      {not_xml, "", "service.qos_file", "not a Fast DDS XML profiles file"},
      {other_xml, "", "service.qos_file", "not a Fast DDS XML profiles file"},
      {s.path("qosdir").string(), "", "service.qos_file", "is a directory"},
      {kQos, "v2v:\n  participant_profile: pfsd.no_such_profile\n", "v2v.participant_profile",
       "no participant profile 'pfsd.no_such_profile'"},
      {no_v2v, "", "service.qos_file", "no data_reader profile 'pfsd.v2v.reader'"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.qos_line + " " + c.extra);
    DaemonConfig cfg = with_qos(s, c.qos_line, c.extra);
    const ConfigError e = error_of([&] { resolve_and_check_qos(cfg, QosCheck::kWithoutLoading); });
    EXPECT_EQ(e.key(), c.key) << e.what();
    EXPECT_EQ(e.file(), s.path("qos.yaml").string()) << e.what();
    EXPECT_TRUE(contains(e.what(), c.reason)) << e.what();
  }
  // Without the V2V reader the file is fine for a vehicle that does not subscribe.
  DaemonConfig quiet = with_qos(s, no_v2v, "v2v:\n  subscribe: false\n");
  EXPECT_NO_THROW(resolve_and_check_qos(quiet, QosCheck::kWithoutLoading));
}

TEST(HostileConfig, CheckConfigAndStartRejectABadQosFileWithTwo) {
  const Scratch s;
  const std::string not_xml = s.write("not.xml", "{ \"json\": true }\n");
  // Loopback on this file's domain, should a participant be created after all.
  const std::string svc = "service:\n  domain_id: 201\n  transport: loopback\n  qos_file: ";
  const std::string bad_files[] = {
      s.write("a.yaml", svc + s.path("missing.xml").string() + "\n"),
      s.write("b.yaml", svc + not_xml + "\n"),
      s.write("c.yaml", svc + kQos + "\nv2v:\n  domain_id: 201\n  participant_profile: nope\n"),
  };
  for (const auto& f : bad_files) {
    SCOPED_TRACE(f);
    std::string out;
    // --check-config passed these, and start failed with 1 after a participant existed.
    EXPECT_EQ(pfsd_status("--check-config " + f, &out), 2) << out;
    EXPECT_TRUE(contains(out, f)) << out;
    EXPECT_EQ(pfsd_status("--config " + f, &out), 2) << out;
  }
  std::string out;
  EXPECT_EQ(pfsd_status("--check-config " PFS_SOURCE_DIR "/config/pfsd.yaml", &out), 0) << out;
}

// --- the reloader -------------------------------------------------------------------------------

/// Takes the reloader's result, waiting for it (the reloader is asynchronous by design).
std::optional<ConfigReloader::Result> wait_result(ConfigReloader& r) {
  for (int i = 0; i < 1000; ++i) {
    if (auto x = r.take()) return x;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return std::nullopt;
}

TEST(ConfigReloader, ReadsAndChecksOffTheCallersThreadAndReportsWhy) {
  const Scratch s;
  const std::string path = s.write("pfsd.yaml", "service:\n  qos_file: " + kQos + "\n"
                                                "extractor:\n  control_points: 40\n");
  ConfigReloader r(path);
  EXPECT_FALSE(r.take().has_value());
  r.request();
  auto ok = wait_result(r);
  ASSERT_TRUE(ok.has_value());
  ASSERT_TRUE(ok->config.has_value()) << ok->error;
  EXPECT_EQ(ok->config->extractor.control_points, 40);
  EXPECT_EQ(ok->config->service.qos_file, kQos);

  for (const std::string& bad : {std::string(""), std::string("extractor: {degree: 2, degree: 3}\n"),
                                 "service:\n  qos_file: " + s.path("gone.xml").string() + "\n"}) {
    s.write("pfsd.yaml", bad);
    r.request();
    auto no = wait_result(r);
    ASSERT_TRUE(no.has_value());
    EXPECT_FALSE(no->config.has_value());
    EXPECT_TRUE(contains(no->error, path)) << no->error;
  }
}

TEST(ConfigReloader, AReadThatDoesNotEndHoldsOnlyTheReloader) {
  const Scratch s;
  const fs::path fifo = s.path("pfsd.fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // A writer that has not written yet: the read waits for it.
  const int w = ::open(fifo.c_str(), O_RDWR | O_CLOEXEC);
  ASSERT_GE(w, 0);
  {
    ConfigReloader r(fifo.string());
    r.request();
    // request() and take() return while the read waits.
    for (int i = 0; i < 20; ++i) {
      EXPECT_FALSE(r.take().has_value());
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    EXPECT_TRUE(r.busy());
    const std::string text = "service:\n  qos_file: " + kQos + "\nextractor:\n  degree: 3\n";
    ASSERT_EQ(::write(w, text.data(), text.size()), static_cast<ssize_t>(text.size()));
    ::close(w);
    auto done = wait_result(r);
    ASSERT_TRUE(done.has_value());
    ASSERT_TRUE(done->config.has_value()) << done->error;
    EXPECT_EQ(done->config->extractor.degree, 3);
    EXPECT_FALSE(r.busy());
  }
  // Destroyed while the read waits for a writer that never finishes: the read is cancelled.
  const int w2 = ::open(fifo.c_str(), O_RDWR | O_CLOEXEC);
  ASSERT_GE(w2, 0);
  {
    ConfigReloader r(fifo.string());
    r.request();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }  // returns: the destructor did not wait for the writer
  ::close(w2);
}

}  // namespace
}  // namespace pfsd
