// pfs eval-real: the extractor on the real validation set of issue #19 (pfsd/eval/real_set.hpp),
// one line per window and mean / worst per half, against the least-squares baseline.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "pfsd/cli/cli.hpp"
#include "pfsd/config/extractor_config.hpp"
#include "pfsd/eval/real_set.hpp"

namespace pfsd::cli {
namespace {

struct EvalArgs {
  std::string split = std::string(PFS_SOURCE_CONFIG_DIR) + "/../tests/fixtures/real/split.yaml";
  std::string shared = std::string(PFS_SOURCE_CONFIG_DIR) + "/../../shared";
  std::string fixtures = std::string(PFS_SOURCE_CONFIG_DIR) + "/../tests/fixtures";
  std::string config;
  double propose_spacing_m = 0.0;
  std::string propose_source = "campus";
  int repeats = 5;
};

int run_eval(const EvalArgs& a) {
  try {
    const eval::DataDirs dirs{a.shared, a.fixtures};
    if (a.propose_spacing_m > 0.0) {
      // Poses for writing a split file once (the split itself is committed, never regenerated).
      for (const pfs::Pose2& p : eval::path_poses(a.propose_source, dirs, a.propose_spacing_m))
        std::printf("  - [%s, %.2f, %.2f, %.3f, ?]\n", a.propose_source.c_str(), p.x_m, p.y_m,
                    p.yaw_rad);
      return kExitOk;
    }
    pfs::ExtractorOptions options;
    if (!a.config.empty()) options = load_extractor_options_file(a.config);
    const eval::Split split = eval::load_split(a.split);
    const auto rows = eval::run_split(split, dirs, options, a.repeats);
    std::cout << eval::format_table(rows);
    return rows.empty() ? kExitFailure : kExitOk;
  } catch (const std::exception& e) {
    std::cerr << "pfs eval-real: " << e.what() << '\n';
    return kExitFailure;
  }
}

}  // namespace

void add_eval_command(CLI::App& app, int& exit_code) {
  CLI::App* sub = app.add_subcommand(
      "eval-real",
      "Score the extractor on the real validation set (both halves, with the baseline)");
  auto args = std::make_shared<EvalArgs>();
  sub->add_option("--split", args->split, "Split file (windows and halves)")->capture_default_str();
  sub->add_option("--shared", args->shared, "The shared data folder (../shared)")
      ->capture_default_str();
  sub->add_option("--fixtures", args->fixtures, "The project's tests/fixtures")
      ->capture_default_str();
  sub->add_option("--config", args->config, "YAML file with extractor options under 'extractor:'");
  sub->add_option("--repeats", args->repeats, "Warm extractions per window for the time")
      ->capture_default_str();
  sub->add_option("--propose", args->propose_spacing_m,
                  "Print poses every this many metres of path (for writing a split once)");
  sub->add_option("--propose-source", args->propose_source, "campus or fr079")
      ->capture_default_str();
  sub->callback([args, &exit_code] { exit_code = run_eval(*args); });
}

}  // namespace pfsd::cli
