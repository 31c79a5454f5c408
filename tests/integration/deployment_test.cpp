// Deployment (docs/deployment.md): what `cmake --install` puts where, the systemd unit, the unit's
// notify contract held by the installed pfsd, the container entry point and profile, and that the
// Dockerfile and compose file stay consistent with what CI runs and builds.
//
// Every test installs the build tree into its own DESTDIR (the way the Dockerfile stages it), so
// nothing on the host changes. DDS domains 180-189 belong to this file.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <optional>
#include <cctype>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "pfsd/config/daemon_config.hpp"
#include "pfsd/formats/scenario_loader.hpp"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const fs::path kSource = PFS_SOURCE_DIR;
const fs::path kBuild = PFS_BINARY_DIR;

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

struct CommandResult {
  int status = -1;  ///< exit status, or -1 when the command did not exit normally
  std::string output;  ///< stdout and stderr
};

CommandResult run(const std::string& command) {
  CommandResult r;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int st = ::pclose(pipe);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

bool have_tool(const std::string& name) {
  return run("command -v " + name + " >/dev/null").status == 0;
}

std::string cache_value(const std::string& key) {
  std::istringstream in(read_text(kBuild / "CMakeCache.txt"));
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key + ":", 0) == 0) return line.substr(line.find('=') + 1);
  }
  return "";
}

/// Where the docs (docs/deployment.md, "Where the files go") say things go for a prefix.
struct Layout {
  fs::path bindir, config_dir, data_dir, doc_dir, unit_dir, sysusers_dir, sysctl_dir;
  explicit Layout(const std::string& prefix) {
    const fs::path p = prefix;
    bindir = p / "bin";
    // GNUInstallDirs: /usr -> /etc, /opt/X -> /etc/opt/X, anything else -> PREFIX/etc.
    if (prefix == "/usr" || prefix == "/usr/") {
      config_dir = "/etc/pfsd";
    } else if (prefix.rfind("/opt/", 0) == 0) {
      config_dir = fs::path("/etc") / p.relative_path() / "pfsd";
    } else {
      config_dir = p / "etc" / "pfsd";
    }
    data_dir = p / "share" / "pfsd";
    doc_dir = p / "share" / "doc" / "pfsd";
    unit_dir = p / "lib" / "systemd" / "system";
    sysusers_dir = p / "lib" / "sysusers.d";
    sysctl_dir = p / "lib" / "sysctl.d";
  }
};

/// A private DESTDIR install of the build tree, removed at the end.
class Staged {
 public:
  Staged() {
    std::string tmpl = (fs::temp_directory_path() / "pfsd-deploy-XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    root_ = tmpl;
  }
  ~Staged() {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  Staged(const Staged&) = delete;
  Staged& operator=(const Staged&) = delete;

  CommandResult install() const {
    return run("DESTDIR=" + shell_quote(root_.string()) + " cmake --install " +
               shell_quote(kBuild.string()));
  }
  /// A path the install names (absolute, as on the target) inside the staging root.
  fs::path at(const fs::path& target) const { return root_ / target.relative_path(); }
  const fs::path& root() const { return root_; }

 private:
  fs::path root_;
};

// The layout checks assume the GNUInstallDirs defaults below the prefix (bin, etc, share);
// a build configured with other relative directories is not what the docs describe.
bool default_gnu_dirs() {
  const std::string bin = cache_value("CMAKE_INSTALL_BINDIR");
  const std::string etc = cache_value("CMAKE_INSTALL_SYSCONFDIR");
  const std::string data = cache_value("CMAKE_INSTALL_DATADIR");
  return (bin.empty() || bin == "bin") && (etc.empty() || etc == "etc") &&
         (data.empty() || data == "share" || data == "DATAROOTDIR");
}

class InstallTest : public ::testing::Test {
 protected:
  void SetUp() override {
    prefix_ = cache_value("CMAKE_INSTALL_PREFIX");
    ASSERT_FALSE(prefix_.empty()) << "no CMAKE_INSTALL_PREFIX in " << kBuild / "CMakeCache.txt";
    if (!default_gnu_dirs()) GTEST_SKIP() << "build uses non-default GNUInstallDirs";
    const CommandResult r = staged_.install();
    ASSERT_EQ(r.status, 0) << r.output;
    install_log_ = r.output;
  }
  Layout layout() const { return Layout(prefix_); }
  void verify_unit(const std::string& name);

  std::string prefix_;
  Staged staged_;
  std::string install_log_;
};

TEST_F(InstallTest, PutsBinariesConfigurationDataAndUnitWhereTheDocsSay) {
  const Layout l = layout();
  for (const char* exe : {"pfsd", "pfsd-radio", "pfs"}) {
    const fs::path p = staged_.at(l.bindir / exe);
    ASSERT_TRUE(fs::is_regular_file(p)) << p;
    EXPECT_NE(fs::status(p).permissions() & fs::perms::owner_exec, fs::perms::none) << p;
  }
  const std::string shipped = read_text(kSource / "config" / "pfsd.yaml");
  ASSERT_FALSE(shipped.empty());
  EXPECT_EQ(read_text(staged_.at(l.config_dir / "pfsd.yaml")), shipped);
  EXPECT_EQ(read_text(staged_.at(l.data_dir / "pfsd.yaml")), shipped);
  EXPECT_EQ(read_text(staged_.at(l.data_dir / "qos" / "pfsd_qos.xml")),
            read_text(kSource / "config" / "qos" / "pfsd_qos.xml"));
  std::size_t scenes = 0;
  for (const auto& e : fs::directory_iterator(kSource / "config" / "scenarios")) {
    if (e.path().extension() != ".yaml") continue;
    ++scenes;
    EXPECT_EQ(read_text(staged_.at(l.data_dir / "scenarios" / e.path().filename())),
              read_text(e.path()))
        << e.path().filename();
  }
  EXPECT_GE(scenes, 6u);
  EXPECT_TRUE(fs::is_regular_file(staged_.at(l.doc_dir / "deployment.md")));

  // The unit runs the installed binary on the installed configuration.
  const std::string unit = read_text(staged_.at(l.unit_dir / "pfsd.service"));
  ASSERT_FALSE(unit.empty());
  const std::string config = (l.config_dir / "pfsd.yaml").string();
  EXPECT_NE(unit.find("\nExecStart=" + (l.bindir / "pfsd").string() + " --config " + config + "\n"),
            std::string::npos)
      << unit;
  EXPECT_NE(unit.find("\nExecStartPre=" + (l.bindir / "pfsd").string() + " --check-config " +
                      config + "\n"),
            std::string::npos);
  EXPECT_NE(unit.find("\nType=notify\n"), std::string::npos);
  EXPECT_NE(unit.find("\nUser=pfsd\n"), std::string::npos);
  // configure_file's @VAR@ (system-call sets such as @system-service have lower-case names).
  // (A plain scan: std::regex trips a GCC 12 false -Wmaybe-uninitialized under the sanitizers.)
  bool unsubstituted = false;
  for (std::size_t at = unit.find('@'); at != std::string::npos; at = unit.find('@', at + 1)) {
    std::size_t end = at + 1;
    while (end < unit.size() && (std::isupper(static_cast<unsigned char>(unit[end])) || unit[end] == '_')) ++end;
    if (end > at + 1 && end < unit.size() && unit[end] == '@') unsubstituted = true;
  }
  EXPECT_FALSE(unsubstituted) << "an unsubstituted @VAR@ is left in the unit";

  // The user the unit runs as is declared for systemd-sysusers.
  const std::string sysusers = read_text(staged_.at(l.sysusers_dir / "pfsd.conf"));
  EXPECT_EQ(sysusers.find("\nu pfsd "), sysusers.find("\nu "));
  EXPECT_NE(sysusers.find("\nu pfsd "), std::string::npos) << sysusers;

  // The socket buffer caps large images need (issue #24), at least pfsd's default request.
  const std::string sysctl = read_text(staged_.at(l.sysctl_dir / "60-pfsd.conf"));
  for (const char* key : {"\nnet.core.rmem_max = ", "\nnet.core.wmem_max = "}) {
    const std::size_t at = sysctl.find(key);
    ASSERT_NE(at, std::string::npos) << sysctl;
    EXPECT_GE(std::stoull(sysctl.substr(at + std::string(key).size())),
              pfsd::in_vehicle_socket_buffer_bytes(pfsd::DaemonConfig{}))
        << key;
  }

  // The deployment page names the same places for the default prefix.
  const std::string doc = read_text(kSource / "docs" / "deployment.md");
  const Layout d("/usr/local");
  for (const fs::path& p : {d.bindir / "pfsd", d.config_dir / "pfsd.yaml", d.data_dir / "qos",
                            d.unit_dir / "pfsd.service", d.sysusers_dir / "pfsd.conf",
                            d.sysctl_dir / "60-pfsd.conf"}) {
    EXPECT_NE(doc.find(p.string()), std::string::npos) << "docs/deployment.md does not say " << p;
  }
  const Layout u("/usr");
  EXPECT_NE(doc.find(u.config_dir.string() + "/pfsd.yaml"), std::string::npos);
}

TEST_F(InstallTest, ReinstallKeepsAnEditedConfiguration) {
  const fs::path config = staged_.at(layout().config_dir / "pfsd.yaml");
  const std::string edited = read_text(config) + "\n# edited on this vehicle\n";
  write_text(config, edited);
  const CommandResult r = staged_.install();
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(read_text(config), edited);
  EXPECT_NE(r.output.find("Kept (exists)"), std::string::npos) << r.output;
  // The new defaults are still installed beside the data.
  EXPECT_EQ(read_text(staged_.at(layout().data_dir / "pfsd.yaml")),
            read_text(kSource / "config" / "pfsd.yaml"));
}

TEST_F(InstallTest, UnitVerifies) {
  if (!have_tool("systemd-analyze")) GTEST_SKIP() << "systemd-analyze is not installed";
  for (const std::string name : {"pfsd", "pfsd-radio"}) verify_unit(name);
}

void InstallTest::verify_unit(const std::string& name) {
  SCOPED_TRACE(name + ".service");
  // verify checks that ExecStart='s binary exists, so point the installed unit at the staged
  // binary (verify --root would also need the host's own units inside the root).
  std::string unit = read_text(staged_.at(layout().unit_dir / (name + ".service")));
  ASSERT_FALSE(unit.empty());
  const std::string installed = (layout().bindir / name).string() + " ";
  const std::string staged = staged_.at(layout().bindir / name).string() + " ";
  std::size_t replaced = 0;
  for (auto at = unit.find(installed); at != std::string::npos;
       at = unit.find(installed, at + staged.size())) {
    unit.replace(at, installed.size(), staged);
    ++replaced;
  }
  EXPECT_EQ(replaced, 2u) << "ExecStartPre= and ExecStart= should both run the installed binary";
  const fs::path dir = staged_.root() / "verify";
  fs::create_directories(dir);
  write_text(dir / (name + ".service"), unit);
  // verify logs anything it dislikes (unknown keys, bad values, missing binaries) and fails on
  // errors; the unit should draw neither.
  const CommandResult r = run("SYSTEMD_LOG_LEVEL=notice systemd-analyze verify --man=no " +
                              shell_quote((dir / (name + ".service")).string()));
  EXPECT_EQ(r.status, 0) << r.output;
  // Only lines about this unit matter (the host's own units may draw warnings of their own).
  std::istringstream lines(r.output);
  std::string line;
  while (std::getline(lines, line)) {
    EXPECT_EQ(line.find(name + ".service"), std::string::npos) << line;
  }
}

// --- the notify contract ------------------------------------------------------------------------

/// A unix datagram socket standing in for systemd's notify socket.
class NotifySocket {
 public:
  explicit NotifySocket(const fs::path& path) : path_(path) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    const std::string p = path.string();
    if (fd_ < 0 || p.size() >= sizeof(addr.sun_path)) throw std::runtime_error("notify socket");
    std::memcpy(addr.sun_path, p.c_str(), p.size() + 1);
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0)
      throw std::runtime_error("bind notify socket: " + std::string(std::strerror(errno)));
  }
  ~NotifySocket() {
    if (fd_ >= 0) ::close(fd_);
  }
  NotifySocket(const NotifySocket&) = delete;
  NotifySocket& operator=(const NotifySocket&) = delete;

  /// The next datagram, or nothing after timeout.
  std::optional<std::string> receive(std::chrono::milliseconds timeout) const {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(timeout.count())) <= 0) return std::nullopt;
    std::array<char, 4096> buf{};
    const ssize_t n = ::recv(fd_, buf.data(), buf.size(), 0);
    if (n < 0) return std::nullopt;
    return std::string(buf.data(), static_cast<std::size_t>(n));
  }

 private:
  fs::path path_;
  int fd_ = -1;
};

// A sanitizer build runs pfsd several times slower; its time bounds (the watchdog interval, the
// observation window, the stop deadline) are stretched alike, so the checks keep their meaning.
#if defined(__SANITIZE_ADDRESS__)
constexpr int kSlowdown = 3;
#else
constexpr int kSlowdown = 1;
#endif

bool has_line(const std::string& message, const std::string& line) {
  std::istringstream in(message);
  std::string l;
  while (std::getline(in, l)) {
    if (l == line) return true;
  }
  return false;
}

/// Starts `argv` with `env` as its whole environment; stdout and stderr go to `log`.
pid_t spawn(const std::vector<std::string>& argv, const std::vector<std::string>& env,
            const fs::path& log) {
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  FILE* out = std::freopen(log.c_str(), "w", stdout);
  if (out != nullptr) ::dup2(::fileno(stdout), STDERR_FILENO);
  std::vector<char*> a, e;
  for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
  for (const auto& s : env) e.push_back(const_cast<char*>(s.c_str()));
  a.push_back(nullptr);
  e.push_back(nullptr);
  ::execve(a[0], a.data(), e.data());
  std::_Exit(127);
}

/// Waits for `pid` up to `timeout`; the exit status, or nothing when it is still running.
std::optional<int> wait_exit(pid_t pid, std::chrono::milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  while (true) {
    int st = 0;
    const pid_t r = ::waitpid(pid, &st, WNOHANG);
    if (r == pid) return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    if (Clock::now() >= until) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

TEST_F(InstallTest, InstalledPfsdHoldsTheUnitsNotifyContract) {
  const Layout l = layout();
  const fs::path work = staged_.root() / "run";
  fs::create_directories(work);
  // Loopback only and a domain of this file's own; the QoS profiles are the installed ones (an
  // installed pfsd finds them by itself only under the configured prefix, which is not this).
  const fs::path config = work / "pfsd.yaml";
  write_text(config, "service:\n"
                     "  vehicle_id: 181\n"
                     "  domain_id: 181\n"
                     "  transport: loopback\n"
                     "  qos_file: \"" + staged_.at(l.data_dir / "qos" / "pfsd_qos.xml").string() +
                     "\"\n"
                     "v2v:\n"
                     "  domain_id: 181\n");
  const NotifySocket notify(work / "notify.sock");
  std::vector<std::string> env = {"NOTIFY_SOCKET=" + (work / "notify.sock").string(),
                                  // WATCHDOG_PID is left unset: sd_watchdog_enabled() then
                                  // accepts the interval for whichever process reads it.
                                  "WATCHDOG_USEC=" + std::to_string(200000 * kSlowdown),
                                  "PATH=/usr/bin:/bin"};
  for (const char* keep : {"UBSAN_OPTIONS", "LSAN_OPTIONS", "HOME"}) {
    if (const char* v = std::getenv(keep)) env.push_back(std::string(keep) + "=" + v);
  }
  // Debian's Fast DDS 2.9.1 (built with statistics) frees each DataReader's StatisticsReaderImpl
  // through its RTPSReader base with the base's size, which AddressSanitizer reports as a
  // new-delete-type-mismatch inside the library when pfsd deletes its readers at stop. That check
  // alone is turned off for the child; every other sanitizer check stays on.
  const char* asan = std::getenv("ASAN_OPTIONS");
  env.push_back(std::string("ASAN_OPTIONS=") + (asan != nullptr && *asan != '\0' ? asan + std::string(":") : "") +
                "new_delete_type_mismatch=0");
  const fs::path log = work / "pfsd.log";
  const pid_t pid = spawn({staged_.at(l.bindir / "pfsd").string(), "--config", config.string()},
                          env, log);
  ASSERT_GT(pid, 0);
  struct Reaper {  // never leave the daemon behind when an assertion returns early
    pid_t pid;
    ~Reaper() {
      if (!wait_exit(pid, std::chrono::milliseconds(0))) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, nullptr, 0);
      }
    }
  } reaper{pid};

  // READY=1 once the entities exist (generous: a sanitizer build starts slowly).
  bool ready = false;
  bool status_line = false;
  const auto ready_until = Clock::now() + std::chrono::seconds(30);
  while (!ready && Clock::now() < ready_until) {
    const auto m = notify.receive(std::chrono::milliseconds(200));
    if (!m) {
      ASSERT_FALSE(wait_exit(pid, std::chrono::milliseconds(0)).has_value())
          << "pfsd exited before READY=1:\n" << read_text(log);
      continue;
    }
    ready = has_line(*m, "READY=1");
    status_line = status_line || m->find("STATUS=") != std::string::npos;
  }
  ASSERT_TRUE(ready) << read_text(log);
  EXPECT_TRUE(status_line) << "READY=1 should come with a STATUS= line";

  // WATCHDOG=1 from the pipeline loop every WATCHDOG_USEC/4 = 50 ms: over 1 s that is about 20;
  // systemd would kill the service after 200 ms without one.
  std::vector<Clock::time_point> kicks;
  const auto watch_until = Clock::now() + std::chrono::seconds(1) * kSlowdown;
  while (Clock::now() < watch_until) {
    const auto m = notify.receive(std::chrono::milliseconds(50));
    if (m && has_line(*m, "WATCHDOG=1")) kicks.push_back(Clock::now());
  }
  ASSERT_GE(kicks.size(), 8u) << read_text(log);
  EXPECT_LE(kicks.size(), 60u) << "the watchdog is fed far more often than WATCHDOG_USEC/4";
  double longest_gap_ms = 0.0;
  for (std::size_t i = 1; i < kicks.size(); ++i) {
    longest_gap_ms = std::max(
        longest_gap_ms,
        std::chrono::duration<double, std::milli>(kicks[i] - kicks[i - 1]).count());
  }
  EXPECT_LT(longest_gap_ms, 200.0 * kSlowdown)
      << "a gap this long would have tripped systemd's watchdog";

  // SIGHUP: RELOADING=1, then READY=1 again (the unit's ExecReload).
  ASSERT_EQ(::kill(pid, SIGHUP), 0);
  bool reloading = false, ready_again = false;
  const auto reload_until = Clock::now() + std::chrono::seconds(10);
  while (!ready_again && Clock::now() < reload_until) {
    const auto m = notify.receive(std::chrono::milliseconds(100));
    if (!m) continue;
    reloading = reloading || has_line(*m, "RELOADING=1");
    ready_again = reloading && has_line(*m, "READY=1");
  }
  EXPECT_TRUE(reloading);
  EXPECT_TRUE(ready_again);

  // SIGTERM: STOPPING=1 and a clean exit within a second.
  const auto stop_deadline = std::chrono::milliseconds(1000) * kSlowdown;
  const auto term_at = Clock::now();
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  bool stopping = false;
  while (!stopping && Clock::now() - term_at < stop_deadline) {
    const auto m = notify.receive(std::chrono::milliseconds(20));
    stopping = m && has_line(*m, "STOPPING=1");
  }
  EXPECT_TRUE(stopping) << read_text(log);
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
      stop_deadline - (Clock::now() - term_at));
  const auto code = wait_exit(pid, std::max(left, std::chrono::milliseconds(0)));
  ASSERT_TRUE(code.has_value()) << "pfsd did not exit within " << stop_deadline.count()
                                << " ms of SIGTERM";
  EXPECT_EQ(*code, 0) << read_text(log);
}

// --- container ----------------------------------------------------------------------------------

/// Runs docker/entrypoint.sh with the variables in `vars` (and the installed tools on PATH).
CommandResult entrypoint(const Staged& staged, const Layout& l, const std::string& vars,
                         const std::string& args) {
  return run("env PATH=" + shell_quote(staged.at(l.bindir).string()) + ":/usr/bin:/bin " +
             "PFSD_DATADIR=" + shell_quote(staged.at(l.data_dir).string()) + " " +
             "PFSD_RUNTIME_DIR=" + shell_quote((staged.root() / "runtime").string()) + " " + vars +
             " sh " + shell_quote((kSource / "docker" / "entrypoint.sh").string()) + " " + args);
}

TEST_F(InstallTest, ContainerProfileAndEntrypointRenderAValidConfiguration) {
  const Layout l = layout();
  const fs::path pfsd = staged_.at(l.bindir / "pfsd");
  const fs::path profile = kSource / "docker" / "pfsd-container.yaml";
  // What the Dockerfile's last RUN checks.
  CommandResult r = run(shell_quote(pfsd.string()) + " --check-config " + shell_quote(profile.string()));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(YAML::LoadFile(profile.string())["service"]["transport"].as<std::string>(), "udp")
      << "shared memory does not cross containers: the container profile is UDP only";

  // Overrides into the profile (a partial file) and into the full shipped defaults.
  for (const fs::path& base : {profile, kSource / "config" / "pfsd.yaml"}) {
    const std::string vars = "PFSD_CONFIG=" + shell_quote(base.string()) +
                             " PFSD_VEHICLE_ID=7 PFSD_DOMAIN_ID=182 PFSD_V2V_DOMAIN_ID=183"
                             " PFSD_V2V_BANDWIDTH=20000 PFSD_DEBUG_GRID=true PFSD_LOG_LEVEL=debug"
                             " PFSD_V2V_INTERFACES=lo";
    r = entrypoint(staged_, l, vars, "render-config");
    ASSERT_EQ(r.status, 0) << r.output;
    const fs::path rendered = staged_.root() / "rendered.yaml";
    write_text(rendered, r.output);
    const CommandResult check =
        run(shell_quote(pfsd.string()) + " --check-config " + shell_quote(rendered.string()));
    EXPECT_EQ(check.status, 0) << check.output << "\n" << r.output;
    const YAML::Node y = YAML::LoadFile(rendered.string());
    EXPECT_EQ(y["service"]["vehicle_id"].as<int>(), 7) << base;
    EXPECT_EQ(y["service"]["domain_id"].as<int>(), 182) << base;
    EXPECT_EQ(y["service"]["debug_grid"].as<bool>(), true) << base;
    EXPECT_EQ(y["service"]["log_level"].as<std::string>(), "debug") << base;
    EXPECT_EQ(y["v2v"]["domain_id"].as<int>(), 183) << base;
    EXPECT_EQ(y["v2v"]["bandwidth_bytes_per_s"].as<int>(), 20000) << base;
    EXPECT_EQ(y["v2v"]["interfaces"].as<std::string>(), "lo") << base;
    // Everything else is the file's own.
    const YAML::Node original = YAML::LoadFile(base.string());
    EXPECT_EQ(y["service"]["transport"].as<std::string>(),
              original["service"]["transport"].as<std::string>());
  }

  // A file lacking the sections gets them appended.
  const fs::path bare = staged_.root() / "bare.yaml";
  write_text(bare, "# nothing but a comment\nextractor:\n  degree: 2\n");
  r = entrypoint(staged_, l, "PFSD_CONFIG=" + shell_quote(bare.string()) + " PFSD_VEHICLE_ID=9",
                 "render-config");
  ASSERT_EQ(r.status, 0) << r.output;
  const YAML::Node y = YAML::Load(r.output);
  EXPECT_EQ(y["service"]["vehicle_id"].as<int>(), 9) << r.output;
  EXPECT_EQ(y["extractor"]["degree"].as<int>(), 2);

  // Malformed variables never reach the file.
  for (const char* bad : {"PFSD_VEHICLE_ID='1; rm -rf /'", "PFSD_DOMAIN_ID=-1",
                          "PFSD_TRANSPORT=shm", "PFSD_DEBUG_GRID=yes",
                          "PFSD_V2V_INTERFACES='eth0; rm -rf /'"}) {
    r = entrypoint(staged_, l, std::string("PFSD_CONFIG=") + shell_quote(profile.string()) + " " + bad,
                   "render-config");
    EXPECT_EQ(r.status, 2) << bad << ": " << r.output;
  }
  // pfsd itself rejects a value out of range with status 2 (domain ids end at 232).
  r = entrypoint(staged_, l, "PFSD_CONFIG=" + shell_quote(profile.string()) + " PFSD_DOMAIN_ID=999",
                 "render-config");
  ASSERT_EQ(r.status, 0);
  const fs::path out_of_range = staged_.root() / "range.yaml";
  write_text(out_of_range, r.output);
  EXPECT_EQ(run(shell_quote(pfsd.string()) + " --check-config " + shell_quote(out_of_range.string()))
                .status,
            2);
  // A radio interface this host does not have: status 2, with the interfaces there are.
  r = entrypoint(staged_, l,
                 "PFSD_CONFIG=" + shell_quote(profile.string()) + " PFSD_V2V_INTERFACES=nosuch0",
                 "render-config");
  ASSERT_EQ(r.status, 0);
  const fs::path no_radio = staged_.root() / "no-radio.yaml";
  write_text(no_radio, r.output);
  const CommandResult missing =
      run(shell_quote(pfsd.string()) + " --check-config " + shell_quote(no_radio.string()));
  EXPECT_EQ(missing.status, 2) << missing.output;
  EXPECT_NE(missing.output.find("nosuch0"), std::string::npos) << missing.output;
  EXPECT_NE(missing.output.find("lo (127.0.0.1)"), std::string::npos) << missing.output;
}

TEST_F(InstallTest, EntrypointMovesTheSimulatedVehiclesStart) {
  const Layout l = layout();
  CommandResult r = entrypoint(staged_, l,
                               "PFS_SIM_SCENE=inner_city PFS_SIM_START_X_M=250 "
                               "PFS_SIM_START_Y_M=1.75 PFS_SIM_START_YAW_DEG=180",
                               "render-scene");
  ASSERT_EQ(r.status, 0) << r.output;
  const fs::path scene = staged_.root() / "inner_city.yaml";
  write_text(scene, r.output);
  const pfs::sim::Scenario moved = pfsd::load_scenario(scene.string());
  const pfs::sim::Scenario original =
      pfsd::load_scenario((kSource / "config" / "scenarios" / "inner_city.yaml").string());
  EXPECT_DOUBLE_EQ(moved.ego.start_pose_in_world.x_m, 250.0);
  EXPECT_DOUBLE_EQ(moved.ego.start_pose_in_world.y_m, 1.75);
  EXPECT_NEAR(std::abs(moved.ego.start_pose_in_world.yaw_rad), std::numbers::pi, 1e-9);
  EXPECT_EQ(moved.duration_s, original.duration_s);
  EXPECT_EQ(moved.radars.size(), original.radars.size());

  // Without a start, the scene is the shipped one, byte for byte.
  r = entrypoint(staged_, l, "PFS_SIM_SCENE=inner_city", "render-scene");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output, read_text(kSource / "config" / "scenarios" / "inner_city.yaml"));

  r = entrypoint(staged_, l, "PFS_SIM_SCENE=inner_city PFS_SIM_START_X_M='1; echo'",
                 "render-scene");
  EXPECT_EQ(r.status, 2) << r.output;
  r = entrypoint(staged_, l, "PFS_SIM_SCENE=no_such_scene", "render-scene");
  EXPECT_EQ(r.status, 2) << r.output;
}

// --- Dockerfile and compose file ----------------------------------------------------------------

std::vector<std::string> split_words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> w;
  std::string x;
  while (in >> x) w.push_back(x);
  return w;
}

/// The Dockerfile as instructions (continuation lines joined), comments dropped.
std::vector<std::string> dockerfile_instructions() {
  std::istringstream in(read_text(kSource / "docker" / "Dockerfile"));
  std::vector<std::string> out;
  std::string line, cur;
  while (std::getline(in, line)) {
    if (cur.empty() && (line.empty() || line[0] == '#')) continue;
    const bool more = !line.empty() && line.back() == '\\';
    cur += more ? line.substr(0, line.size() - 1) + " " : line;
    if (!more) {
      out.push_back(cur);
      cur.clear();
    }
  }
  return out;
}

TEST(DockerfileTest, BuildStageRunsOnlyWhatCiRuns) {
  std::vector<std::string> build_runs;
  bool in_build = false;
  for (const std::string& ins : dockerfile_instructions()) {
    if (ins.rfind("FROM ", 0) == 0) in_build = ins.find(" AS build") != std::string::npos;
    if (in_build && ins.rfind("RUN ", 0) == 0) build_runs.push_back(ins.substr(4));
  }
  const std::vector<std::string> expected = {"scripts/install-deps", "scripts/build build",
                                             "DESTDIR=/staging cmake --install build"};
  EXPECT_EQ(build_runs, expected);
  // ...and CI (scripts/test, run by .ci/run) runs the first two the same way.
  const std::string ci = read_text(kSource / "scripts" / "test");
  EXPECT_NE(ci.find("\nscripts/install-deps\n"), std::string::npos);
  EXPECT_NE(ci.find("\nscripts/build build\n"), std::string::npos);
  // The runtime copies the staged default prefix, which the entry point's PFSD_DATADIR assumes.
  EXPECT_NE(read_text(kSource / "docker" / "Dockerfile").find("COPY --from=build /staging/usr/local/ /usr/local/"),
            std::string::npos);
  EXPECT_NE(read_text(kSource / "docker" / "entrypoint.sh").find("/usr/local/share/pfsd"),
            std::string::npos);
}

TEST_F(InstallTest, RuntimeImagePackagesProvideEveryLibraryTheBinariesNeed) {
  if (!have_tool("dpkg-query") || !have_tool("readelf") || !have_tool("ldd"))
    GTEST_SKIP() << "needs dpkg-query, readelf and ldd (a Debian host)";
  // The package list between the markers of the runtime stage.
  const std::string df = read_text(kSource / "docker" / "Dockerfile");
  const auto b = df.find("# BEGIN runtime packages");
  const auto e = df.find("# END runtime packages");
  ASSERT_NE(b, std::string::npos);
  ASSERT_NE(e, std::string::npos);
  std::set<std::string> packages;
  bool after_install = false;
  for (const std::string& w : split_words(df.substr(b, e - b))) {
    if (w == "--no-install-recommends") {
      after_install = true;
      continue;
    }
    if (w == "&&") after_install = false;
    if (after_install && w != "\\" && w[0] != '-') packages.insert(w);
  }
  ASSERT_GE(packages.size(), 5u);
  // In every Debian base image (essential or required by apt).
  const std::set<std::string> base = {"libc6", "libstdc++6", "libgcc-s1"};
  // apt installs the listed packages' dependencies too (a sanitizer build, for one, links some of
  // them directly, e.g. Fast DDS's libssl3).
  std::set<std::string> dependencies;
  {
    std::string q = "dpkg-query -W -f='${Depends}, ${Pre-Depends}\\n'";
    for (const std::string& p : packages) q += " " + shell_quote(p);
    const CommandResult deps = run(q);
    std::string token;
    std::istringstream all(deps.output);
    while (std::getline(all, token, ',')) {
      std::istringstream alternatives(token);
      std::string alt;
      while (std::getline(alternatives, alt, '|')) {
        std::istringstream words(alt);
        std::string name;
        if (words >> name) dependencies.insert(name.substr(0, name.find(':')));
      }
    }
  }

  // Each needed library of both binaries, resolved to a file by ldd.
  struct Needed {
    std::string exe, soname, path;
  };
  std::vector<Needed> needed_libs;
  for (const char* exe : {"pfsd", "pfsd-radio", "pfs"}) {
    const fs::path bin = staged_.at(layout().bindir / exe);
    const CommandResult needed = run("readelf -d " + shell_quote(bin.string()));
    ASSERT_EQ(needed.status, 0) << needed.output;
    const CommandResult resolved = run("ldd " + shell_quote(bin.string()));
    ASSERT_EQ(resolved.status, 0) << resolved.output;
    std::istringstream lines(needed.output);
    std::string line;
    std::size_t count = 0;
    while (std::getline(lines, line)) {
      if (line.find("(NEEDED)") == std::string::npos) continue;
      const auto o = line.find('[');
      const auto c = line.find(']');
      const std::string soname = line.substr(o + 1, c - o - 1);
      // Sanitizer runtimes appear only in a sanitizer build, never in the image's.
      if (soname.rfind("libasan", 0) == 0 || soname.rfind("libubsan", 0) == 0) continue;
      const auto at = resolved.output.find(soname + " => ");
      ASSERT_NE(at, std::string::npos) << soname << " not resolved:\n" << resolved.output;
      const auto path_begin = at + soname.size() + 4;
      needed_libs.push_back({exe, soname,
                             resolved.output.substr(
                                 path_begin, resolved.output.find(' ', path_begin) - path_begin)});
      ++count;
    }
    EXPECT_GE(count, 5u) << exe << " links fewer libraries than pfsd's stack:\n" << needed.output;
  }
  // One dpkg-query for all of them (each call reads the whole database). Merged /usr: the
  // database may list a file under /lib or /usr/lib, so ask for every spelling.
  std::string query = "dpkg-query -S";
  for (const Needed& n : needed_libs) {
    for (const std::string& candidate :
         {n.path, n.path.rfind("/usr/", 0) == 0 ? n.path.substr(4) : "/usr" + n.path,
          fs::canonical(n.path).string()}) {
      query += " " + shell_quote(candidate);
    }
  }
  const CommandResult owners = run(query);  // non-zero when some spelling is unknown: fine
  std::map<std::string, std::string> owner_of;  // path -> package
  std::istringstream lines(owners.output);
  std::string line;
  while (std::getline(lines, line)) {
    const auto sep = line.find(": /");
    if (sep == std::string::npos) continue;
    const std::string pkg = line.substr(0, line.find(':'));
    owner_of[line.substr(sep + 2)] = pkg.substr(0, pkg.find(','));
  }
  for (const Needed& n : needed_libs) {
    std::string owner;
    for (const std::string& candidate :
         {n.path, n.path.rfind("/usr/", 0) == 0 ? n.path.substr(4) : "/usr" + n.path,
          fs::canonical(n.path).string()}) {
      if (owner.empty() && owner_of.count(candidate)) owner = owner_of.at(candidate);
    }
    ASSERT_FALSE(owner.empty()) << "no package owns " << n.path << " (" << n.soname << "):\n"
                                << owners.output;
    EXPECT_TRUE(packages.count(owner) > 0 || base.count(owner) > 0 ||
                dependencies.count(owner) > 0)
        << n.exe << " needs " << n.soname << " from " << owner
        << ", which the runtime stage of docker/Dockerfile does not install";
  }
}

/// A compose mapping with YAML merge keys (<<) resolved, which yaml-cpp leaves to the reader.
std::map<std::string, std::string> env_of(const YAML::Node& service) {
  std::map<std::string, std::string> env;
  const YAML::Node e = service["environment"];
  if (!e) return env;
  for (const auto& kv : e) {
    if (kv.first.as<std::string>() == "<<") {
      for (const auto& m : kv.second) env[m.first.as<std::string>()] = m.second.as<std::string>();
    }
  }
  for (const auto& kv : e) {
    if (kv.first.as<std::string>() != "<<") env[kv.first.as<std::string>()] = kv.second.as<std::string>();
  }
  return env;
}

TEST(ComposeTest, VehiclesHaveDistinctIdsAndDomainsAndShareTheV2vDomain) {
  const YAML::Node compose = YAML::LoadFile((kSource / "docker" / "compose.yaml").string());
  const YAML::Node services = compose["services"];
  ASSERT_TRUE(services.IsMap());
  std::set<std::string> ids, domains, v2v_domains;
  std::size_t vehicles = 0, sims = 0;
  for (const auto& kv : services) {
    const std::string name = kv.first.as<std::string>();
    const auto env = env_of(kv.second);
    if (name.rfind("pfsd-", 0) == 0) {
      ++vehicles;
      ASSERT_TRUE(env.count("PFSD_VEHICLE_ID") && env.count("PFSD_DOMAIN_ID")) << name;
      EXPECT_TRUE(ids.insert(env.at("PFSD_VEHICLE_ID")).second) << name << ": vehicle id reused";
      EXPECT_TRUE(domains.insert(env.at("PFSD_DOMAIN_ID")).second) << name << ": domain reused";
      v2v_domains.insert(env.count("PFSD_V2V_DOMAIN_ID") ? env.at("PFSD_V2V_DOMAIN_ID") : "profile");
    } else if (name.rfind("sim-", 0) == 0) {
      ++sims;
      const std::string vehicle = "pfsd-" + name.substr(4);
      ASSERT_TRUE(services[vehicle]) << name << " has no " << vehicle;
      EXPECT_EQ(kv.second["network_mode"].as<std::string>(), "service:" + vehicle);
      EXPECT_EQ(env.at("PFSD_DOMAIN_ID"), env_of(services[vehicle]).at("PFSD_DOMAIN_ID"))
          << name << " must publish on its own vehicle's domain";
      ASSERT_TRUE(env.count("PFS_SIM_START_X_M")) << name;
    }
  }
  EXPECT_GE(vehicles, 2u);
  EXPECT_EQ(sims, vehicles);
  ASSERT_EQ(v2v_domains.size(), 1u) << "every vehicle must be on the same V2V domain";
  EXPECT_EQ(domains.count(*v2v_domains.begin()), 0u)
      << "an in-vehicle domain equal to the V2V domain would mix sensor streams into V2V";
}

}  // namespace
