// pfs eval-coop: V2V maps on a multi-vehicle scene offline (pfs::sim::evaluate_cooperative): how
// far received maps land from the truth, and how much of the free space the ego map and the
// cooperative map cover (docs/v2v.md, "Measured on the simulated scenes"), with pictures.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "pfs/mapping/sample_validation.hpp"
#include "pfs/sim/cooperative_eval.hpp"
#include "pfsd/cli/cli.hpp"
#include "pfsd/formats/map_render.hpp"
#include "pfsd/formats/scenario_loader.hpp"

namespace pfsd::cli {
namespace {

struct CoopArgs {
  std::string scene = "left_turn_v2v";
  std::uint64_t seed = 1;
  double duration_s = 0.0;  // 0: the whole scene
  std::string png_dir;
  double png_time_s = -1.0;  // < 0: the frame with the largest coverage gain
  double drift_fraction = -1.0;  // < 0: pfsd's default
  double window_s = -1.0;
  double yaw_drift = -1.0;
  std::vector<double> roi;  // x0 y0 x1 y1 in the scene's world frame
  bool placements = false;
};

// Truth cells of a world box that a map raster covers.
struct RoiCount {
  std::int64_t truth = 0, ego = 0, cooperative = 0;
};
RoiCount count_roi(const pfs::sim::CooperativeFrame& f, const std::vector<double>& roi) {
  RoiCount n;
  for (int r = 0; r < f.truth_all.rows; ++r)
    for (int c = 0; c < f.truth_all.cols; ++c) {
      const double x = f.window_origin_m.x() + (c + 0.5) * f.resolution_m;
      const double y = f.window_origin_m.y() + (r + 0.5) * f.resolution_m;
      if (x < roi[0] || x > roi[2] || y < roi[1] || y > roi[3]) continue;
      if (f.truth_all.at<std::uint8_t>(r, c) == 0) continue;
      ++n.truth;
      n.ego += f.ego_free.at<std::uint8_t>(r, c) != 0;
      n.cooperative += f.cooperative_free.at<std::uint8_t>(r, c) != 0;
    }
  return n;
}

// The truth as a grid to draw on: free (white) where some vehicle's truth is free, unknown
// (gray) elsewhere.
cv::Mat truth_background(const cv::Mat& truth) {
  cv::Mat p(truth.rows, truth.cols, CV_32F);
  for (int r = 0; r < truth.rows; ++r)
    for (int c = 0; c < truth.cols; ++c)
      p.at<float>(r, c) = truth.at<std::uint8_t>(r, c) != 0 ? 1.0f : 0.5f;
  return p;
}

struct Pictures {
  cv::Mat ego, received, cooperative, fused;
  double time_s = -1.0;
};

void capture(const pfs::sim::CooperativeFrame& f, Pictures& out) {
  const cv::Mat bg = truth_background(f.truth_all);
  const pfs::GridView view{bg.ptr<float>(0), bg.cols, bg.rows, bg.cols, f.resolution_m,
                           f.window_origin_m};
  RenderOptions ro;
  ro.pixels_per_cell = 2;
  const pfs::Pose2 ego = f.ego_in_world.map_pose_in_world;
  out.ego = render_map(view, f.ego_in_world, ego, ro);
  out.cooperative = render_map(view, f.cooperative_in_world, ego, ro);
  out.received = f.received_in_world.empty()
                     ? render_map(view, pfs::PfsMap{}, ego, ro)
                     : render_map(view, f.received_in_world.front(), ego, ro);
  RenderOptions fo;
  fo.pixels_per_cell = 2;
  out.fused = render_map(f.fused_grid, f.cooperative_in_odom,
                         f.cooperative_in_odom.map_pose_in_world, fo);
  out.time_s = f.score.time_s;
}

int run(const CoopArgs& a) {
  try {
    const pfs::sim::Scenario sc = load_scenario(resolve_scenario(a.scene));
    pfs::sim::CooperativeEvalOptions o;
    o.seed = a.seed;
    if (a.duration_s > 0.0) o.duration_s = a.duration_s;
    if (a.drift_fraction >= 0.0) o.pipeline.shared_frame.drift_fraction = a.drift_fraction;
    if (a.window_s > 0.0) o.pipeline.shared_frame.window_s = a.window_s;
    if (a.yaw_drift >= 0.0) o.pipeline.shared_frame.yaw_drift_rad_per_m = a.yaw_drift;
    Pictures pics;
    double best_gain = -1e9;
    RoiCount roi_best;
    double roi_best_time = -1.0;
    const auto on_frame = [&](const pfs::sim::CooperativeFrame& f) {
      if (a.roi.size() == 4) {
        const RoiCount n = count_roi(f, a.roi);
        if (n.cooperative - n.ego > roi_best.cooperative - roi_best.ego) {
          roi_best = n;
          roi_best_time = f.score.time_s;
        }
      }
      if (a.png_dir.empty()) return;
      const double gain = f.score.cooperative_vs_all.coverage - f.score.ego_vs_all.coverage;
      const bool take = a.png_time_s >= 0.0 ? f.score.time_s <= a.png_time_s + 1e-9
                                            : gain > best_gain;
      if (!take) return;
      best_gain = std::max(best_gain, gain);
      capture(f, pics);
    };
    std::fprintf(stderr, "pfs eval-coop: simulating %zu vehicles of %s ...\n",
                 pfs::sim::vehicle_count(sc), a.scene.c_str());
    const pfs::sim::CooperativeEvalResult r = pfs::sim::evaluate_cooperative(sc, o, on_frame);
    std::printf("scene %s, seed %llu: %lld samples sent, %lld placed, %lld refused", a.scene.c_str(),
                static_cast<unsigned long long>(a.seed), static_cast<long long>(r.samples_sent),
                static_cast<long long>(r.samples_placed), static_cast<long long>(r.samples_refused));
    for (std::size_t i = 0; i < r.refusals.size(); ++i)
      if (r.refusals[i] > 0)
        std::printf(" (%s %lld)", pfs::to_string(static_cast<pfs::SampleError>(i)),
                    static_cast<long long>(r.refusals[i]));
    std::printf("\n");
    std::printf("placement error of received maps (largest control point): p50 %.3f m, p95 %.3f m"
                " over %zu placements\n",
                r.placement_p50_m(), r.placement_p95_m(), r.placement_errors_m.size());
    if (a.placements)
      for (std::size_t i = 0; i < r.placement_errors_m.size(); ++i)
        std::printf("  placement %zu: error %.3f m, sigma %.3f m\n", i, r.placement_errors_m[i],
                    r.placement_sigmas_m[i]);
    double sum_ego = 0, sum_coop = 0, sum_ego_iou = 0, sum_coop_iou = 0, sum_wrong_ego = 0,
           sum_wrong_coop = 0, sum_own_iou = 0;
    std::int64_t freed = 0;
    int with_received = 0;
    for (const auto& f : r.frames) {
      sum_ego += f.ego_vs_all.coverage;
      sum_coop += f.cooperative_vs_all.coverage;
      sum_ego_iou += f.ego_vs_all.iou;
      sum_coop_iou += f.cooperative_vs_all.iou;
      sum_wrong_ego += f.ego_vs_all.wrong_inside_m2;
      sum_wrong_coop += f.cooperative_vs_all.wrong_inside_m2;
      sum_own_iou += f.ego_vs_own.iou;
      freed += f.ego_occupied_freed;
      with_received += f.received_maps > 0;
    }
    const double n = static_cast<double>(std::max<std::size_t>(1, r.frames.size()));
    std::printf("%zu frames scored (%d with received maps), means:\n", r.frames.size(),
                with_received);
    std::printf("  ego map vs ego truth:          IoU %.4f\n", sum_own_iou / n);
    std::printf("  ego map vs all vehicles' truth: IoU %.4f, coverage %.4f, wrongly inside %.1f m2\n",
                sum_ego_iou / n, sum_ego / n, sum_wrong_ego / n);
    std::printf("  cooperative map vs that truth: IoU %.4f, coverage %.4f, wrongly inside %.1f m2\n",
                sum_coop_iou / n, sum_coop / n, sum_wrong_coop / n);
    std::printf("  coverage gain %.4f; ego-occupied cells freed by received maps: %lld\n",
                (sum_coop - sum_ego) / n, static_cast<long long>(freed));
    if (a.roi.size() == 4) {
      const double cell2 = o.window_resolution_m * o.window_resolution_m;
      std::printf("region x %.1f..%.1f y %.1f..%.1f m: best frame t = %.1f s, of its %.0f m2 free "
                  "in the truth the ego map covers %.0f m2, the cooperative map %.0f m2\n",
                  a.roi[0], a.roi[2], a.roi[1], a.roi[3], roi_best_time,
                  static_cast<double>(roi_best.truth) * cell2,
                  static_cast<double>(roi_best.ego) * cell2,
                  static_cast<double>(roi_best.cooperative) * cell2);
    }
    if (!a.png_dir.empty() && pics.time_s >= 0.0) {
      write_png(a.png_dir + "/" + a.scene + "-ego.png", pics.ego);
      write_png(a.png_dir + "/" + a.scene + "-received.png", pics.received);
      write_png(a.png_dir + "/" + a.scene + "-cooperative.png", pics.cooperative);
      write_png(a.png_dir + "/" + a.scene + "-fused-grid.png", pics.fused);
      std::printf("pictures of t = %.1f s in %s/%s-{ego,received,cooperative,fused-grid}.png\n", pics.time_s,
                  a.png_dir.c_str(), a.scene.c_str());
    }
    return kExitOk;
  } catch (const std::exception& e) {
    std::cerr << "pfs eval-coop: " << e.what() << '\n';
    return kExitFailure;
  }
}

}  // namespace

void add_eval_coop_command(CLI::App& app, int& exit_code) {
  CLI::App* sub = app.add_subcommand(
      "eval-coop", "V2V maps on a multi-vehicle scene offline: placement error and coverage of "
                   "the ego and the cooperative map");
  auto args = std::make_shared<CoopArgs>();
  sub->add_option("scene", args->scene, "Scene name or file (several vehicles)")
      ->capture_default_str();
  sub->add_option("--seed", args->seed, "Simulator seed")->capture_default_str();
  sub->add_option("--duration", args->duration_s, "Simulated seconds (0: the whole scene)")
      ->capture_default_str();
  sub->add_option("--png-dir", args->png_dir,
                  "Write pictures of the ego, a received and the cooperative map there");
  sub->add_option("--png-time", args->png_time_s,
                  "Scene time of the pictures (default: the frame with the largest coverage gain)");
  sub->add_option("--drift-fraction", args->drift_fraction,
                  "shared_frame.drift_fraction of every vehicle (default: pfsd's)");
  sub->add_option("--region", args->roi,
                  "X0 Y0 X1 Y1: also count the truth's free area of this world box that each map "
                  "covers (its best frame), e.g. a plaza only another vehicle sees")
      ->expected(4);
  sub->add_flag("--placements", args->placements,
                "Print every placed sample's error against the truth and its own sigma");
  sub->add_option("--window", args->window_s, "shared_frame.window_s of every vehicle [s]");
  sub->add_option("--yaw-drift", args->yaw_drift,
                  "shared_frame.yaw_drift_rad_per_m of every vehicle (default: pfsd's)");
  sub->callback([args, &exit_code] { exit_code = run(*args); });
}

}  // namespace pfsd::cli
