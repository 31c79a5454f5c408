// pfsd-radio: the radio side of pfsd in a process of its own (v2v.radio: separate). Started with
// the same configuration file as pfsd; exit status 2 when the file is wrong or does not ask for a
// separate radio, before any DDS entity exists.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <iostream>

#include "pfsd/config/daemon_config.hpp"
#include "pfsd/config/qos_check.hpp"
#include "pfsd/daemon/lifecycle.hpp"
#include "pfsd/radio/radio.hpp"

int main(int argc, char** argv) {
  CLI::App app{"pfsd-radio: the V2V side of pfsd in a process of its own (v2v.radio: separate)"};
  std::string config_path;
  std::string check_path;
  bool version = false;
  app.add_option("-c,--config", config_path, "pfsd's configuration file (YAML)");
  app.add_option("--check-config", check_path, "check a configuration file and exit");
  app.add_flag("--version", version, "print the version and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (version) {
    std::cout << "pfsd-radio " << PFS_VERSION << '\n';
    return 0;
  }
  const auto load = [](const std::string& path) {
    pfsd::DaemonConfig c = pfsd::load_daemon_config(path);
    pfsd::resolve_and_check_qos(c, pfsd::QosCheck::kLoad);
    if (!c.v2v.enabled || c.v2v.radio != "separate") {
      throw std::invalid_argument(path +
                                  ": v2v.enabled must be true and v2v.radio \"separate\" for "
                                  "pfsd-radio (with v2v.radio: in_process pfsd owns the V2V side)");
    }
    return c;
  };
  const std::string& path = check_path.empty() ? config_path : check_path;
  if (path.empty()) {
    std::cerr << "pfsd-radio: --config FILE is required (pfsd's own file)\n";
    return 2;
  }
  pfsd::DaemonConfig config;
  try {
    config = load(path);
  } catch (const std::exception& e) {
    std::cerr << "pfsd-radio: " << e.what() << '\n';
    return 2;
  }
  if (!check_path.empty()) {
    std::cout << check_path << ": ok\n";
    return 0;
  }
  spdlog::set_level(spdlog::level::from_str(config.service.log_level));
  spdlog::set_pattern("[%H:%M:%S.%e] [radio] [%^%l%$] %v");
  pfsd::SignalFlags flags;
  pfsd::install_signal_handlers(flags);
  try {
    pfsd::Radio radio(std::move(config), flags);
    return radio.run();
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
