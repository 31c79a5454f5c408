// Sub-commands of the `pfs` tool. Each add_*_command adds its sub-command to `app`; when the
// sub-command is chosen, its callback runs it and stores the process exit status in `exit_code`.
#pragma once

#include <CLI/CLI.hpp>

namespace pfsd::cli {

/// Exit statuses shared by pfs and pfsd.
enum ExitStatus : int {
  kExitOk = 0,
  kExitFailure = 1,      ///< the work failed (bad input data, runtime error)
  kExitConfigError = 2,  ///< bad configuration or command line
};

void add_version_command(CLI::App& app, int& exit_code);
void add_extract_command(CLI::App& app, int& exit_code);
void add_echo_command(CLI::App& app, int& exit_code);
void add_view_command(CLI::App& app, int& exit_code);
void add_sim_command(CLI::App& app, int& exit_code);  ///< `pfs sim` (service/src/cli/cli_sim.cpp)
void add_record_command(CLI::App& app, int& exit_code);  ///< `pfs record` (cli_record.cpp)
void add_replay_command(CLI::App& app, int& exit_code);  ///< `pfs replay` (cli_replay.cpp)
/// `pfs convert carmen|comma2k19` (service/src/cli/cli_convert.cpp)
void add_convert_command(CLI::App& app, int& exit_code);
void add_eval_command(CLI::App& app, int& exit_code);  ///< `pfs eval-real` (cli_eval.cpp)
/// `pfs eval-coop` (cli_eval_coop.cpp)
void add_eval_coop_command(CLI::App& app, int& exit_code);

}  // namespace pfsd::cli
