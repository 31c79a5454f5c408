// Status: what the daemon says about itself on rt/pfs/status, to systemd and in its log. Keeps
// the sliding windows (pipeline time, latency and its parts) and the rate meters, and builds the
// Status sample and the one-line summary from the daemon's counters. Pipeline thread only.
#pragma once

#include <cstdint>
#include <string>

#include "pfs/mapping/ground_plane.hpp"
#include "pfs_msgs/msg/Status.h"
#include "pfsd/config/daemon_config.hpp"
#include "pfsd/daemon/daemon.hpp"
#include "pfsd/daemon/health.hpp"
#include "pfsd/daemon/inputs.hpp"
#include "pfsd/daemon/radio_watch.hpp"
#include "pfsd/daemon/v2v_placer.hpp"
#include "pfsd/daemon/v2v_receiver.hpp"
#include "pfsd/daemon/v2v_sender.hpp"

namespace pfsd {

/// One input's entry of a Status (pfsd's and the radio process').
void fill_input_status(pfs_msgs::msg::InputStatus& in, const InputHealth& h, double rate_hz,
                       std::int64_t now_ns, const ArrivalRateCheck* arrival = nullptr);

class StatusReport {
 public:
  explicit StatusReport(const DaemonConfig& config);

  /// One map: its pipeline time and, when the trigger had a source timestamp, its latency.
  void map_done(double cycle_ms, std::int64_t source_ns, std::int64_t now_ns);
  /// Where a map's latency went (DaemonStats has the sums): DDS in, queue wait, processing,
  /// write.
  void latency_parts(std::int64_t source_ns, std::int64_t arrival_ns, std::int64_t start_ns,
                     std::int64_t write_start_ns, std::int64_t write_end_ns, DaemonStats& stats);
  void log_latency_parts();

  /// The state the summary and Status describe.
  struct Snapshot {
    const Inputs& inputs;
    const DaemonStats& stats;
    const V2vSender* v2v;  ///< null when V2V is off
    int control_points;    ///< the maps' control points now
    const V2vReceiver* v2v_in = nullptr;  ///< null when pfsd does not listen (v2v.subscribe)
    const RadioWatch* radio = nullptr;    ///< v2v.radio: separate; null otherwise
    const pfs::GroundPlaneEstimator* ground_plane = nullptr;  ///< the stereo camera's road plane
    /// The shared-frame fit; null when shared_frame is not configured.
    const pfs::SharedFrameEstimator* shared_frame = nullptr;
    /// Other vehicles' maps placed (null when pfsd does not receive them in its process).
    const V2vPlacer* placer = nullptr;
  };
  std::string summary(std::int64_t now_ns, const Snapshot& s);
  /// Builds the Status sample (the rates are since the previous call).
  const pfs_msgs::msg::Status& build(std::int64_t now_ns, const Snapshot& s);

 private:
  /// A required input is stale, or an input arrives below its expected rate.
  bool degraded(std::int64_t now, const Snapshot& s) const;
  /// Logs an input going below its expected rate, and back.
  void log_rate_changes();

  std::uint32_t vehicle_id_;
  std::string world_frame_id_;
  int configured_points_;
  double status_period_s_;
  PercentileWindow pipeline_ms_;
  PercentileWindow latency_ms_;
  PercentileWindow dds_in_ms_, queue_wait_ms_, processing_ms_, write_ms_;
  RateMeter map_rate_, radar_rate_, stereo_rate_, ego_rate_, laser_rate_, v2v_in_rate_,
      global_pose_rate_, placed_rate_;
  ArrivalRateCheck radar_arrival_, stereo_arrival_, ego_arrival_;
  bool radar_was_low_ = false, stereo_was_low_ = false, ego_was_low_ = false;
  double last_map_rate_hz_ = 0.0;
  std::uint64_t v2v_bytes_at_last_ = 0;
  std::int64_t last_build_mono_ns_ = 0;
  pfs_msgs::msg::Status msg_;
};

}  // namespace pfsd
