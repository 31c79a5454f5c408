// pfs eval-real: the extractor on the real validation set of issue #19 (pfsd/eval/real_set.hpp),
// one line per window and mean / worst per half, against the least-squares baseline.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "pfs/sim/fidelity.hpp"
#include "pfsd/cli/cli.hpp"
#include "pfsd/config/extractor_config.hpp"
#include "pfsd/eval/real_set.hpp"
#include "pfsd/formats/scenario_loader.hpp"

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
  bool scenes = false;
};

// The shipped scenes offline (pfs::sim::evaluate_scene, docs/scenarios.md): the last map of
// 10 s, mean of seeds 1 to 3, so a change for real grids shows what it does to the simulated ones.
void print_scenes(const pfs::ExtractorOptions& options) {
  double sum = 0.0;
  int n = 0;
  for (const char* scene : {"country_road", "construction_site", "inner_city", "inner_city_stereo",
                            "left_turn", "roundabout"}) {
    const pfs::sim::Scenario sc = load_scenario(resolve_scenario(scene));
    double iou = 0.0;
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      pfs::sim::FidelityOptions o;
      o.extractor = options;
      o.seed = seed;
      iou += pfs::sim::evaluate_scene(sc, o).last().iou / 3.0;
    }
    std::printf("scene %-18s IoU %.4f (offline, seeds 1-3)\n", scene, iou);
    sum += iou;
    ++n;
  }
  std::printf("scenes mean IoU %.4f\n", sum / n);
}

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
    if (a.scenes) {
      print_scenes(options);
      return kExitOk;
    }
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
  sub->add_flag("--scenes", args->scenes,
                "Instead: the shipped simulator scenes offline (IoU of the last map, seeds 1-3)");
  sub->callback([args, &exit_code] { exit_code = run_eval(*args); });
}

}  // namespace pfsd::cli
