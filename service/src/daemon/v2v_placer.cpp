#include "pfsd/daemon/v2v_placer.hpp"

#include <string>

#include "pfsd/daemon/tuning.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/msg_bounds.hpp"
#include "pfsd/dds/topics.hpp"

namespace pfsd {

pfs::PlacementLimits placement_limits(const V2vReceiveOptions& o) {
  pfs::PlacementLimits l;
  l.max_age_s = o.max_age_s;
  l.max_future_s = o.max_future_s;
  l.max_distance_m = o.max_distance_m;
  l.max_sigma_position_m = o.max_sigma_position_m;
  l.max_sigma_yaw_rad = o.max_sigma_yaw_rad;
  return l;
}

V2vPlacer::V2vPlacer(const DaemonConfig& config)
    : limits_(placement_limits(config.v2v.receive)),
      params_(map_parameters(config)),
      world_frame_id_(config.service.world_frame_id),
      health_(topics::kV2vReceived, tuning::kV2vTimeoutS, false),
      log_(tuning::kRejectLogPeriodNs),
      maps_(static_cast<std::size_t>(config.v2v.receive.max_vehicles), bounds::kControlPoints) {
  msg_.pfs_map().control_points().reserve(bounds::kControlPoints);
  msg_.pfs_map().attributes().reserve(bounds::kControlPoints);
  msg_.pfs_map().primitives().reserve(bounds::kPrimitives);
}

const pfs::PlacedMap* V2vPlacer::place(const pfs::PfsMap& map, std::uint32_t vehicle_id,
                                       const pfs::SenderSharedPose& sender,
                                       const pfs::SharedFrameEstimator& ego,
                                       const pfs::Pose2& ego_pose_in_odom, std::int64_t now_ns) {
  const pfs::SampleError e = pfs::place_received_map(map, vehicle_id, sender, ego,
                                                     ego_pose_in_odom, now_ns, limits_,
                                                     maps_.scratch());
  if (e != pfs::SampleError::kNone) {
    health_.rejected(RejectCatalogue::index(e));
    log_.warn(std::string(topics::kV2vReceived) + ": vehicle " + std::to_string(vehicle_id) +
              "'s map not placed (" + pfs::to_string(e) + ")");
    return nullptr;
  }
  health_.accepted(now_ns);
  ++placed_;
  const std::uint32_t id = maps_.scratch().vehicle_id;
  evicted_ = maps_.commit();
  for (const pfs::PlacedMap& m : maps_.current())
    if (m.vehicle_id == id) return &m;
  return nullptr;  // unreachable: commit() stored it
}

const pfs_msgs::msg::ReceivedPfsMap& V2vPlacer::to_message(const pfs::PlacedMap& placed) {
  to_msg(placed, params_, world_frame_id_, msg_);
  return msg_;
}

}  // namespace pfsd
