#include "pfs/sim/cooperative_eval.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <list>
#include <memory>
#include <stdexcept>

#include <opencv2/core.hpp>

#include "pfs/metrics.hpp"
#include "pfs/sim/simulator.hpp"
#include "pfs/v2v_codec.hpp"

namespace pfs::sim {
namespace {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  const std::size_t j = std::min(v.size() - 1, i + 1);
  return v[i] + (pos - static_cast<double>(i)) * (v[j] - v[i]);
}

MapScore score(const cv::Mat& map_free, const cv::Mat& truth, double resolution_m) {
  std::int64_t both = 0, map_only = 0, truth_only = 0;
  for (int r = 0; r < truth.rows; ++r) {
    const std::uint8_t* a = map_free.ptr<std::uint8_t>(r);
    const std::uint8_t* b = truth.ptr<std::uint8_t>(r);
    for (int c = 0; c < truth.cols; ++c) {
      const bool m = a[c] != 0, t = b[c] != 0;
      both += m && t;
      map_only += m && !t;
      truth_only += !m && t;
    }
  }
  MapScore s;
  const std::int64_t uni = both + map_only + truth_only;
  s.iou = uni > 0 ? static_cast<double>(both) / static_cast<double>(uni) : 1.0;
  s.coverage = both + truth_only > 0
                   ? static_cast<double>(both) / static_cast<double>(both + truth_only)
                   : 1.0;
  s.wrong_inside_m2 = static_cast<double>(map_only) * resolution_m * resolution_m;
  return s;
}

// One vehicle: its simulator, its pipeline, the measurements the pipeline holds, and the next
// event of its simulator (valid until that simulator's next()).
struct Vehicle : PipelineSink {
  Vehicle(const Scenario& sc, const SimulatorOptions& so, std::size_t k,
          const MapPipelineOptions& po)
      : sim(sc, so, k), pipeline(po), id(vehicle_spec(sc, k).vehicle_id) {}

  Simulator sim;
  MapPipeline pipeline;
  std::uint32_t id;
  std::list<RadarScan> radars;
  std::list<DisparityImage> images;
  SimEvent event;
  bool has_event = false;
  std::function<void(const Measurement&, const PipelineMap&)> on_map;

  void done(const Measurement& m) override {
    if (m.radar != nullptr) radars.remove_if([&](const RadarScan& s) { return &s == m.radar; });
    if (m.disparity != nullptr)
      images.remove_if([&](const DisparityImage& s) { return &s == m.disparity; });
  }
  void map(const Measurement& m, const PipelineMap& out) override {
    if (on_map) on_map(m, out);
  }
  void handle(const SimEvent& e) {
    switch (e.kind) {
      case SimEventKind::kEgoMotion: pipeline.add_ego_motion(*e.ego_motion); break;
      case SimEventKind::kGlobalPose: pipeline.add_global_pose(*e.global_pose); break;
      case SimEventKind::kRadarScan:
        radars.push_back(*e.radar_scan);
        if (!pipeline.push(Measurement::of(radars.back(), e.stamp_ns))) radars.pop_back();
        break;
      case SimEventKind::kDisparityImage:
        images.push_back(*e.disparity);
        if (!pipeline.push(Measurement::of(images.back(), e.stamp_ns))) images.pop_back();
        break;
    }
    pipeline.process(e.stamp_ns, *this);
  }
};

// The latest sample of a sender and its true map pose (for the placement error).
struct Sent {
  std::vector<std::uint8_t> bytes;
  StampNs stamp_ns = 0;
  Pose2 true_map_pose_in_world;
  bool valid = false;
};

}  // namespace

double CooperativeEvalResult::placement_p50_m() const {
  return percentile(placement_errors_m, 0.5);
}
double CooperativeEvalResult::placement_p95_m() const {
  return percentile(placement_errors_m, 0.95);
}

CooperativeEvalResult evaluate_cooperative(
    const Scenario& scenario, const CooperativeEvalOptions& options,
    const std::function<void(const CooperativeFrame&)>& on_frame) {
  const std::size_t n = vehicle_count(scenario);
  if (n < 2) throw std::invalid_argument("evaluate_cooperative: the scene has one vehicle");
  if (!scenario.shared_frame_origin)
    throw std::invalid_argument("evaluate_cooperative: the scene has no shared_frame origin");
  if (!(options.window_cells > 0 && options.window_cells <= 5000) ||
      !(options.window_resolution_m > 0.0) || !(options.max_rate_hz > 0.0) ||
      !(options.score_period_s > 0.0))
    throw std::invalid_argument("evaluate_cooperative: bad window, rate or score period");
  const geo::EnuFrame enu({scenario.shared_frame_origin->latitude_deg,
                           scenario.shared_frame_origin->longitude_deg,
                           scenario.shared_frame_origin->altitude_m});
  SimulatorOptions so;
  so.seed = options.seed;
  std::vector<std::unique_ptr<Vehicle>> vehicles;
  for (std::size_t k = 0; k < n; ++k)
    vehicles.push_back(std::make_unique<Vehicle>(scenario, so, k, options.pipeline));
  const double duration_s = std::min(options.duration_s, vehicles[0]->sim.duration_s());
  const auto time_of = [&](StampNs s) {
    return static_cast<double>(s - scenario.start_stamp_ns) * 1e-9;
  };

  CooperativeEvalResult result;
  result.refusals.assign(kSampleErrorCount, 0);
  std::vector<Sent> sent(n);
  const auto min_gap_ns = static_cast<StampNs>(1e9 / options.max_rate_hz);
  V2vEncodeOptions encode_options;

  // Senders: each map with a shared frame becomes that vehicle's latest sample (rate limited).
  for (std::size_t k = 1; k < n; ++k) {
    Vehicle& v = *vehicles[k];
    v.on_map = [&, k](const Measurement&, const PipelineMap& out) {
      Sent& s = sent[k];
      if (!out.shared) return;
      if (s.valid && out.map.stamp_ns - s.stamp_ns < min_gap_ns) return;
      const V2vSharedPose shared = shared_pose_of(enu, out.shared->map_pose_in_shared,
                                                  out.shared->sigma_position_m,
                                                  out.shared->sigma_yaw_rad);
      encode_v2v(out.map, vehicles[k]->id, shared, encode_options, s.bytes);
      s.stamp_ns = out.map.stamp_ns;
      s.true_map_pose_in_world =
          vehicles[k]->sim.trajectory().state_at(time_of(out.map.stamp_ns)).pose_in_world;
      s.valid = true;
      ++result.samples_sent;
    };
  }

  // The ego: at its maps, every score_period_s, places the latest samples, fuses, scores.
  CooperativeMapper cooperative(options.cooperative, options.pipeline.extractor);
  GridGeometry window;
  window.width = window.height = options.window_cells;
  window.resolution_m = options.window_resolution_m;
  const double half_m = 0.5 * options.window_cells * options.window_resolution_m;
  cv::Mat truth_all, truth_k, ego_truth, ego_free, coop_free;
  std::vector<PlacedMap> placed(n);
  std::vector<PfsMap> received_in_world;
  PfsMap decoded, ego_in_world, coop_in_world, coop_in_odom;
  V2vHeader header;
  double next_score_s = 0.0;
  vehicles[0]->on_map = [&](const Measurement&, const PipelineMap& out) {
    const double t_s = time_of(out.map.stamp_ns);
    if (t_s + 1e-9 < next_score_s) return;
    next_score_s = t_s + options.score_period_s;
    const Pose2 ego_true = vehicles[0]->sim.trajectory().state_at(t_s).pose_in_world;
    // The ego's odometry frame in the world: true pose composed with the odometry pose's inverse.
    const Pose2 world_from_odom = ego_true.compose(out.map.map_pose_in_world.inverse());

    std::vector<CooperativeInput> inputs;
    received_in_world.clear();
    for (std::size_t k = 1; k < n; ++k) {
      const Sent& s = sent[k];
      if (!s.valid) continue;
      if (!decode_v2v(s.bytes, decoded, header).ok()) continue;  // cannot happen: our encoder
      const SampleError e =
          place_received_map(decoded, header.vehicle_id, sender_pose(header, &enu),
                             vehicles[0]->pipeline.shared_frame(), out.map.map_pose_in_world,
                             out.map.stamp_ns, options.placement, placed[k]);
      if (e != SampleError::kNone) {
        ++result.samples_refused;
        ++result.refusals[static_cast<std::size_t>(e)];
        continue;
      }
      ++result.samples_placed;
      const PlacedMap& p = placed[k];
      const Pose2 truth_in_odom = world_from_odom.inverse().compose(s.true_map_pose_in_world);
      double err = 0.0;
      for (const Vec2& c : p.map.control_points)
        err = std::max(err, (p.map.map_pose_in_world.transform(c) - truth_in_odom.transform(c)).norm());
      result.placement_errors_m.push_back(err);
      result.placement_sigmas_m.push_back(p.sigma_position_m);
      inputs.push_back({p.vehicle_id, &p.map, p.age_s, p.sigma_position_m, p.sigma_yaw_rad});
      PfsMap w;
      transform_map(p.map, world_from_odom.compose(p.map.map_pose_in_world), w);
      received_in_world.push_back(std::move(w));
    }
    CooperativeReport rep;
    const PfsMap& coop = cooperative.update(out.grid, out.map, inputs, &rep);

    CooperativeFrameScore fs;
    fs.time_s = t_s;
    fs.received_maps = static_cast<int>(rep.maps_used);
    if (rep.extracted) {
      const GridView f = cooperative.fused();
      for (int r = 0; r < f.height; ++r)
        for (int c = 0; c < f.width; ++c) {
          const float before = out.grid.at(c, r);
          if (before < options.cooperative.ego_occupied_below && f.at(c, r) > before)
            ++fs.ego_occupied_freed;
        }
    }
    // Truth on a world-aligned window around the ego: the ego's own, and every vehicle's.
    window.origin_m = ego_true.position() - Vec2(half_m, half_m);
    vehicles[0]->sim.ground_truth(window, ego_truth);
    truth_all = ego_truth.clone();
    for (std::size_t k = 1; k < n; ++k) {
      vehicles[k]->sim.ground_truth(window, truth_k);
      cv::bitwise_or(truth_all, truth_k, truth_all);
    }
    static const float kUnknown = 0.5f;
    const GridView view{&kUnknown, window.width, window.height, window.width,
                        window.resolution_m, window.origin_m};
    transform_map(out.map, ego_true, ego_in_world);
    transform_map(coop, ego_true, coop_in_world);
    rasterize_pfs_free(ego_in_world, view, ego_free);
    rasterize_pfs_free(coop_in_world, view, coop_free);
    fs.ego_vs_own = score(ego_free, ego_truth, window.resolution_m);
    fs.ego_vs_all = score(ego_free, truth_all, window.resolution_m);
    fs.cooperative_vs_all = score(coop_free, truth_all, window.resolution_m);
    result.frames.push_back(fs);
    if (on_frame) {
      const GridView fused = rep.extracted ? cooperative.fused() : out.grid;
      transform_map(coop, out.map.map_pose_in_world, coop_in_odom);
      on_frame(CooperativeFrame{result.frames.back(), truth_all, ego_free, coop_free,
                                received_in_world, ego_in_world, coop_in_world, window.origin_m,
                                window.resolution_m, fused, coop_in_odom});
    }
  };

  // All simulators' events in stamp order (ties: the lower vehicle index).
  for (auto& v : vehicles) v->has_event = v->sim.next(v->event);
  while (true) {
    Vehicle* next = nullptr;
    for (auto& v : vehicles)
      if (v->has_event && (next == nullptr || v->event.stamp_ns < next->event.stamp_ns))
        next = v.get();
    if (next == nullptr || time_of(next->event.stamp_ns) > duration_s + 1e-9) break;
    next->handle(next->event);
    next->has_event = next->sim.next(next->event);
  }
  return result;
}

}  // namespace pfs::sim
