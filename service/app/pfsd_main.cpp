// pfsd: the PFS map daemon. Thin: read and check the configuration and its QoS file (exit 2 before
// any DDS entity exists when either is wrong), build the daemon, run its pipeline until SIGTERM/SIGINT.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <iostream>

#include "pfsd/daemon/daemon.hpp"
#include "pfsd/config/daemon_config.hpp"
#include "pfsd/config/qos_check.hpp"
#include "pfsd/config/yaml_reader.hpp"

int main(int argc, char** argv) {
  CLI::App app{"pfsd: Parametric Free Space maps from radar, stereo and ego-motion, over DDS"};
  std::string config_path;
  std::string check_path;
  bool print_reference = false;
  bool print_defaults = false;
  bool version = false;
  app.add_option("-c,--config", config_path, "configuration file (YAML), e.g. config/pfsd.yaml");
  app.add_option("--check-config", check_path, "check a configuration file and exit");
  app.add_flag("--print-config-reference", print_reference,
               "print the reference of every configuration key (Markdown) and exit");
  app.add_flag("--print-default-config", print_defaults,
               "print the default configuration (YAML) and exit");
  app.add_flag("--version", version, "print the version and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (version) {
    std::cout << "pfsd " << PFS_VERSION << '\n';
    return 0;
  }
  if (print_reference) {
    std::cout << pfsd::config_reference_markdown();
    return 0;
  }
  if (print_defaults) {
    std::cout << pfsd::default_config_yaml();
    return 0;
  }
  // Everything that can be checked without DDS is checked before any entity exists: the file
  // (readable, not a directory, not too large, not empty, no duplicate keys), every key, and the
  // QoS profiles file with the profiles this configuration needs. Anything else thrown while
  // reading is a broken configuration too: exit status 2, never an abort.
  const auto load = [](const std::string& path) {
    pfsd::DaemonConfig c = pfsd::load_daemon_config(path);
    pfsd::resolve_and_check_qos(c, pfsd::QosCheck::kLoad);
    return c;
  };
  if (!check_path.empty()) {
    try {
      load(check_path);
      std::cout << check_path << ": ok\n";
      return 0;
    } catch (const std::exception& e) {
      std::cerr << "pfsd: " << e.what() << '\n';
      return 2;
    }
  }
  if (config_path.empty()) {
    std::cerr << "pfsd: --config FILE is required (the defaults ship as config/pfsd.yaml)\n";
    return 2;
  }

  pfsd::DaemonConfig config;
  try {
    config = load(config_path);
  } catch (const std::exception& e) {
    std::cerr << "pfsd: " << e.what() << '\n';
    return 2;
  }
  spdlog::set_level(spdlog::level::from_str(config.service.log_level));
  spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");

  pfsd::SignalFlags flags;
  pfsd::install_signal_handlers(flags);
  try {
    pfsd::Daemon daemon(std::move(config), flags);
    return daemon.run();
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
