#include "pfs/cooperative.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "pfs/map_query.hpp"
#include "pfs/metrics.hpp"

namespace pfs {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("cooperative: ") + what);
}

const CooperativeOptions& validated(const CooperativeOptions& o) {
  const auto finite_nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  require(finite_nonneg(o.free_log_odds) && o.free_log_odds <= 10.0,
          "free_log_odds must be in [0, 10]");
  require(finite_nonneg(o.obstacle_log_odds) && o.obstacle_log_odds <= 10.0,
          "obstacle_log_odds must be in [0, 10]");
  require(std::isfinite(o.age_time_constant_s) && o.age_time_constant_s > 0.0,
          "age_time_constant_s must be > 0");
  require(finite_nonneg(o.max_age_s), "max_age_s must be >= 0");
  require(std::isfinite(o.sigma_reference_m) && o.sigma_reference_m > 0.0,
          "sigma_reference_m must be > 0");
  require(finite_nonneg(o.max_sigma_m), "max_sigma_m must be >= 0");
  require(finite_nonneg(o.margin_sigmas) && o.margin_sigmas <= 10.0,
          "margin_sigmas must be in [0, 10]");
  require(std::isfinite(o.ego_occupied_below) && o.ego_occupied_below >= 0.0 &&
              o.ego_occupied_below <= 0.5,
          "ego_occupied_below must be in [0, 0.5]");
  require(finite_nonneg(o.ego_clearance_m), "ego_clearance_m must be >= 0");
  require(o.max_maps >= 1 && o.max_maps <= 1024, "max_maps must be in [1, 1024]");
  return o;
}

float logit(float p) {
  const float q = std::clamp(p, 1e-4f, 1.0f - 1e-4f);
  return std::log(q / (1.0f - q));
}

float sigmoid(float l) { return 1.0f / (1.0f + std::exp(-l)); }

}  // namespace

CooperativeMapper::CooperativeMapper(const CooperativeOptions& options,
                                     const ExtractorOptions& extractor)
    : options_(validated(options)), extractor_(extractor) {}

GridView CooperativeMapper::fused() const { return fused_view_; }

bool CooperativeMapper::fuse(const GridView& ego, const PfsMap& ego_map, const Pose2& ego_pose,
                             std::span<const CooperativeInput> received,
                             CooperativeReport& report) {
  const CooperativeOptions& o = options_;
  const int w = ego.width, h = ego.height;
  const double res = ego.resolution_m;
  fused_.create(h, w, CV_32F);
  for (int r = 0; r < h; ++r) {
    const float* src = ego.free_probability + r * ego.stride;
    std::copy(src, src + w, fused_.ptr<float>(r));
  }
  fused_view_ = GridView{fused_.ptr<float>(0), w, h, w, res, ego.origin_m};
  log_odds_.create(h, w, CV_32F);
  log_odds_.setTo(0.0f);
  // What the cooperative map may cover: the ego map's region and the received regions.
  transform_map(ego_map, ego_pose, ego_in_odom_);
  rasterize_pfs_free(ego_in_odom_, ego, union_);

  // The freshest first, at most max_maps.
  std::vector<const CooperativeInput*>& order = order_;  // capacity reused
  order.clear();
  for (const CooperativeInput& in : received)
    if (in.map != nullptr) order.push_back(&in);
  std::sort(order.begin(), order.end(),
            [](const CooperativeInput* a, const CooperativeInput* b) { return a->age_s < b->age_s; });
  if (order.size() > o.max_maps) order.resize(o.max_maps);

  const double clearance2 = o.ego_clearance_m * o.ego_clearance_m;
  const auto near_ego = [&](int col, int row) {
    return (ego.cell_center(col, row) - ego_pose.position()).squaredNorm() < clearance2;
  };
  bool any = false;
  for (const CooperativeInput* in : order) {
    if (!(in->age_s <= o.max_age_s)) {
      ++report.maps_too_old;
      continue;
    }
    const double sigma = in->sigma_position_m;
    if (!(sigma <= o.max_sigma_m) || !std::isfinite(in->sigma_yaw_rad)) {
      ++report.maps_too_uncertain;
      continue;
    }
    const PfsMap& map = *in->map;
    if (map.control_points.size() < 3) continue;
    const double weight = std::exp(-std::max(0.0, in->age_s) / o.age_time_constant_s) /
                          (1.0 + (sigma / o.sigma_reference_m) * (sigma / o.sigma_reference_m));
    MapQuery query(map);
    const Pose2& t = map.map_pose_in_world;  // received map frame -> our odometry frame

    // Bounding box in cells (the curve lies in its control points' hull), one empty cell around.
    double extent = 0.0;
    Vec2 lo(1e300, 1e300), hi(-1e300, -1e300);
    for (const Vec2& p : map.control_points) {
      extent = std::max(extent, p.norm());
      const Vec2 q = t.transform(p);
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
    const int c0 = std::max(0, static_cast<int>(std::floor((lo.x() - ego.origin_m.x()) / res)) - 1);
    const int r0 = std::max(0, static_cast<int>(std::floor((lo.y() - ego.origin_m.y()) / res)) - 1);
    const int c1 = std::min(w, static_cast<int>(std::ceil((hi.x() - ego.origin_m.x()) / res)) + 1);
    const int r1 = std::min(h, static_cast<int>(std::ceil((hi.y() - ego.origin_m.y()) / res)) + 1);
    if (c1 <= c0 || r1 <= r0) continue;
    ++report.maps_used;
    any = true;

    // Free: inside the region by the placement margin (a distance transform of the mask).
    const int bw = c1 - c0, bh = r1 - r0;
    mask_.create(bh, bw, CV_8U);
    // Cell centres into the received map frame: one rotation, then steps along rows and columns.
    const Vec2 step_col = Pose2{0.0, 0.0, -t.yaw_rad}.transform(Vec2(res, 0.0));
    const Vec2 step_row = Pose2{0.0, 0.0, -t.yaw_rad}.transform(Vec2(0.0, res));
    const Vec2 first = t.inverse_transform(ego.cell_center(c0, r0));
    for (int r = 0; r < bh; ++r) {
      std::uint8_t* m = mask_.ptr<std::uint8_t>(r);
      Vec2 p = first + static_cast<double>(r) * step_row;
      for (int c = 0; c < bw; ++c, p += step_col) m[c] = query.is_free(p) ? 255 : 0;
    }
    const double margin_cells =
        o.margin_sigmas * (sigma + in->sigma_yaw_rad * extent) / res;
    const bool erode = margin_cells > 0.0;
    if (erode) cv::distanceTransform(mask_, dist_, cv::DIST_L2, cv::DIST_MASK_3);
    const float free_gain = static_cast<float>(weight * o.free_log_odds);
    for (int r = 0; r < bh; ++r) {
      const std::uint8_t* m = mask_.ptr<std::uint8_t>(r);
      const float* d = erode ? dist_.ptr<float>(r) : nullptr;
      for (int c = 0; c < bw; ++c) {
        if (m[c] == 0 || (erode && d[c] <= margin_cells)) continue;
        const int col = c0 + c, row = r0 + r;
        if (near_ego(col, row)) continue;
        if (fused_.at<float>(row, col) < o.ego_occupied_below) {
          ++report.cells_protected;
          continue;
        }
        log_odds_.at<float>(row, col) += free_gain;
        union_.at<std::uint8_t>(row, col) = 255;
        ++report.cells_free_evidence;
      }
    }

    // Obstacle stretches: occupied evidence on their cells, where the ego does not see free.
    mask_.create(bh, bw, CV_8U);
    mask_.setTo(0);
    constexpr int kShift = 4;  // sub-cell endpoints
    const auto to_px = [&](const Vec2& p_map) {
      const Vec2 q = t.transform(p_map);
      const double x = (q.x() - ego.origin_m.x()) / res - 0.5 - c0;
      const double y = (q.y() - ego.origin_m.y()) / res - 0.5 - r0;
      return cv::Point(static_cast<int>(std::lround(x * (1 << kShift))),
                       static_cast<int>(std::lround(y * (1 << kShift))));
    };
    for (const BoundaryEdge& e : query.boundary())
      if (e.ref.source == BoundarySource::kObstacle)
        cv::line(mask_, to_px(e.a_m), to_px(e.b_m), 255, 1, cv::LINE_8, kShift);
    const float obstacle_gain = static_cast<float>(weight * o.obstacle_log_odds);
    for (int r = 0; r < bh; ++r) {
      const std::uint8_t* m = mask_.ptr<std::uint8_t>(r);
      for (int c = 0; c < bw; ++c) {
        if (m[c] == 0) continue;
        const int col = c0 + c, row = r0 + r;
        if (near_ego(col, row)) continue;
        log_odds_.at<float>(row, col) -= obstacle_gain;
        ++report.cells_obstacle_evidence;
      }
    }
  }
  if (!any) return false;
  for (int r = 0; r < h; ++r) {
    float* f = fused_.ptr<float>(r);
    const float* l = log_odds_.ptr<float>(r);
    const std::uint8_t* u = union_.ptr<std::uint8_t>(r);
    for (int c = 0; c < w; ++c) {
      // Free space in neither map stays out: the grid's free cells beyond both maps' boundaries
      // (say, a plaza the ego sees across but cannot reach) must not join through received space.
      if (u[c] == 0 && f[c] > 0.5f) f[c] = 0.5f;
      if (l[c] == 0.0f) continue;
      const float fused = sigmoid(logit(f[c]) + l[c]);
      // Received evidence never frees what the ego sees occupied (free evidence was not added
      // there; this also holds when several maps' evidence sums up).
      f[c] = f[c] < o.ego_occupied_below ? std::min(f[c], fused) : fused;
    }
  }
  return true;
}

const PfsMap& CooperativeMapper::update(const GridView& ego_grid, const PfsMap& ego_map,
                                        std::span<const CooperativeInput> received,
                                        CooperativeReport* report) {
  CooperativeReport local;
  CooperativeReport& rep = report != nullptr ? *report : local;
  rep = CooperativeReport{};
  const Pose2& ego_pose = ego_map.map_pose_in_world;
  const auto t0 = Clock::now();
  const bool fused = fuse(ego_grid, ego_map, ego_pose, received, rep);
  rep.fuse_ms = ms_since(t0);
  if (!fused) {
    out_ = ego_map;
    return out_;
  }
  const auto t1 = Clock::now();
  const ExtractionResult& result = extractor_.extract(fused_view_, ego_pose);
  transform_map(result.map, ego_pose.inverse(), out_);
  out_.stamp_ns = ego_map.stamp_ns;
  out_.map_pose_in_world = ego_pose;
  rep.extract_ms = ms_since(t1);
  rep.extracted = true;
  return out_;
}

}  // namespace pfs
