// The pipeline thread's side of other vehicles' samples: each decoded sample (V2vReceiver hands
// them over) is checked against v2v.receive's limits and our shared frame, placed in our
// odometry frame (pfs::place_received_map), kept as its vehicle's latest map (ReceivedMaps,
// bounded) and converted for rt/pfs/v2v/received. Every outcome is counted in the
// "rt/pfs/v2v/received" input of Status: received (handed over), accepted (placed), rejected by
// reason (queue_evicted, stamp_in_future, too_old, no_shared_frame, uncertain,
// no_own_shared_frame, too_far, non_finite_value). Thread-compatible: the pipeline thread owns
// it; health() is atomics (the V2V thread counts hand-overs into it).
#pragma once

#include <cstdint>
#include <optional>

#include "pfs/geo.hpp"
#include "pfs/mapping/shared_frame.hpp"
#include "pfs/v2v_codec.hpp"
#include "pfs/v2v_placement.hpp"
#include "pfs_msgs/msg/ReceivedPfsMap.h"
#include "pfsd/config/daemon_config.hpp"
#include "pfsd/daemon/health.hpp"
#include "pfsd/daemon/inputs.hpp"
#include "pfsd/daemon/received_maps.hpp"

namespace pfsd {

/// Senders' poses in our ENU frame: pfs::sender_pose (pfs/v2v_placement.hpp).
using pfs::sender_pose;

/// v2v.receive's limits as core takes them.
pfs::PlacementLimits placement_limits(const V2vReceiveOptions& o);

class V2vPlacer {
 public:
  explicit V2vPlacer(const DaemonConfig& config);

  /// One decoded sample; `sender` is its shared pose in our ENU frame (sender_pose()). Returns
  /// the placed map (valid until the next call), or null when refused (counted, logged at a
  /// limited rate).
  const pfs::PlacedMap* place(const pfs::PfsMap& map, std::uint32_t vehicle_id,
                              const pfs::SenderSharedPose& sender,
                              const pfs::SharedFrameEstimator& ego,
                              const pfs::Pose2& ego_pose_in_odom, std::int64_t now_ns);
  /// The placed map as rt/pfs/v2v/received carries it (the message is reused).
  const pfs_msgs::msg::ReceivedPfsMap& to_message(const pfs::PlacedMap& placed);

  InputHealth& health() { return health_; }
  const InputHealth& health() const { return health_; }
  ReceivedMaps& maps() { return maps_; }
  const ReceivedMaps& maps() const { return maps_; }
  std::uint64_t placed() const { return placed_; }
  /// The vehicle whose map the last place() pushed out of the full table, once (its DDS
  /// instance on rt/pfs/v2v/received is to be unregistered).
  std::optional<std::uint32_t> take_evicted() {
    auto e = evicted_;
    evicted_.reset();
    return e;
  }

 private:
  pfs::PlacementLimits limits_;
  pfs::PfsMapParameters params_;
  std::string world_frame_id_;
  InputHealth health_;
  RateLimitedLog log_;
  ReceivedMaps maps_;
  std::uint64_t placed_ = 0;
  std::optional<std::uint32_t> evicted_;
  pfs_msgs::msg::ReceivedPfsMap msg_;
};

}  // namespace pfsd
