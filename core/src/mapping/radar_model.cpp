#include "pfs/mapping/radar_model.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

#include "mounting.hpp"

namespace pfs {

using mapping_detail::in_open_interval;
using mapping_detail::require;

void RadarModelOptions::validate() const {
  require(in_open_interval(hit_probability, 0.5, 1.0), "hit_probability", "must be in (0.5, 1)");
  require(in_open_interval(miss_probability, 0.0, 0.5), "miss_probability",
          "must be in (0, 0.5)");
  require(in_open_interval(occupied_extent_sigma, 0.0, 10.0), "occupied_extent_sigma",
          "must be in (0, 10)");
  require(std::isfinite(free_margin_sigma) && free_margin_sigma >= 0.0, "free_margin_sigma",
          "must be >= 0");
  require(in_open_interval(min_range_sigma_m, 0.0, 100.0), "min_range_sigma_m",
          "must be in (0, 100)");
  require(in_open_interval(min_azimuth_sigma_rad, 0.0, 1.0), "min_azimuth_sigma_rad",
          "must be in (0, 1)");
  require(std::isfinite(no_detection_free_range_m) && no_detection_free_range_m >= 0.0,
          "no_detection_free_range_m", "must be >= 0 (0 = the scan's range_max_m)");
  require(std::isfinite(beam_half_width_rad) && beam_half_width_rad >= 0.0 &&
              beam_half_width_rad < 0.5,
          "beam_half_width_rad", "must be in [0, 0.5)");
  require(std::isfinite(no_detection_miss_probability) &&
              no_detection_miss_probability >= miss_probability &&
              no_detection_miss_probability < 0.5,
          "no_detection_miss_probability", "must be in [miss_probability, 0.5)");
  require(detection_list_capacity >= 0, "detection_list_capacity",
          "must be >= 0 (0 = lists are never truncated)");
  require(std::isfinite(moving_range_rate_threshold_mps) && moving_range_rate_threshold_mps >= 0.0,
          "moving_range_rate_threshold_mps", "must be >= 0 (0 = keep moving targets)");
}

double static_range_rate_mps(const MountingPose& mounting, const EgoRates& rates,
                             double azimuth_rad, double elevation_rad) {
  // Velocity of the sensor origin on the rigid vehicle: v e_x + omega e_z x r.
  const Eigen::Vector3d v_sensor(rates.speed_mps - rates.yaw_rate_radps * mounting.y_m,
                                 rates.yaw_rate_radps * mounting.x_m, 0.0);
  const double ce = std::cos(elevation_rad);
  const Eigen::Vector3d dir_sensor(ce * std::cos(azimuth_rad), ce * std::sin(azimuth_rad),
                                   std::sin(elevation_rad));
  const Eigen::Vector3d dir_vehicle = mapping_detail::rotation_matrix(mounting) * dir_sensor;
  // A static target approaches at the sensor's speed along the line of sight.
  return -dir_vehicle.dot(v_sensor);
}

namespace {
constexpr int kHitLutSize = 1024;

/// floor(v) clamped to [lo, hi], for any double (NaN gives lo). Casting first is undefined once
/// v leaves int's range, which a footprint bound does for accuracies or ranges of 1e30; so the
/// clamp comes before the conversion. A lower bound clamped to [0, n] and an upper bound to
/// [-1, n - 1] give an empty loop when the footprint misses the grid.
int floor_index(double v, int lo, int hi) {
  if (!(v > lo)) return lo;
  if (v >= hi) return hi;
  return static_cast<int>(std::floor(v));
}
}  // namespace

RadarInverseModel::RadarInverseModel(const RadarModelOptions& options, const OccupancyGrid& grid)
    : options_(options) {
  options_.validate();
  miss_delta_ = log_odds_from_probability(options_.miss_probability);
  no_detection_miss_delta_ = log_odds_from_probability(options_.no_detection_miss_probability);
  const double k2 = options_.occupied_extent_sigma * options_.occupied_extent_sigma;
  hit_lut_scale_ = kHitLutSize / k2;
  hit_lut_.resize(kHitLutSize + 1);
  for (int i = 0; i <= kHitLutSize; ++i) {
    // Bucket centre, so the LUT is unbiased.
    const double m2 = (i + 0.5) / hit_lut_scale_;
    const double p = 0.5 + (options_.hit_probability - 0.5) * std::exp(-0.5 * m2);
    hit_lut_[static_cast<std::size_t>(i)] = log_odds_from_probability(p);
  }
  const OccupancyGridOptions& g = grid.options();
  max_ray_length_m_ = std::hypot(g.size_x_m, g.size_y_m);  // corner to corner
  // Beams at most one cell apart at the longest ray, over a full turn.
  const auto max_bins = static_cast<std::size_t>(
      std::ceil(2.0 * M_PI * max_ray_length_m_ / grid.resolution_m()) + 2.0);
  bin_free_range_m_.assign(max_bins, -1.0f);
  bin_delta_.assign(max_bins, 0);
}

RadarUpdateStats RadarInverseModel::insert(const RadarScan& scan, const Pose2& ego_pose_in_world,
                                           const EgoRates& rates, OccupancyGrid& grid) {
  RadarUpdateStats stats;
  const MountingPose& m = scan.mounting;
  const Pose2 sensor = ego_pose_in_world.compose({m.x_m, m.y_m, m.yaw_rad});
  const Vec2 s = sensor.position();
  const double res = grid.resolution_m();

  // Longest useful ray: to the farthest grid corner, and no farther than the sensor sees.
  const Vec2 o = grid.origin_in_world_m();
  const double gx = grid.width() * res, gy = grid.height() * res;
  const double far_x = std::max(std::abs(s.x() - o.x()), std::abs(o.x() + gx - s.x()));
  const double far_y = std::max(std::abs(s.y() - o.y()), std::abs(o.y() + gy - s.y()));
  const double free_range_no_detection =
      options_.no_detection_free_range_m > 0.0
          ? std::min(options_.no_detection_free_range_m, scan.range_max_m)
          : scan.range_max_m;
  const double longest = std::min({std::hypot(far_x, far_y), scan.range_max_m,
                                   max_ray_length_m_});
  const double fov = std::min(scan.fov_azimuth_rad, 2.0 * M_PI);
  const double wanted_bins = std::ceil(fov * longest / res);
  const int n_bins = static_cast<int>(
      std::clamp(wanted_bins, 1.0, static_cast<double>(bin_free_range_m_.size())));
  const double step = fov / n_bins;
  const double half_fov = 0.5 * fov;
  std::fill_n(bin_free_range_m_.begin(), n_bins, -1.0f);

  const double sigma_r = std::max(scan.range_accuracy_m, options_.min_range_sigma_m);
  const double sigma_az = std::max(scan.azimuth_accuracy_rad, options_.min_azimuth_sigma_rad);
  // The cell's own extent blurs the footprint (variance of a uniform cell: res^2 / 12), so a
  // detection always marks at least its own cell at nearly full strength.
  const double cell_var = res * res / 12.0;
  const double var_r = sigma_r * sigma_r + cell_var;
  const double k = options_.occupied_extent_sigma;
  const double k2 = k * k;
  const double threshold = options_.moving_range_rate_threshold_mps;
  const Vec2 o_center = o + Vec2(0.5 * res, 0.5 * res);

  // A detection hides what lies behind it over the beam's width, and at least over its own
  // azimuth uncertainty and bin.
  const double shadow_half_width =
      std::max({options_.beam_half_width_rad, sigma_az, 0.5 * step});

  double farthest_m = 0.0;
  for (const RadarDetection& d : scan.detections) {
    const double ground_range = d.range_m * std::cos(d.elevation_rad);
    farthest_m = std::max(farthest_m, ground_range);
    // The detection shadows the bins within the beam's width: free evidence stops before it.
    // Capped at the longest ray before it becomes a float (as every bin's range is below).
    const double free_range =
        std::min(std::max(0.0, ground_range - options_.free_margin_sigma * sigma_r), longest);
    const int b_lo = floor_index((d.azimuth_rad - shadow_half_width + half_fov) / step, 0, n_bins);
    const int b_hi =
        floor_index((d.azimuth_rad + shadow_half_width + half_fov) / step, -1, n_bins - 1);
    for (int b = b_lo; b <= b_hi; ++b) {
      float& f = bin_free_range_m_[static_cast<std::size_t>(b)];
      if (f < 0.0f || free_range < f) f = static_cast<float>(free_range);
    }
    // A moving target is left to object tracking: it shadows (above) but is not mapped.
    if (threshold > 0.0) {
      const double rr_static = static_range_rate_mps(m, rates, d.azimuth_rad, d.elevation_rad);
      if (std::abs(d.range_rate_mps - rr_static) > threshold) {
        ++stats.detections_moving;
        continue;
      }
    }
    ++stats.detections_used;
    const double theta = sensor.yaw_rad + d.azimuth_rad;
    const double ux = std::cos(theta), uy = std::sin(theta);
    const double px = s.x() + ground_range * ux, py = s.y() + ground_range * uy;
    const double sigma_t = ground_range * sigma_az;
    const double var_t = sigma_t * sigma_t + cell_var;
    const double inv_var_r = 1.0 / var_r, inv_var_t = 1.0 / var_t;
    // Axis-aligned half extents of the k-sigma ellipse.
    const double hx = k * std::sqrt(var_r * ux * ux + var_t * uy * uy);
    const double hy = k * std::sqrt(var_r * uy * uy + var_t * ux * ux);
    const int c_lo = floor_index((px - hx - o.x()) / res, 0, grid.width());
    const int c_hi = floor_index((px + hx - o.x()) / res, -1, grid.width() - 1);
    const int r_lo = floor_index((py - hy - o.y()) / res, 0, grid.height());
    const int r_hi = floor_index((py + hy - o.y()) / res, -1, grid.height() - 1);
    if (c_hi >= c_lo && r_hi >= r_lo)
      stats.footprint_cells += static_cast<std::int64_t>(c_hi - c_lo + 1) * (r_hi - r_lo + 1);
    for (int r = r_lo; r <= r_hi; ++r) {
      const double dy = o_center.y() + r * res - py;
      for (int c = c_lo; c <= c_hi; ++c) {
        const double dx = o_center.x() + c * res - px;
        const double a = dx * ux + dy * uy;   // along the beam
        const double b = -dx * uy + dy * ux;  // across
        const double m2 = a * a * inv_var_r + b * b * inv_var_t;
        if (!(m2 < k2)) continue;  // also NaN (0 * inf once a variance overflows)
        grid.stage(grid.storage_index_of_cell(c, r),
                   hit_lut_[static_cast<std::size_t>(m2 * hit_lut_scale_)]);
      }
    }
  }

  // A full detection list holds the nearest targets only (the sensor dropped the rest): a beam
  // without a detection then says nothing beyond the farthest one listed, where a dropped
  // target may lie. Without this, the corner radars in the roundabout, whose lists are full in
  // most scans, painted free space through the far hedges into the gardens behind.
  double free_range_silent = free_range_no_detection;
  if (options_.detection_list_capacity > 0 &&
      scan.detections.size() >= static_cast<std::size_t>(options_.detection_list_capacity))
    free_range_silent = std::min(free_range_silent, farthest_m);
  // Each bin's free range and evidence.
  for (int b = 0; b < n_bins; ++b) {
    float& f = bin_free_range_m_[static_cast<std::size_t>(b)];
    LogOdds delta = miss_delta_;
    if (f < 0.0f) {
      f = options_.free_when_no_detection ? static_cast<float>(std::min(free_range_silent, longest))
                                          : 0.0f;
      delta = no_detection_miss_delta_;
    }
    f = static_cast<float>(std::min(static_cast<double>(f), longest));
    bin_delta_[static_cast<std::size_t>(b)] = delta;
  }
  // Free space along each bin's centre ray. The bins are one cell apart at the longest range,
  // so near the sensor they crowd into the same cells: a bin whose index is an odd multiple of
  // 2^k is needed only beyond longest / 2^(k+1), where the bins at multiples of 2^(k+1) drift
  // more than a cell apart. It starts there when both of those neighbours reach that far with
  // evidence at least as strong (then they and their own neighbours cover the cells before);
  // otherwise it starts at range_min. Directions by rotation recurrence: two sin/cos per scan
  // instead of two per beam.
  const double a0 = sensor.yaw_rad - half_fov + 0.5 * step;
  double dx = std::cos(a0), dy = std::sin(a0);
  const double cs = std::cos(step), sn = std::sin(step);
  const double range_min = scan.range_min_m;
  for (int b = 0; b < n_bins; ++b) {
    const auto ub = static_cast<std::size_t>(b);
    const double f = bin_free_range_m_[ub];
    const LogOdds delta = bin_delta_[ub];
    double start = range_min;
    if (b > 0) {
      const int half_gap = 1 << std::countr_zero(static_cast<unsigned>(b));
      const double needed_from = longest / (2.0 * half_gap);
      if (needed_from > range_min && b + half_gap < n_bins) {
        const auto lo = static_cast<std::size_t>(b - half_gap);
        const auto hi = static_cast<std::size_t>(b + half_gap);
        if (bin_free_range_m_[lo] >= needed_from && bin_free_range_m_[hi] >= needed_from &&
            bin_delta_[lo] <= delta && bin_delta_[hi] <= delta)
          start = needed_from;
      }
    }
    if (f > start) {
      grid.stage_segment({s.x() + start * dx, s.y() + start * dy},
                         {s.x() + f * dx, s.y() + f * dy}, delta);
      ++stats.beams;
    }
    const double ndx = dx * cs - dy * sn;
    dy = dx * sn + dy * cs;
    dx = ndx;
  }
  stats.cells_changed = grid.commit();
  return stats;
}

}  // namespace pfs
