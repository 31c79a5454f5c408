#include <iostream>

#include "pfsd/cli/cli.hpp"

namespace pfsd::cli {

void add_version_command(CLI::App& app, int& exit_code) {
  CLI::App* sub = app.add_subcommand("version", "Print the version of pfs and pfsd");
  sub->callback([&exit_code] {
    std::cout << "pfs " << PFS_VERSION << '\n';
    exit_code = kExitOk;
  });
}

}  // namespace pfsd::cli
