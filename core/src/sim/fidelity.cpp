#include "pfs/sim/fidelity.hpp"

#include <algorithm>
#include <cmath>
#include <list>
#include <limits>
#include <stdexcept>

#include "pfs/metrics.hpp"
#include "pfs/pipeline/map_pipeline.hpp"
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
  Simulator sim(scenario, so, options.vehicle_index);
  const double duration_s = std::min(options.duration_s, sim.duration_s());
  std::vector<double> times = options.score_times_s;
  times.push_back(duration_s);
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());

  MapPipelineOptions po;
  po.mapping = options.mapping;
  po.extractor = options.extractor;
  po.max_ego_wait_s = options.max_ego_wait_s;
  po.scan_timeout_s = options.scan_timeout_s;
  po.max_map_rate_hz = options.max_map_rate_hz;
  MapPipeline pipeline(po);
  FidelityResult result;

  cv::Mat truth, pfs_free;
  PfsMap map_in_world;
  GridGeometry window;
  window.width = window.height = options.window_cells;
  window.resolution_m = options.window_resolution_m;
  const double half_m = 0.5 * options.window_cells * options.window_resolution_m;

  // The measurements the pipeline holds (a list: erasing one keeps the others where they are).
  std::list<RadarScan> radars;
  std::list<DisparityImage> images;

  // Scores the maps of radar scans; counts what the pipeline did with every measurement.
  struct Scorer : PipelineSink {
    const Scenario& scenario;
    const FidelityOptions& options;
    const std::vector<double>& times;
    const double duration_s;
    Simulator& sim;
    FidelityResult& result;
    GridGeometry& window;
    const double half_m;
    cv::Mat& truth;
    cv::Mat& pfs_free;
    PfsMap& map_in_world;
    const std::function<void(const FidelityFrame&)>& on_frame;

    Scorer(const Scenario& sc, const FidelityOptions& o, const std::vector<double>& t, double d,
           Simulator& s, FidelityResult& r, GridGeometry& w, double h, cv::Mat& tr, cv::Mat& pf,
           PfsMap& mw, const std::function<void(const FidelityFrame&)>& f)
        : scenario(sc), options(o), times(t), duration_s(d), sim(s), result(r), window(w),
          half_m(h), truth(tr), pfs_free(pf), map_in_world(mw), on_frame(f) {}

    std::list<RadarScan>* radars = nullptr;
    std::list<DisparityImage>* images = nullptr;

    void done(const Measurement& m) override {
      if (m.radar != nullptr)
        radars->remove_if([&](const RadarScan& s) { return &s == m.radar; });
      if (m.disparity != nullptr)
        images->remove_if([&](const DisparityImage& s) { return &s == m.disparity; });
    }
    void rejected(const Measurement&, SampleError) override { ++result.rejected; }
    void inserted(const Measurement& m, const MapperUpdate&) override {
      m.sensor() == Sensor::kStereo ? ++result.disparity_images : ++result.radar_scans;
    }
    void map(const Measurement& m, const PipelineMap& out) override {
      ++result.maps;
      if (m.sensor() != Sensor::kRadar) return;  // scored: the maps of radar scans
      const double t_s = static_cast<double>(m.stamp_ns() - scenario.start_stamp_ns) * 1e-9;
      const double t_next = next_scan_time_s(scenario, t_s);
      // Scored when this is the last map at or before a scoring time.
      const bool scored = std::any_of(times.begin(), times.end(), [&](double t) {
        return t_s <= t + 1e-9 && (t_next > t + 1e-9 || t_next > duration_s + 1e-9);
      });
      if (!scored) return;
      const Pose2 truth_pose = sim.trajectory().state_at(t_s).pose_in_world;
      window.origin_m = truth_pose.position() - Vec2(half_m, half_m);
      sim.ground_truth(window, truth);
      FidelityScore s = score_map(out.map, truth_pose, truth, window.origin_m,
                                  window.resolution_m, pfs_free, map_in_world);
      s.time_s = t_s;
      result.scores.push_back(s);
      if (on_frame) {
        const FidelityFrame f{result.scores.back(), truth, pfs_free,
                              pipeline_free_probability(out), out.grid, map_in_world,
                              window.origin_m};
        on_frame(f);
      }
    }
    // The view the extractor saw is over the pipeline's free-probability matrix.
    static cv::Mat pipeline_free_probability(const PipelineMap& out) {
      return cv::Mat(out.grid.height, out.grid.width, CV_32F,
                     const_cast<float*>(out.grid.free_probability),
                     static_cast<std::size_t>(out.grid.stride) * sizeof(float));
    }
  } scorer(sim.scenario(), options, times, duration_s, sim, result, window, half_m, truth, pfs_free,
           map_in_world, on_frame);
  scorer.radars = &radars;
  scorer.images = &images;

  // The simulator's events in stamp order, as pfsd receives them: the measurements wait in the
  // pipeline until ego-motion covers them (the daemon's rule, on the scene's clock).
  SimEvent e;
  bool past_end = false;  // e holds the first event after duration_s, not yet used
  while (sim.next(e)) {
    if (sim.time_s() > duration_s + 1e-9) {
      past_end = true;
      break;
    }
    switch (e.kind) {
      case SimEventKind::kEgoMotion:
        pipeline.add_ego_motion(*e.ego_motion);
        break;
      case SimEventKind::kRadarScan:
        radars.push_back(*e.radar_scan);
        if (!pipeline.push(Measurement::of(radars.back(), e.stamp_ns))) {
          radars.pop_back();  // pfsd's full input queue: counted, as pfsd counts it
          ++result.rejected;
        }
        break;
      case SimEventKind::kDisparityImage:
        images.push_back(*e.disparity);
        if (!pipeline.push(Measurement::of(images.back(), e.stamp_ns))) {
          images.pop_back();
          ++result.rejected;
        }
        break;
      case SimEventKind::kGlobalPose:  // the ego-only pipeline has no use for it
        break;
    }
    pipeline.process(e.stamp_ns, scorer);
  }
  // The measurements of the last ego period: pfsd would wait for the next ego sample; so does
  // this run (one more from the simulator, if the scene has one).
  if (past_end && pipeline.pending() > 0) {
    bool ego = e.kind == SimEventKind::kEgoMotion;
    while (!ego && sim.next(e)) ego = e.kind == SimEventKind::kEgoMotion;
    if (ego) {
      pipeline.add_ego_motion(*e.ego_motion);
      pipeline.process(e.stamp_ns, scorer);
    }
  }
  if (result.scores.empty()) throw std::invalid_argument("evaluate_scene: no radar scan was scored");
  return result;
}

}  // namespace pfs::sim
