// Inverse sensor model of a radar (or any range/bearing detection list, e.g. a laser scan):
// occupied evidence around each detection, free evidence along the beam up to it, nothing beyond
// it within the beam's width; weak free evidence along beams that saw nothing.
#pragma once

#include <cstdint>
#include <vector>

#include "pfs/mapping/ego_motion.hpp"
#include "pfs/mapping/occupancy_grid.hpp"
#include "pfs/sensor_data.hpp"

namespace pfs {

struct RadarModelOptions {
  double hit_probability = 0.7;    ///< occupancy probability at a detection's centre, (0.5, 1)
  double miss_probability = 0.4;   ///< occupancy probability of a cell a beam crossed, (0, 0.5)
  /// Occupied evidence spreads as a Gaussian over range and azimuth, cut at this many sigma.
  /// Its tail is weak (+0.11 log-odds at 2 sigma at the default hit_probability, against -0.41
  /// for a free crossing) but beats the scan's own free evidence (occupied beats free within a
  /// batch), so a wide cut leaves a strip before every wall that never becomes free; a narrow
  /// one lets free space through rows of thin posts (the left turn's bollards 1.5 m apart:
  /// docs/grid-mapping.md). 2.25 is as narrow as kept those closed as often as 2.5 did.
  double occupied_extent_sigma = 2.25;
  /// Free evidence stops this many range sigma before a detection: 1 ends it inside the
  /// occupied footprint, so the two meet with no strip of neither in between (2 left one).
  double free_margin_sigma = 1.0;
  /// Lower bounds for the scan's accuracies, so a sensor reporting 0 still gets a footprint.
  double min_range_sigma_m = 0.05;
  double min_azimuth_sigma_rad = 0.002;
  /// Half the angular width of a radar beam [rad]: a detection hides what lies behind it for
  /// every direction within this of its azimuth (at least its azimuth sigma and one bin), so a
  /// wall whose detections are a ray spacing apart, or miss a ray, still shadows all of it.
  double beam_half_width_rad = 0.0175;
  /// Beams in the FOV that no detection shadows are free up to the range below, with the weaker
  /// no_detection_miss_probability: a radar that sees nothing within the range where it would
  /// have seen an object is weak evidence of free space. Occupied evidence dominates (a hit is
  /// worth several misses), so a wall missed now and then is not erased.
  bool free_when_no_detection = true;
  /// Range limit of that free space [m]; 0 = the scan's range_max_m.
  double no_detection_free_range_m = 0.0;
  /// Occupancy probability of a cell crossed by a beam that saw nothing, in
  /// [miss_probability, 0.5).
  double no_detection_miss_probability = 0.45;
  /// A scan with at least this many detections is taken as a full list, truncated to the
  /// nearest targets as radars do with a fixed-size list: its beams without a detection are then
  /// free only up to its farthest detection. 0 = lists are never truncated.
  int detection_list_capacity = 256;
  /// Drop detections whose ego-compensated range rate exceeds this [m/s]; 0 = keep all.
  double moving_range_rate_threshold_mps = 0.5;

  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// What one scan did.
struct RadarUpdateStats {
  int detections_used = 0;
  int detections_moving = 0;   ///< removed as moving targets
  int beams = 0;               ///< angular bins cast
  int cells_changed = 0;
  /// Cells the occupied footprints visited (their bounding boxes inside the grid): the part of
  /// the cost that grows with the accuracies, counted so tests can bound it without a clock.
  std::int64_t footprint_cells = 0;
};

/// Expected raw range rate [m/s] of a static target seen at (azimuth, elevation) by a sensor at
/// `mounting`, when the vehicle moves with `rates` (rigid body, CTRV). Positive = receding.
double static_range_rate_mps(const MountingPose& mounting, const EgoRates& rates,
                             double azimuth_rad, double elevation_rad);

/// Radar inverse sensor model. The FOV is split into angular bins fine enough that neighbouring
/// beams are at most one cell apart at the longest range; each detection (static or moving: a
/// moving car hides what is behind it too) claims the bins within the beam's half width and
/// limits their free range. Buffers are sized in the constructor for the
/// widest FOV the grid can need (2 pi at the grid's half diagonal). Thread-compatible.
class RadarInverseModel {
 public:
  RadarInverseModel(const RadarModelOptions& options, const OccupancyGrid& grid);

  /// Inserts a scan that passed validate_radar_scan(), seen from `ego_pose_in_world` at the
  /// scan's stamp while moving with `rates`. Allocation-free.
  RadarUpdateStats insert(const RadarScan& scan, const Pose2& ego_pose_in_world,
                          const EgoRates& rates, OccupancyGrid& grid);

  const RadarModelOptions& options() const { return options_; }

 private:
  RadarModelOptions options_;
  LogOdds miss_delta_ = 0;
  LogOdds no_detection_miss_delta_ = 0;
  double max_ray_length_m_ = 0.0;
  std::vector<LogOdds> hit_lut_;   ///< occupied log-odds by squared Mahalanobis distance bucket
  double hit_lut_scale_ = 0.0;     ///< buckets per unit of squared distance
  std::vector<float> bin_free_range_m_;  ///< per angular bin; < 0 = no detection
  std::vector<LogOdds> bin_delta_;       ///< per angular bin: its free evidence
};

}  // namespace pfs
