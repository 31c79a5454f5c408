// Another vehicle's map, placed in this vehicle's odometry frame through both vehicles'
// shared-frame poses:
//
//   T_odom_sender = T_shared_odom(ego)^-1 ∘ (the sender's map frame pose in our shared frame)
//
// The map's geometry stays in the sender's map frame (a rigid move of its frame is exact); only
// its map_pose_in_world changes, to the sender's map frame in OUR odometry frame, so a consumer
// overlays it as it overlays our own map. Every sample is checked first (age, sender's shared
// frame and its confidence, ours, distance), each refusal with its reason.
#pragma once

#include <cstdint>
#include <optional>

#include "pfs/geo.hpp"
#include "pfs/mapping/sample_validation.hpp"
#include "pfs/mapping/shared_frame.hpp"
#include "pfs/pfs_map.hpp"
#include "pfs/types.hpp"
#include "pfs/v2v_codec.hpp"

namespace pfs {

/// The sender's map frame in our shared (ENU) frame, as its sample says (decoded from WGS84 by
/// the codec; valid false: the sender has no shared frame). Sigmas are its confidence classes'
/// upper bounds (infinity: unknown).
struct SenderSharedPose {
  bool valid = false;
  Pose2 map_pose_in_shared;
  double sigma_position_m = 0.0;
  double sigma_yaw_rad = 0.0;
};

/// The sender's map frame in our ENU plane, as its sample's header says. Without an ENU plane of
/// our own (`enu` null) the pose is not converted (place_received_map then refuses the map as
/// kNoOwnSharedFrame, or kNoSharedFrame when the sender has none either).
SenderSharedPose sender_pose(const V2vHeader& header, const geo::EnuFrame* enu);

struct PlacementLimits {
  double max_age_s = 1.0;             ///< now - sample stamp above: kTooOld
  double max_future_s = 0.2;          ///< sample stamp - now above: kStampInFuture
  double max_distance_m = 500.0;      ///< sender's map frame from our vehicle above: kTooFar
  double max_sigma_position_m = 5.0;  ///< sender's position class above: kUncertain
  double max_sigma_yaw_rad = 0.1;     ///< sender's heading class above: kUncertain
};

/// A received map placed in our odometry frame (what the pipeline thread and cooperative
/// fusion use).
struct PlacedMap {
  std::uint32_t vehicle_id = 0;
  StampNs stamp_ns = 0;         ///< the sender's map stamp (shared clock)
  PfsMap map;                   ///< sender's geometry; map_pose_in_world in OUR odometry frame
  double sigma_position_m = 0.0;  ///< of the placement at the sender's map frame origin
  double sigma_yaw_rad = 0.0;
  double age_s = 0.0;           ///< at placement
  std::int64_t placed_ns = 0;   ///< our clock at placement
};

/// Checks and places one decoded map (`map` in the sender's map frame, as decoded). `ego` is our
/// shared-frame fit, `ego_pose_in_odom` our vehicle's pose now, `now_ns` our clock (wall clock:
/// the shared GNSS-disciplined clock the stamps are on). Returns kNone and fills `out` (its
/// buffers reused), or the reason: kStampInFuture, kTooOld, kNoSharedFrame (the sender has none),
/// kUncertain (the sender's classes above the limits), kNoOwnSharedFrame (we have no fresh fit),
/// kTooFar, kNonFiniteValue.
SampleError place_received_map(const PfsMap& map, std::uint32_t vehicle_id,
                               const SenderSharedPose& sender, const SharedFrameEstimator& ego,
                               const Pose2& ego_pose_in_odom, StampNs now_ns,
                               const PlacementLimits& limits, PlacedMap& out);

}  // namespace pfs
