#include "pfs/v2v_placement.hpp"

#include <cmath>

#include "pfs/mapping/ego_motion.hpp"

namespace pfs {

SenderSharedPose sender_pose(const V2vHeader& header, const geo::EnuFrame* enu) {
  SenderSharedPose s;
  s.valid = header.shared.valid;
  s.sigma_position_m = header.shared.sigma_position_m;
  s.sigma_yaw_rad = header.shared.sigma_heading_rad;
  if (s.valid && enu != nullptr) s.map_pose_in_shared = pose_in_enu(*enu, header.shared);
  return s;
}

SampleError place_received_map(const PfsMap& map, std::uint32_t vehicle_id,
                               const SenderSharedPose& sender, const SharedFrameEstimator& ego,
                               const Pose2& ego_pose_in_odom, StampNs now_ns,
                               const PlacementLimits& limits, PlacedMap& out) {
  const double age_s = seconds_between(map.stamp_ns, now_ns);
  if (-age_s > limits.max_future_s) return SampleError::kStampInFuture;
  if (age_s > limits.max_age_s) return SampleError::kTooOld;
  if (!sender.valid) return SampleError::kNoSharedFrame;
  if (!is_finite(sender.map_pose_in_shared) || !is_finite(ego_pose_in_odom))
    return SampleError::kNonFiniteValue;
  // NaN fails both comparisons: refused as uncertain too.
  if (!(sender.sigma_position_m <= limits.max_sigma_position_m) ||
      !(sender.sigma_yaw_rad <= limits.max_sigma_yaw_rad)) {
    return SampleError::kUncertain;
  }
  const std::optional<SharedFrameEstimate>& fit = ego.estimate();
  if (!fit || ego.state(now_ns) != SharedFrameState::kOk) return SampleError::kNoOwnSharedFrame;
  const Pose2 in_odom = fit->shared_from_odom.inverse().compose(sender.map_pose_in_shared);
  if ((in_odom.position() - ego_pose_in_odom.position()).norm() > limits.max_distance_m)
    return SampleError::kTooFar;

  out.vehicle_id = vehicle_id;
  out.stamp_ns = map.stamp_ns;
  out.map.stamp_ns = map.stamp_ns;
  out.map.degree = map.degree;
  out.map.control_points.assign(map.control_points.begin(), map.control_points.end());
  out.map.attributes.assign(map.attributes.begin(), map.attributes.end());
  out.map.primitives.assign(map.primitives.begin(), map.primitives.end());
  out.map.map_pose_in_world = in_odom;
  // Both vehicles' uncertainties: the sender's classes and our fit's at the sender's position
  // (our yaw uncertainty acts over the lever from our fit's centroid).
  const double ours_m = ego.sigma_position_at(in_odom.position());
  out.sigma_position_m = std::hypot(sender.sigma_position_m, ours_m);
  out.sigma_yaw_rad = std::hypot(sender.sigma_yaw_rad, fit->sigma_yaw_rad);
  out.age_s = age_s;
  out.placed_ns = now_ns;
  return SampleError::kNone;
}

}  // namespace pfs
