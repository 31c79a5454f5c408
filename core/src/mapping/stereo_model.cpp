#include "pfs/mapping/stereo_model.hpp"

#include <algorithm>
#include <cmath>

#include "mounting.hpp"

namespace pfs {

using mapping_detail::in_open_interval;
using mapping_detail::require;

void StereoModelOptions::validate() const {
  require(in_open_interval(hit_probability, 0.5, 1.0), "hit_probability", "must be in (0.5, 1)");
  require(in_open_interval(miss_probability, 0.0, 0.5), "miss_probability",
          "must be in (0, 0.5)");
  require(std::isfinite(ground_tolerance_m) && ground_tolerance_m >= 0.0, "ground_tolerance_m",
          "must be >= 0");
  require(std::isfinite(obstacle_min_height_m) && obstacle_min_height_m > ground_tolerance_m,
          "obstacle_min_height_m", "must be > ground_tolerance_m");
  require(std::isfinite(obstacle_max_height_m) && obstacle_max_height_m > obstacle_min_height_m,
          "obstacle_max_height_m", "must be > obstacle_min_height_m");
  require(std::isfinite(min_depth_m) && min_depth_m > 0.0, "min_depth_m", "must be > 0");
  require(std::isfinite(max_depth_m) && max_depth_m > min_depth_m && max_depth_m <= 1000.0,
          "max_depth_m", "must be in (min_depth_m, 1000]");
  require(in_open_interval(disparity_sigma_px, 0.0, 100.0), "disparity_sigma_px",
          "must be in (0, 100)");
  require(std::isfinite(free_margin_sigma) && free_margin_sigma >= 0.0, "free_margin_sigma",
          "must be >= 0");
  require(pixel_step >= 1 && pixel_step <= 64, "pixel_step", "must be in [1, 64]");
}

namespace {
constexpr int kDepthBuckets = 512;
}

StereoInverseModel::StereoInverseModel(const StereoModelOptions& options,
                                       const OccupancyGrid& /*grid*/)
    : options_(options) {
  options_.validate();
  miss_delta_ = log_odds_from_probability(options_.miss_probability);
  hit_by_depth_.resize(kDepthBuckets);
  hit_lut_depth_scale_ = kDepthBuckets / options_.max_depth_m;
}

void StereoInverseModel::build_hit_lut(double focal_baseline_px_m, double resolution_m) {
  // A point at depth z is somewhere within sigma_z = z^2 / (f b) sigma_d along the ray; the
  // evidence its cell gets is scaled by the probability mass of that Gaussian inside one cell
  // (erf(res / (2 sqrt 2 sigma))), so far, uncertain points count for less.
  for (int i = 0; i < kDepthBuckets; ++i) {
    const double z = (i + 0.5) / hit_lut_depth_scale_;
    const double sigma_z = z * z / focal_baseline_px_m * options_.disparity_sigma_px;
    const double mass = std::erf(resolution_m / (2.0 * std::sqrt(2.0) * sigma_z));
    const double p = 0.5 + (options_.hit_probability - 0.5) * std::min(1.0, mass);
    LogOdds l = log_odds_from_probability(p);
    if (l < 1) l = 1;  // a seen obstacle is never "no evidence"
    hit_by_depth_[static_cast<std::size_t>(i)] = l;
  }
  hit_lut_focal_baseline_ = focal_baseline_px_m;
}

StereoUpdateStats StereoInverseModel::insert(const DisparityImage& image,
                                             const MountingPose& mounting,
                                             const Pose2& ego_pose_in_world,
                                             OccupancyGrid& grid) {
  StereoUpdateStats stats;
  const int w = static_cast<int>(image.width), h = static_cast<int>(image.height);
  // Grow-only buffers: allocation happens on the first image of a new, larger size only. Their
  // size is bounded by SampleLimits::max_image_width / max_image_height (GridMapper checks).
  if (row_dir_.size() < 3u * h) row_dir_.resize(3u * h);
  if (col_dir_.size() < 3u * w) col_dir_.resize(3u * w);
  if (columns_.size() < static_cast<std::size_t>(w)) columns_.resize(w);
  const double fb = image.fx_px * image.baseline_m;
  const double res = grid.resolution_m();
  if (fb != hit_lut_focal_baseline_) build_hit_lut(fb, res);

  // Camera in the world frame (planar ego pose, 3-D mounting).
  const MountingPose& m = mounting;
  const double cy = std::cos(ego_pose_in_world.yaw_rad), sy = std::sin(ego_pose_in_world.yaw_rad);
  Eigen::Matrix3d rz;
  rz << cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0;
  const Eigen::Matrix3d r_world = rz * mapping_detail::rotation_matrix(m);
  const Vec2 cam = ego_pose_in_world.transform({m.x_m, m.y_m});
  const double cam_z = m.z_m;

  // Ray of pixel (u, v) at unit depth in the body frame: (1, -(u - cx)/fx, -(v - cy)/fy); in the
  // world frame it splits into a per-row and a per-column part.
  for (int v = 0; v < h; ++v) {
    const double b = -(v - image.cy_px) / image.fy_px;
    const Eigen::Vector3d d = r_world.col(0) + b * r_world.col(2);
    for (int k = 0; k < 3; ++k) row_dir_[3u * v + k] = static_cast<float>(d[k]);
  }
  for (int u = 0; u < w; ++u) {
    const double a = -(u - image.cx_px) / image.fx_px;
    const Eigen::Vector3d d = a * r_world.col(1);
    for (int k = 0; k < 3; ++k) col_dir_[3u * u + k] = static_cast<float>(d[k]);
  }
  std::fill_n(columns_.begin(), w, ColumnState{});

  // Depth limits as raw-disparity limits, so skipped pixels cost no division.
  const double fb_raw = fb / image.disparity_scale;  // depth = fb_raw / raw
  const double raw_lo_d = std::ceil(fb_raw / options_.max_depth_m);
  const double raw_hi_d = std::floor(fb_raw / options_.min_depth_m);
  const auto raw_lo = static_cast<std::uint32_t>(std::clamp(raw_lo_d, 1.0, 65536.0));
  const auto raw_hi = static_cast<std::uint32_t>(std::clamp(raw_hi_d, 0.0, 65535.0));
  const auto fbr = static_cast<float>(fb_raw);
  const auto cz = static_cast<float>(cam_z);
  const auto ground_tol = static_cast<float>(options_.ground_tolerance_m);
  const auto obs_lo = static_cast<float>(options_.obstacle_min_height_m);
  const auto obs_hi = static_cast<float>(options_.obstacle_max_height_m);
  const auto depth_scale = static_cast<float>(hit_lut_depth_scale_);
  const std::uint16_t invalid = image.invalid_value;
  const int step = options_.pixel_step;
  const LogOdds miss = miss_delta_;
  const double cam_x = cam.x(), cam_y = cam.y();
  // Camera in continuous grid cell coordinates: per pixel, the cell is cam + point / res in
  // float (the grid spans at most 16384 cells, far inside float's exact range).
  const Vec2 origin = grid.origin_in_world_m();
  const auto inv_res = static_cast<float>(1.0 / res);
  const auto cam_gx = static_cast<float>((cam_x - origin.x()) / res);
  const auto cam_gy = static_cast<float>((cam_y - origin.y()) / res);
  std::int32_t last_ground_idx = -1;

  // Bottom-up: in each column the near ground comes before the obstacles. Ground before a
  // column's first obstacle is covered by the column's free ray below; only ground seen beyond
  // an obstacle (over a low one) needs its own cell update, which saves most per-pixel updates.
  for (int v = ((h - 1) / step) * step; v >= 0; v -= step) {
    const std::uint16_t* row = image.data.data() + static_cast<std::ptrdiff_t>(v) * w;
    const float rx = row_dir_[3u * v], ry = row_dir_[3u * v + 1], rzv = row_dir_[3u * v + 2];
    for (int u = 0; u < w; u += step) {
      const std::uint32_t raw = row[u];
      if (raw == invalid || raw < raw_lo || raw > raw_hi) continue;
      ++stats.points_valid;
      const float depth = fbr / static_cast<float>(raw);
      const float* cd = &col_dir_[3u * u];
      const float z = cz + depth * (rzv + cd[2]);
      const bool ground = std::abs(z) <= ground_tol;
      const bool obstacle = z >= obs_lo && z <= obs_hi;
      if (!ground && !obstacle) continue;
      const float px = depth * (rx + cd[0]), py = depth * (ry + cd[1]);  // camera-relative
      const float dist2 = px * px + py * py;
      ColumnState& col = columns_[static_cast<std::size_t>(u)];
      if (ground) {
        ++stats.points_ground;
        if (col.obstacle_dist2 > 0.0f && dist2 > col.obstacle_dist2) {
          const std::int32_t idx =
              grid.storage_index_from_cells(cam_gx + px * inv_res, cam_gy + py * inv_res);
          // Neighbouring ground pixels often share a cell: skip the repeated stage.
          if (idx >= 0 && idx != last_ground_idx) grid.stage(idx, miss);
          last_ground_idx = idx;
        }
        if (col.ground_near_dist2 == 0.0f || dist2 < col.ground_near_dist2) {
          col.ground_near_dist2 = dist2;
          col.ground_near_x = px;
          col.ground_near_y = py;
        }
        if (dist2 > col.ground_far_dist2) {
          col.ground_far_dist2 = dist2;
          col.ground_far_x = px;
          col.ground_far_y = py;
        }
      } else {
        ++stats.points_obstacle;
        const std::int32_t idx =
            grid.storage_index_from_cells(cam_gx + px * inv_res, cam_gy + py * inv_res);
        if (idx >= 0) {
          const int bucket = std::min(kDepthBuckets - 1, static_cast<int>(depth * depth_scale));
          grid.stage(idx, hit_by_depth_[static_cast<std::size_t>(bucket)]);
        }
        if (col.obstacle_dist2 == 0.0f || dist2 < col.obstacle_dist2) {
          col.obstacle_dist2 = dist2;
          col.obstacle_x = px;
          col.obstacle_y = py;
          col.obstacle_depth = depth;
        }
      }
    }
  }

  // Each column's ray is free from its nearest ground point up to its first obstacle (minus the
  // depth uncertainty), or up to its farthest ground point when it saw no obstacle.
  for (int u = 0; u < w; u += step) {
    const ColumnState& col = columns_[static_cast<std::size_t>(u)];
    if (col.ground_near_dist2 <= 0.0f) continue;
    double ex, ey;
    if (col.obstacle_dist2 > 0.0f) {
      ++stats.columns_with_obstacle;
      const double dist = std::sqrt(static_cast<double>(col.obstacle_dist2));
      const double zd = col.obstacle_depth;
      const double sigma_z = zd * zd / fb * options_.disparity_sigma_px;
      const double margin = std::max(options_.free_margin_sigma * sigma_z, res);
      const double end = dist - margin;
      if (end * end <= col.ground_near_dist2) continue;
      ex = col.obstacle_x * end / dist;
      ey = col.obstacle_y * end / dist;
    } else {
      ex = col.ground_far_x;
      ey = col.ground_far_y;
    }
    grid.stage_segment({cam_x + col.ground_near_x, cam_y + col.ground_near_y},
                       {cam_x + ex, cam_y + ey}, miss);
  }
  stats.cells_changed = grid.commit();
  return stats;
}

}  // namespace pfs
