// The sending half of V2V in the daemon: which maps become V2V samples (the rate rule, on map
// stamps), their encoding, and the rate control that trades control points for sample size
// (v2v.fit_to_sample, v2v_rate_control.hpp). Pipeline thread only.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "pfs/geo.hpp"
#include "pfs/pfs_map.hpp"
#include "pfs/pipeline/map_pipeline.hpp"
#include "pfs/v2v_codec.hpp"
#include "pfs_msgs/msg/PfsMapV2V.h"
#include "pfsd/config/daemon_config.hpp"
#include "pfsd/daemon/v2v_rate_control.hpp"
#include "pfsd/daemon/v2v_rate_rule.hpp"

namespace pfsd {

class V2vSender {
 public:
  explicit V2vSender(const DaemonConfig& config);

  /// The rate rule (v2v_rate_rule.hpp): a V2V link is thinner than the vehicle's network, so
  /// maps (at the radar rate) go out at v2v.max_rate_hz on average and never faster, by map stamp.
  bool due(pfs::StampNs stamp_ns) const { return rate_rule_.due(stamp_ns); }

  /// Encodes the map into `msg` with its map frame's pose in the shared frame (none: the sample
  /// says the sender has no shared frame). Throws std::logic_error when it cannot be encoded.
  const pfs_msgs::msg::PfsMapV2V& encode(const pfs::PfsMap& map_in_map_frame,
                                         const std::optional<pfs::SharedPlacement>& shared);
  /// After encode(): bookkeeping when the sample was written, then the rate control (it judges
  /// the encoding either way). Returns the new number of control points when it changed it.
  std::optional<int> sent(pfs::StampNs stamp_ns, bool written);
  /// A map was made (sent or not): the rate control's settling count.
  void map_done() { rate_control_.map_done(); }

  /// (Re)reads v2v.fit_to_sample and the control-point range (start and SIGHUP).
  void configure(const DaemonConfig& config);
  int control_points() const { return rate_control_.points(); }

  std::uint64_t published() const { return published_; }
  std::uint64_t above_target() const { return above_target_; }
  std::uint64_t bytes_total() const { return bytes_total_; }
  std::size_t last_bytes() const { return last_bytes_; }
  double last_error_m() const { return last_error_m_; }
  /// Samples sent with a shared-frame pose (the others say the sender has none).
  std::uint64_t with_shared_frame() const { return with_shared_frame_; }

 private:
  std::uint32_t vehicle_id_;
  std::optional<pfs::geo::EnuFrame> enu_;  ///< shared_frame's origin (none: not configured)
  V2vRateRule rate_rule_;
  double position_step_m_;
  V2vRateControl rate_control_;
  std::vector<std::uint8_t> bytes_;
  pfs_msgs::msg::PfsMapV2V msg_;
  pfs::V2vEncodeReport report_;
  std::uint64_t published_ = 0;
  std::uint64_t above_target_ = 0;
  std::uint64_t bytes_total_ = 0;
  std::size_t last_bytes_ = 0;
  double last_error_m_ = 0.0;
  bool last_shared_ = false;
  std::uint64_t with_shared_frame_ = 0;
};

}  // namespace pfsd
