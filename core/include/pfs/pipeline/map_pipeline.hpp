// The one pipeline: the rules that turn time-stamped measurements into PFS maps. pfsd's daemon,
// offline replay and the scene evaluator all call it; none re-implements it, so an offline
// number is pfsd's number.
//
//   ego-motion ─▶ EgoMotionBuffer ─┐
//   radar / laser / stereo ─▶ pending (caller-owned) ─▶ stamp order, ready rule ─▶ GridMapper
//                                                     ─▶ Extractor ─▶ map in the map frame
//
// Rules (as pfsd applied them before this class existed, docs/pfsd.md):
// - Measurements are processed in stamp order across sensors (ties: radar, then laser, then
//   stereo). The oldest pending measurement is processed when ego-motion covers its stamp
//   (inside the history or the extrapolation horizon), when it is older than the history
//   (waiting cannot help: the mapper rejects it), or when it has waited max_ego_wait_s on the
//   caller's clock (then the mapper rejects it if the pose is still missing). Otherwise nothing
//   newer is processed either.
// - A map follows every inserted radar or laser scan, and every inserted image while no scan
//   was inserted within scan_timeout_s (a camera-only vehicle, or its radar down), unless
//   (a) its stamp is not after the last extraction's stamp (a late measurement: it is in the
//   grid, and the next map has it; maps never go out with a repeated or backwards stamp), or
//   (b) it is within 1 / max_map_rate_hz of the last extraction's stamp (the map rate is the
//   configuration's, not the writers'). Either is reported as map_skipped and counted.
// - The map is extracted in the odometry (world) frame with the ego pose at the measurement's
//   stamp and moved into the map frame (that pose), which is returned with it.
//
// The caller's clock (`now_ns`) is what waiting and staleness are measured on: wall time in the
// daemon, log time in a replay, scene time in the evaluator. Thread-compatible: one thread owns it.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <type_traits>
#include <vector>

#include <opencv2/core.hpp>

#include "pfs/extract/extractor.hpp"
#include "pfs/grid_view.hpp"
#include "pfs/mapping/grid_mapper.hpp"
#include "pfs/mapping/shared_frame.hpp"
#include "pfs/pfs_map.hpp"
#include "pfs/sensor_data.hpp"

namespace pfs {

enum class Sensor : std::uint8_t { kRadar = 0, kLaser, kStereo };
const char* to_string(Sensor sensor);

/// A measurement handed to the pipeline. Exactly one of the pointers is set; the caller keeps
/// what it points to alive and unchanged until PipelineSink::done() for it.
struct Measurement {
  const RadarScan* radar = nullptr;
  const LaserScan* laser = nullptr;
  const DisparityImage* disparity = nullptr;
  std::int64_t arrival_ns = 0;  ///< on the caller's clock
  void* tag = nullptr;          ///< the caller's (e.g. its input slot)

  /// A radar scan, laser scan or disparity image.
  template <class Sample>
  static Measurement of(const Sample& s, std::int64_t arrival_ns, void* tag = nullptr) {
    Measurement m;
    if constexpr (std::is_same_v<Sample, RadarScan>) {
      m.radar = &s;
    } else if constexpr (std::is_same_v<Sample, LaserScan>) {
      m.laser = &s;
    } else {
      static_assert(std::is_same_v<Sample, DisparityImage>, "not a measurement type");
      m.disparity = &s;
    }
    m.arrival_ns = arrival_ns;
    m.tag = tag;
    return m;
  }
  Sensor sensor() const;
  StampNs stamp_ns() const;
};

struct MapPipelineOptions {
  GridMapperOptions mapping;
  ExtractorOptions extractor;
  /// A measurement whose pose ego-motion does not cover yet waits at most this long.
  double max_ego_wait_s = 0.05;
  /// Images make maps only while no radar or laser scan was inserted within this long.
  double scan_timeout_s = 0.5;
  /// Pending measurements at most (push() refuses more).
  std::size_t max_pending = 64;
  /// At most this many extractions per second of measurement time (by stamp): a measurement
  /// stamped less than 1 / rate after the last extraction is inserted into the grid but makes no
  /// map. Bounds the extraction work any writer can cause. 0 = no limit. 100 Hz keeps every map
  /// of the simulator's scenes (up to four radars and a camera) and of the recordings.
  double max_map_rate_hz = 100.0;
  /// The shared-frame fit of the global pose input (add_global_pose).
  SharedFrameOptions shared_frame;

  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// The map frame's pose in the shared frame at a map's stamp: T_shared_odom (the fit of the
/// global poses) composed with map_pose_in_world, and the fit's uncertainty there.
struct SharedPlacement {
  Pose2 map_pose_in_shared;
  double sigma_position_m = 0.0;  ///< at the map frame's origin (the yaw's lever included)
  double sigma_yaw_rad = 0.0;
  /// |map stamp - the fit's newest pair| [s]: at most SharedFrameOptions::max_age_s.
  double age_s = 0.0;
};

/// A map as the pipeline made it. References are valid during the callback only.
struct PipelineMap {
  const PfsMap& map;                     ///< in the map frame; stamp and map_pose_in_world set
  const EgoPoseResult& pose;             ///< the ego pose at the stamp it was made with
  const ExtractionResult& extraction;    ///< in the odometry frame, with timings
  const GridView& grid;                  ///< the free probability the extractor saw
  /// None while there is no fit, or its newest pair is more than max_age_s from the map's
  /// stamp: the map has no shared frame (its V2V sample says so).
  std::optional<SharedPlacement> shared;
};

/// Why an inserted measurement that would have made a map did not.
enum class MapSkip : std::uint8_t {
  kStampNotAfterLastMap = 0,  ///< stamp <= the last extraction's stamp (late or repeated)
  kRateLimit,                 ///< within 1 / max_map_rate_hz of the last extraction's stamp
  kCount
};
const char* to_string(MapSkip skip);

/// What happens to each measurement, in order: started, then rejected or inserted, then (after
/// an insertion) map, extraction_failed or map_skipped when a map was due, then done.
class PipelineSink {
 public:
  virtual ~PipelineSink() = default;
  virtual void started(const Measurement&) {}
  virtual void rejected(const Measurement&, SampleError) {}
  virtual void inserted(const Measurement&, const MapperUpdate&) {}
  virtual void map(const Measurement&, const PipelineMap&) {}
  /// The extractor refused the grid (std::invalid_argument, e.g. the ego pose outside it).
  virtual void extraction_failed(const Measurement&, const char* /*what*/) {}
  /// A map was due but not made (MapSkip says why); the measurement is in the grid.
  virtual void map_skipped(const Measurement&, MapSkip) {}
  /// The pipeline no longer refers to the measurement.
  virtual void done(const Measurement&) {}
};

class MapPipeline {
 public:
  /// Throws std::invalid_argument for invalid options (as the mapper and extractor do).
  explicit MapPipeline(const MapPipelineOptions& options);

  /// Integrates one ego-motion sample (`now_ns`: the clock for the future-stamp check; none =
  /// no check). Returns why it was not integrated, or kNone.
  SampleError add_ego_motion(const EgoMotion& sample, std::optional<StampNs> now_ns = std::nullopt);

  /// One global pose sample: paired with the odometry pose at its stamp and fitted
  /// (SharedFrameEstimator). Returns kNone when it entered the fit, else why not: kStampInFuture
  /// (beyond ego_motion.max_future_s of `now_ns`), the ego-motion history's reasons
  /// (kNoEgoMotion, kStampBeforeHistory, kStampAfterEgoMotion: the odometry pose at its stamp is
  /// not known), or the estimator's (kUncertain, kOutlier, kStampBackwards, ...).
  SampleError add_global_pose(const GlobalPose& sample,
                              std::optional<StampNs> now_ns = std::nullopt);
  const SharedFrameEstimator& shared_frame() const { return shared_frame_; }
  /// The map frame of a map at `stamp_ns` with pose `map_pose_in_world`, in the shared frame
  /// (none: no fit, or too old for that stamp).
  std::optional<SharedPlacement> shared_placement(StampNs stamp_ns,
                                                  const Pose2& map_pose_in_world) const;

  /// Queues a measurement. False (and nothing is referenced) when max_pending are waiting.
  bool push(const Measurement& m);

  /// Processes every pending measurement that is ready at `now_ns`, in stamp order. Returns how
  /// many were processed.
  int process(std::int64_t now_ns, PipelineSink& sink);

  /// Processes every pending measurement in stamp order, ready or not (the end of a recording:
  /// no more ego-motion will come). Returns how many.
  int flush(std::int64_t now_ns, PipelineSink& sink);

  std::size_t pending() const { return pending_.size(); }
  const GridMapper& mapper() const { return mapper_; }
  GridMapper& mapper() { return mapper_; }
  const Extractor& extractor() const { return extractor_; }
  Extractor& extractor() { return extractor_; }
  const MapPipelineOptions& options() const { return options_; }
  void set_max_ego_wait_s(double s) { options_.max_ego_wait_s = s; }
  /// Maps not made, by reason (MapSkip), since construction.
  std::uint64_t maps_skipped(MapSkip why) const { return skipped_[static_cast<std::size_t>(why)]; }

 private:
  bool ready(const Measurement& m, std::int64_t now_ns) const;
  int run(std::int64_t now_ns, bool all, PipelineSink& sink);
  void handle(const Measurement& m, std::int64_t now_ns, PipelineSink& sink);
  bool map_due(Sensor sensor, std::int64_t now_ns) const;
  /// The stamp order and the rate limit; false after reporting map_skipped.
  bool extraction_due(const Measurement& m, PipelineSink& sink);

  MapPipelineOptions options_;
  GridMapper mapper_;
  Extractor extractor_;
  SharedFrameEstimator shared_frame_;
  std::vector<Measurement> pending_;
  std::optional<std::int64_t> last_scan_inserted_ns_;  ///< caller's clock
  std::optional<StampNs> last_extraction_stamp_ns_;    ///< measurement stamp of the last one
  std::int64_t min_map_interval_ns_ = 0;               ///< from max_map_rate_hz
  std::array<std::uint64_t, static_cast<std::size_t>(MapSkip::kCount)> skipped_{};
  cv::Mat free_probability_;
  PfsMap map_out_;
};

}  // namespace pfs
