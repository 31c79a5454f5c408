#include "pfs/sim/fidelity.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <stdexcept>

#include "pfs/metrics.hpp"
#include "pfs/pfs_map.hpp"
#include "pfs/sim/simulator.hpp"

namespace pfs::sim {

double FidelityResult::mean_iou() const {
  if (scores.empty()) return 0.0;
  double sum = 0.0;
  for (const auto& s : scores) sum += s.iou;
  return sum / static_cast<double>(scores.size());
}

FidelityScore score_map(const PfsMap& map_in_ego, const Pose2& truth_ego_pose,
                        const cv::Mat& truth, const Vec2& window_origin_m, double resolution_m,
                        cv::Mat& pfs_free, PfsMap& map_in_truth_world) {
  if (truth.type() != CV_8U || truth.empty())
    throw std::invalid_argument("score_map: truth must be a non-empty CV_8U mask");
  transform_map(map_in_ego, truth_ego_pose, map_in_truth_world);
  // rasterize_pfs_free reads only the geometry of the view.
  static const float kUnknown = 0.5f;
  GridView view;
  view.free_probability = &kUnknown;  // never read, but a view must point somewhere
  view.width = truth.cols;
  view.height = truth.rows;
  view.stride = truth.cols;
  view.resolution_m = resolution_m;
  view.origin_m = window_origin_m;
  rasterize_pfs_free(map_in_truth_world, view, pfs_free);
  FidelityScore s;
  for (int r = 0; r < truth.rows; ++r) {
    const std::uint8_t* a = pfs_free.ptr<std::uint8_t>(r);
    const std::uint8_t* b = truth.ptr<std::uint8_t>(r);
    for (int c = 0; c < truth.cols; ++c) {
      const bool in_map = a[c] != 0, in_truth = b[c] != 0;
      s.both_cells += in_map && in_truth;
      s.false_free_cells += in_map && !in_truth;
      s.missed_free_cells += !in_map && in_truth;
    }
  }
  const std::int64_t uni = s.both_cells + s.false_free_cells + s.missed_free_cells;
  s.iou = uni > 0 ? static_cast<double>(s.both_cells) / static_cast<double>(uni) : 1.0;
  s.map_empty = map_in_ego.empty();
  return s;
}

namespace {

// Scenario time of the first radar scan strictly after t_s (any radar).
double next_scan_time_s(const Scenario& sc, double t_s) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& r : sc.radars) {
    const double period = static_cast<double>(r.period_ns) * 1e-9;
    const double phase = static_cast<double>(r.phase_ns) * 1e-9;
    const double k = std::floor((t_s - phase) / period + 1e-6) + 1.0;
    best = std::min(best, phase + std::max(0.0, k) * period);
  }
  return best;
}

}  // namespace

FidelityResult evaluate_scene(const Scenario& scenario, const FidelityOptions& options,
                              const std::function<void(const FidelityFrame&)>& on_frame) {
  if (!(options.window_cells > 0 && options.window_cells <= 20000) ||
      !(options.window_resolution_m > 0.0) || !std::isfinite(options.window_resolution_m))
    throw std::invalid_argument("evaluate_scene: window must have 1..20000 cells and res > 0");
  if (!(options.duration_s > 0.0) || !std::isfinite(options.duration_s))
    throw std::invalid_argument("evaluate_scene: duration_s must be > 0");
  SimulatorOptions so;
  so.seed = options.seed;
  Simulator sim(scenario, so);
  const double duration_s = std::min(options.duration_s, sim.duration_s());
  std::vector<double> times = options.score_times_s;
  times.push_back(duration_s);
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());

  GridMapper mapper(options.mapping);
  Extractor extractor(options.extractor);
  FidelityResult result;

  // Measurements wait until ego-motion covers their stamp, as in pfsd's time-ordered queue.
  std::deque<RadarScan> radar_pending;
  std::deque<DisparityImage> disparity_pending;
  cv::Mat free_probability, truth, pfs_free;
  PfsMap map_in_ego, map_in_world;
  GridGeometry window;
  window.width = window.height = options.window_cells;
  window.resolution_m = options.window_resolution_m;
  const double half_m = 0.5 * options.window_cells * options.window_resolution_m;

  const auto process_radar = [&](const RadarScan& scan) {
    const MapperUpdate u = mapper.insert_radar(scan);
    if (!u.ok()) {
      ++result.rejected;
      return;
    }
    ++result.radar_scans;
    const EgoPoseResult pose = mapper.ego_motion().pose_at(scan.stamp_ns);
    if (!pose.ok()) return;
    const GridView view = mapper.grid().to_free_probability(free_probability);
    const ExtractionResult& ex = extractor.extract(view, pose.pose_in_world);
    ++result.maps;
    const double t_s = static_cast<double>(scan.stamp_ns - scenario.start_stamp_ns) * 1e-9;
    const double t_next = next_scan_time_s(scenario, t_s);
    // Scored when this is the last map at or before a scoring time.
    const bool scored = std::any_of(times.begin(), times.end(), [&](double t) {
      return t_s <= t + 1e-9 && (t_next > t + 1e-9 || t_next > duration_s + 1e-9);
    });
    if (!scored) return;
    // Into the ego frame at the stamp, as pfsd publishes it.
    const Pose2& frame = pose.pose_in_world;
    map_in_ego = ex.map;
    for (auto& p : map_in_ego.control_points) p = frame.inverse_transform(p);
    for (auto& p : map_in_ego.primitives) {
      p.center_m = frame.inverse_transform(p.center_m);
      p.yaw_rad = Pose2::wrap_angle(p.yaw_rad - frame.yaw_rad);
    }
    const Pose2 truth_pose = sim.trajectory().state_at(t_s).pose_in_world;
    window.origin_m = truth_pose.position() - Vec2(half_m, half_m);
    sim.ground_truth(window, truth);
    FidelityScore s = score_map(map_in_ego, truth_pose, truth, window.origin_m,
                                window.resolution_m, pfs_free, map_in_world);
    s.time_s = t_s;
    result.scores.push_back(s);
    if (on_frame) {
      const FidelityFrame f{result.scores.back(), truth, pfs_free, free_probability, view,
                            map_in_world, window.origin_m};
      on_frame(f);
    }
  };

  const auto drain = [&](StampNs covered_ns) {
    while (true) {
      const bool have_r = !radar_pending.empty() && radar_pending.front().stamp_ns <= covered_ns;
      const bool have_d =
          !disparity_pending.empty() && disparity_pending.front().stamp_ns <= covered_ns;
      if (!have_r && !have_d) return;
      if (have_r && (!have_d || radar_pending.front().stamp_ns <= disparity_pending.front().stamp_ns)) {
        process_radar(radar_pending.front());
        radar_pending.pop_front();
      } else {
        const MapperUpdate u = mapper.insert_disparity(disparity_pending.front());
        u.ok() ? ++result.disparity_images : ++result.rejected;
        disparity_pending.pop_front();
      }
    }
  };

  SimEvent e;
  bool past_end = false;  // e holds the first event after duration_s, not yet used
  while (sim.next(e)) {
    if (sim.time_s() > duration_s + 1e-9) {
      past_end = true;
      break;
    }
    switch (e.kind) {
      case SimEventKind::kEgoMotion:
        mapper.add_ego_motion(*e.ego_motion);
        drain(e.stamp_ns);
        break;
      case SimEventKind::kRadarScan:
        radar_pending.push_back(*e.radar_scan);
        break;
      case SimEventKind::kDisparityImage:
        disparity_pending.push_back(*e.disparity);
        break;
    }
  }
  // The measurements of the last ego period: pfsd would wait for the next ego sample; so does
  // this run (one more from the simulator, if the scene has one).
  if (past_end && (!radar_pending.empty() || !disparity_pending.empty())) {
    bool ego = e.kind == SimEventKind::kEgoMotion;
    while (!ego && sim.next(e)) ego = e.kind == SimEventKind::kEgoMotion;
    if (ego) {
      mapper.add_ego_motion(*e.ego_motion);
      drain(e.stamp_ns);
    }
  }
  if (result.scores.empty()) throw std::invalid_argument("evaluate_scene: no radar scan was scored");
  return result;
}

}  // namespace pfs::sim
