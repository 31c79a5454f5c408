// pfsd: the PFS map daemon. Thin: read and check the configuration (exit 2 before any DDS entity
// exists when it is wrong), build the daemon, run its pipeline until SIGTERM/SIGINT.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <iostream>

#include "pfsd/daemon/daemon.hpp"
#include "pfsd/config/daemon_config.hpp"
#include "pfsd/formats/data_files.hpp"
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
  if (!check_path.empty()) {
    try {
      pfsd::load_daemon_config(check_path);
      std::cout << check_path << ": ok\n";
      return 0;
    } catch (const pfsd::ConfigError& e) {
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
    config = pfsd::load_daemon_config(config_path);
    if (config.service.qos_file.empty()) {
      const auto shipped = pfsd::find_data_file("qos/pfsd_qos.xml");
      if (!shipped) throw pfsd::ConfigError(config_path, 0, "service.qos_file",
                                            "no qos_file given and the shipped one is not found");
      config.service.qos_file = *shipped;
    } else {
      config.service.qos_file = pfsd::resolve_relative_to(config.service.qos_file, config_path);
    }
  } catch (const pfsd::ConfigError& e) {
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
