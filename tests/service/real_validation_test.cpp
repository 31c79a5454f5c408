// The real validation set of issue #19 (tests/fixtures/real/split.yaml, pfsd/eval/real_set.hpp):
// the extractor at the defaults (70 control points, at most 5 primitives) on real grids, scored
// by the independent evaluator (pfs/evaluation.hpp). The campus comes from ../shared and is
// skipped without it; fr079 and Willow are fixtures. The bounds are what the extractor reaches
// today (measured values in the comments, docs/extraction.md has the table); the targets
// are kTarget*, printed beside them.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "pfsd/eval/real_set.hpp"

namespace pfsd::eval {
namespace {

namespace fs = std::filesystem;

// The targets (held-out grids, at 70 control points and at most 5 primitives).
constexpr double kTargetMeanIou = 0.95, kTargetWorstIou = 0.90;
constexpr double kTargetUnknownInside = 0.005, kTargetOccupiedInside = 0.002;

const DataDirs kDirs{(fs::path(PFS_SOURCE_DIR).parent_path() / "shared").string(), PFS_FIXTURE_DIR};

// The defaults, and with extractor.keep_out_of_unknown (issue #19 part 2).
const std::vector<WindowResult>& rows(bool keep_out_of_unknown = false) {
  static const auto run = [](bool keep) {
    const Split split = load_split(std::string(PFS_SOURCE_DIR) + "/tests/fixtures/real/split.yaml");
    pfs::ExtractorOptions o;
    o.keep_out_of_unknown = keep;
    std::vector<WindowResult> out = run_split(split, kDirs, o, 1);
    std::printf("keep_out_of_unknown %s\n%s", keep ? "true" : "false", format_table(out).c_str());
    return out;
  };
  static const std::vector<WindowResult> soft = run(false);
  if (!keep_out_of_unknown) return soft;
  static const std::vector<WindowResult> hard = run(true);
  return hard;
}

void print_targets(const HalfSummary& s, const char* what) {
  std::printf(
      "[ %s ] mean IoU %.4f (target %.2f), worst %.4f (%.2f), worst unknown inside %.3f %% "
      "(%.1f %%), occupied inside %.3f %% (%.1f %%)\n",
      what, s.mean_iou, kTargetMeanIou, s.worst_iou, kTargetWorstIou,
      100.0 * s.worst_unknown_inside, 100.0 * kTargetUnknownInside, 100.0 * s.worst_occupied_inside,
      100.0 * kTargetOccupiedInside);
}

TEST(RealSplit, IsSplitOnceByPositionWithBothHalvesOfEverySource) {
  const Split split = load_split(std::string(PFS_SOURCE_DIR) + "/tests/fixtures/real/split.yaml");
  int campus = 0;
  for (const SourceSpec& src : split.sources) {
    int tuning = 0, held = 0;
    for (const WindowSpec& w : split.windows) {
      if (w.source != src.name) continue;
      (w.half == "tuning" ? tuning : held)++;
      if (src.name == "campus") {
        ++campus;
        EXPECT_EQ(w.half == "tuning", w.ego_in_world.x_m < 110.0)
            << w.ego_in_world.x_m;  // west / east
      }
    }
    EXPECT_GT(tuning, 0) << src.name;
    EXPECT_GT(held, 0) << src.name;
  }
  EXPECT_GE(campus, 30);  // the issue: 30 or more poses along the trajectory
}

bool campus_present() {
  return fs::exists(fs::path(kDirs.shared_dir) / "data/real/freiburg-campus-corrected.log.gz");
}

TEST(RealSet, FreiburgCampus) {
  if (!campus_present())
    GTEST_SKIP() << kDirs.shared_dir << " has no campus log (it stays in ../shared)";
  for (const char* half : {"tuning", "held_out"}) {
    const HalfSummary s = summarize(rows(), half, "campus");
    print_targets(s, half);
    ASSERT_GE(s.windows, 15) << half;
    // Measured: tuning 0.9594 / 0.9244, held out 0.9638 / 0.9273; the least-squares baseline
    // 0.9575 / 0.9368 and 0.9605 / 0.9205.
    EXPECT_GT(s.mean_iou, 0.955) << half;
    EXPECT_GT(s.worst_iou, 0.92) << half;
    EXPECT_GT(s.mean_iou, s.base_mean_iou - 0.002) << half;
    // Measured: at most 0.484 % / 0.847 % unknown, 0.409 % / 0.402 % occupied (the relevant
    // free space itself holds ~0.2 % occupied cells: single cells inside the median's free).
    EXPECT_LT(s.worst_unknown_inside, 0.009) << half;
    EXPECT_LT(s.worst_occupied_inside, 0.0045) << half;
  }
}

// keep_out_of_unknown: the unknown budget (0.5 %) holds on every campus window of both
// halves, for 0.004 of mean IoU.
TEST(RealSet, FreiburgCampusKeptOutOfUnknown) {
  if (!campus_present())
    GTEST_SKIP() << kDirs.shared_dir << " has no campus log (it stays in ../shared)";
  for (const char* half : {"tuning", "held_out"}) {
    const HalfSummary s = summarize(rows(true), half, "campus");
    print_targets(s, half);
    ASSERT_GE(s.windows, 15) << half;
    EXPECT_LE(s.worst_unknown_inside, kTargetUnknownInside) << half;  // measured 0.222 / 0.395 %
    EXPECT_LT(s.worst_unknown_inside, summarize(rows(false), half, "campus").worst_unknown_inside)
        << half;
    // Measured: 0.9556 / 0.9200 and 0.9592 / 0.9148; occupied 0.380 / 0.390 %.
    EXPECT_GT(s.mean_iou, 0.952) << half;
    EXPECT_GT(s.worst_iou, 0.91) << half;
    EXPECT_LT(s.worst_occupied_inside, 0.0045) << half;
  }
}

TEST(RealSet, IndoorFr079AndWillow) {
  for (const char* source : {"fr079", "willow"}) {
    for (const char* half : {"tuning", "held_out"}) {
      const HalfSummary s = summarize(rows(), half, source);
      print_targets(s, (std::string(source) + " " + half).c_str());
      ASSERT_GT(s.windows, 0) << source << " " << half;
    }
  }
  // Measured Willow: 0.9171 / 0.8888 mean, 0.8199 worst; 4.99 % unknown inside at worst (rooms
  // behind doors the curve cannot leave out with five primitives).
  EXPECT_GT(summarize(rows(), "tuning", "willow").mean_iou, 0.90);
  EXPECT_GT(summarize(rows(), "held_out", "willow").mean_iou, 0.87);
  EXPECT_GT(summarize(rows(), "held_out", "willow").worst_iou, 0.80);
  // Measured fr079 (500 scans at odometry poses): held out 0.8001 mean; the first tuning window
  // finds no segment ahead (IoU 0) where the evaluator's component search does.
  EXPECT_GT(summarize(rows(), "held_out", "fr079").mean_iou, 0.78);
  // Kept out of unknown, Willow's unknown inside falls (measured 4.99 % -> 1.58 % at worst) for
  // IoU (held out 0.8888 -> 0.8501): rooms the curve cannot leave out are now cut short.
  EXPECT_LT(summarize(rows(true), "held_out", "willow").worst_unknown_inside,
            summarize(rows(false), "held_out", "willow").worst_unknown_inside);
  EXPECT_GT(summarize(rows(true), "held_out", "willow").mean_iou, 0.83);
}

}  // namespace
}  // namespace pfsd::eval
