// pfs: the command-line tool of pfsd, with sub-commands the way git or ros2 have them.
#include <exception>
#include <iostream>

#include "pfsd/cli/cli.hpp"
#include "pfsd/config/yaml_reader.hpp"

int main(int argc, char** argv) {
  CLI::App app{"pfs: tools for Parametric Free Space maps (extract, simulate, inspect, record, replay)"};
  app.require_subcommand(1);
  int exit_code = pfsd::cli::kExitOk;
  pfsd::cli::add_version_command(app, exit_code);
  pfsd::cli::add_extract_command(app, exit_code);
  pfsd::cli::add_echo_command(app, exit_code);
  pfsd::cli::add_view_command(app, exit_code);
  pfsd::cli::add_sim_command(app, exit_code);
  pfsd::cli::add_record_command(app, exit_code);
  pfsd::cli::add_replay_command(app, exit_code);
  pfsd::cli::add_convert_command(app, exit_code);
  pfsd::cli::add_eval_command(app, exit_code);
  pfsd::cli::add_eval_coop_command(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // app.exit prints the message; CLI11's own codes (105, 106, ...) are not ours: a bad
    // command line is kExitConfigError, --help stays 0.
    return app.exit(e) == 0 ? pfsd::cli::kExitOk : pfsd::cli::kExitConfigError;
  } catch (const pfsd::ConfigError& e) {
    std::cerr << "pfs: configuration error: " << e.what() << '\n';
    return pfsd::cli::kExitConfigError;
  } catch (const std::exception& e) {
    std::cerr << "pfs: error: " << e.what() << '\n';
    return pfsd::cli::kExitFailure;
  }
  return exit_code;
}
