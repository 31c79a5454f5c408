// `pfs extract`: placeholder until the extractor lands (issue: PFS extraction).
#include <iostream>

#include "pfsd/cli.hpp"

namespace pfsd::cli {

void add_extract_command(CLI::App& app, int& exit_code) {
  CLI::App* sub = app.add_subcommand("extract", "Extract a PFS map from an occupancy grid file");
  sub->callback([&exit_code] {
    std::cerr << "pfs extract: not implemented yet\n";
    exit_code = kExitFailure;
  });
}

}  // namespace pfsd::cli
