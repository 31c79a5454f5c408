// The real validation set of issue #19: 80 m x 80 m windows at 0.16 m of grids mapped by pfsd's
// own laser model from real logs (the Freiburg campus with SLAM-corrected poses, fr079) and of
// the Willow Garage SLAM map, at poses listed once in a committed split file
// (tests/fixtures/real/split.yaml) with the half each belongs to: "tuning" (parameters may be
// changed because of it) or "held_out" (never). docs/extraction.md has the table.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "pfs/evaluation.hpp"
#include "pfs/extract/extractor.hpp"
#include "pfs/grid_view.hpp"
#include "pfs/types.hpp"

namespace pfsd::eval {

/// A whole mapped world: free probabilities (CV_32F, row 0 at the origin), world-aligned.
struct WorldGrid {
  cv::Mat free_probability;
  double resolution_m = 0.0;
  pfs::Vec2 origin_m = pfs::Vec2::Zero();  ///< lower-left corner of cell (0, 0) in the world
  pfs::GridView view() const;
};

/// One window of the split file.
struct WindowSpec {
  std::string source;  ///< "campus", "fr079" or "willow"
  pfs::Pose2 ego_in_world;
  std::string half;  ///< "tuning" or "held_out"
};

struct SourceSpec {
  std::string name;
  double vehicle_radius_m = 1.1;  ///< the evaluator's erosion radius and the extractor's
  double window_m = 80.0;         ///< square window side
  double resolution_m = 0.16;     ///< cells of the window (and of the mapped world)
  int cells() const;              ///< round(window_m / resolution_m)
};

struct Split {
  std::vector<SourceSpec> sources;
  std::vector<WindowSpec> windows;
  const SourceSpec& source(const std::string& name) const;  ///< throws std::out_of_range
};

/// Reads the split file. Throws pfsd::ConfigError naming file and key.
Split load_split(const std::string& path);

/// Where the data lives: `shared_dir` is ../shared of the source tree (absent on machines
/// without it: the campus is then unavailable), `fixture_dir` the project's tests/fixtures.
struct DataDirs {
  std::string shared_dir;
  std::string fixture_dir;
};

/// The world of a source, mapped once: campus and fr079 by pfsd's laser inverse model into one
/// world-fixed grid of the source's resolution (every scan at its logged pose), Willow as its
/// PGM. nullopt when the file is absent.
std::optional<WorldGrid> build_world(const SourceSpec& source, const DataDirs& dirs);

/// The 80 m x 80 m window (500 x 500 at 0.16 m, world-aligned, nearest cell) centred on the
/// pose; cells beyond the world are unknown (0.5). Its grid frame is the world frame.
struct Window {
  cv::Mat free_probability;
  pfs::GridView view;
  pfs::Pose2 ego;
};
Window cut_window(const WorldGrid& world, const pfs::Pose2& ego_in_world, int cells = 500,
                  double resolution_m = 0.16);

/// One row of the table.
struct WindowResult {
  WindowSpec spec;
  pfs::eval::RegionScore pfs;       ///< the extractor
  pfs::eval::RegionScore baseline;  ///< least-squares spline + 5 min-area rectangles
  /// Occupied cells (raw <= occupied threshold) of the relevant free space itself / its cells:
  /// single cells the 3 x 3 median calls free, which no region that covers the relevant free
  /// space can keep out. The floor of occupied inside for an IoU near 1.
  double relevant_occupied = 0.0;
  double extract_ms = 0.0;  ///< median of the warm extractions (no tracking)
  int primitives = 0;
};

/// Runs `extractor_options` (vehicle_radius_m replaced by the source's, tracking off) on every
/// window whose world is available. `repeats` warm extractions per window give extract_ms.
std::vector<WindowResult> run_split(const Split& split, const DataDirs& dirs,
                                    const pfs::ExtractorOptions& extractor_options,
                                    int repeats = 5);

/// Poses every `spacing_m` of path along a log ("campus" or "fr079": the laser's logged pose,
/// heading = the robot's), for writing a split file once. Empty when the log is absent.
std::vector<pfs::Pose2> path_poses(const std::string& source, const DataDirs& dirs,
                                   double spacing_m);

}  // namespace pfsd::eval

namespace pfsd::eval {

/// Mean and worst of one half (worst = lowest IoU, highest unknown / occupied inside).
struct HalfSummary {
  int windows = 0;
  double mean_iou = 0.0, worst_iou = 1.0, base_mean_iou = 0.0, base_worst_iou = 1.0;
  double worst_unknown_inside = 0.0, worst_occupied_inside = 0.0;
  double median_ms = 0.0, max_ms = 0.0;
};
/// Over the rows of `half`, and of `source` unless it is empty.
HalfSummary summarize(const std::vector<WindowResult>& rows, const std::string& half,
                      const std::string& source = "");

/// The table: a line per window, then mean / worst per half (percentages of the region).
std::string format_table(const std::vector<WindowResult>& rows);

}  // namespace pfsd::eval
