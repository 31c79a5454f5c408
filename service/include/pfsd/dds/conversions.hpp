// Conversions between the generated IDL types (pfs_msgs, nav_msgs, ...) and core types, with the
// checks the generated code does not do. Writers convert into a message the caller owns, so
// buffers are reused from sample to sample.
//
// Every from_msg() checks the incoming sample (sequence bounds, finite numbers, valid stamps and
// quaternions, consistent sizes) and returns a Rejection naming the reason; nothing unchecked
// reaches core. Physical plausibility (field of view, ranges) is core's check.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "builtin_interfaces/msg/Time.h"
#include "geometry_msgs/msg/Pose.h"
#include "nav_msgs/msg/OccupancyGrid.h"
#include "pfs/pfs_map.hpp"
#include "pfs/sensor_data.hpp"
#include "pfs/v2v_codec.hpp"
#include "pfs_msgs/msg/DisparityImage.h"
#include "pfs_msgs/msg/EgoMotion.h"
#include "geometry_msgs/msg/PoseWithCovarianceStamped.h"
#include "pfs_msgs/msg/PfsMap.h"
#include "pfs_msgs/msg/PfsMapV2V.h"
#include "pfs_msgs/msg/RadarScan.h"
#include "pfs_msgs/msg/ReceivedPfsMap.h"
#include "pfs/v2v_placement.hpp"
#include "pfs_msgs/msg/Status.h"
#include "pfsd/dds/msg_bounds.hpp"
#include "sensor_msgs/msg/LaserScan.h"

namespace pfsd {

/// Why a sample was rejected. The names (reason_name) are the keys of Status' reject counts.
enum class RejectReason : std::uint8_t {
  kBoundExceeded = 0,  ///< a sequence or string longer than its bound
  kNonFinite,          ///< NaN or infinite number
  kBadStamp,           ///< negative or malformed stamp (nanosec >= 1e9)
  kBadPose,            ///< non-unit or non-finite quaternion / pose
  kSizeMismatch,       ///< e.g. disparity buffer != width x height
  kOutOfRange,         ///< a value outside its physical domain (negative range, zero baseline)
  kDecodeFailed,       ///< V2V payload that does not decode
  kMalformed,          ///< bytes that are not a sample of the type (truncated CDR, bad header)
  kOwnVehicleId,       ///< a V2V sample under our own vehicle id from another writer
  kCount
};
std::string_view reason_name(RejectReason r);

struct Rejection {
  RejectReason reason;
  std::string detail;  ///< one line, for the (rate-limited) log
};
using CheckResult = std::optional<Rejection>;  ///< nullopt = accepted

// --- time and poses -------------------------------------------------------------------------
builtin_interfaces::msg::Time to_msg_time(pfs::StampNs stamp_ns);
/// Rejects negative times and nanosec >= 1e9.
CheckResult from_msg_time(const builtin_interfaces::msg::Time& t, pfs::StampNs& stamp_ns);
void to_msg_pose(const pfs::MountingPose& p, geometry_msgs::msg::Pose& out);
/// Rejects non-finite values and quaternions whose norm is not within 1e-3 of one.
CheckResult from_msg_pose(const geometry_msgs::msg::Pose& p, pfs::MountingPose& out);

// --- inputs ---------------------------------------------------------------------------------
void to_msg(const pfs::RadarScan& in, std::string_view frame_id, pfs_msgs::msg::RadarScan& out);
CheckResult from_msg(const pfs_msgs::msg::RadarScan& in, pfs::RadarScan& out);

void to_msg(const pfs::DisparityImage& in, std::string_view frame_id,
            pfs_msgs::msg::DisparityImage& out);
CheckResult from_msg(const pfs_msgs::msg::DisparityImage& in, pfs::DisparityImage& out);

void to_msg(const pfs::EgoMotion& in, std::string_view frame_id, pfs_msgs::msg::EgoMotion& out);
CheckResult from_msg(const pfs_msgs::msg::EgoMotion& in, pfs::EgoMotion& out);

/// The global pose: position x, y and the yaw of the orientation (z and the tilt are not used),
/// the covariance's (x, y, yaw) entries (rows/columns 0, 1, 5; the rest is written 0, z and the
/// tilts with -1 on the diagonal: "not estimated"). from_msg rejects non-finite values, a
/// quaternion whose norm is not within 1e-3 of one, a negative variance and a (x, y) block that
/// is not positive semi-definite; how large a variance pfsd accepts is the daemon's check.
void to_msg(const pfs::GlobalPose& in, std::string_view frame_id,
            geometry_msgs::msg::PoseWithCovarianceStamped& out);
CheckResult from_msg(const geometry_msgs::msg::PoseWithCovarianceStamped& in,
                     pfs::GlobalPose& out);

/// A laser scan as ROS 2 publishes it. frame_id names the sensor (pfsd reads one laser, whose
/// mounting is configured: in.mounting is not written). angle_max is set to angle_min + (n - 1)
/// angle_increment, intensities are left empty. Throws std::invalid_argument above
/// bounds::kLaserBeams beams.
void to_msg(const pfs::LaserScan& in, std::string_view frame_id, sensor_msgs::msg::LaserScan& out);
/// Rejects more than `max_beams` ranges or intensities (kBoundExceeded: the sequences are
/// unbounded on the wire; the daemon passes limits.max_laser_beams), a frame_id above its limit,
/// a bad stamp, and non-finite scan parameters (angles, times, range limits). Readings are
/// copied as they are (NaN and +-inf are REP 117's no-return codes; the laser model sorts them
/// out); angle_max and intensities are not used (nor checked against the beam count: drivers
/// disagree on whether angle_max is the last beam's angle). `out.mounting` is not touched:
/// the message has none, the caller sets the configured one. Reuses out.ranges_m's capacity.
CheckResult from_msg(const sensor_msgs::msg::LaserScan& in, pfs::LaserScan& out,
                     std::size_t max_beams = bounds::kLaserBeams);

// --- outputs --------------------------------------------------------------------------------
/// Throws std::invalid_argument when the map exceeds the IDL bounds (a writer-side check).
void to_msg(const pfs::PfsMap& in, const pfs::PfsMapParameters& params, bool inputs_stale,
            std::string_view world_frame_id, pfs_msgs::msg::PfsMap& out);
CheckResult from_msg(const pfs_msgs::msg::PfsMap& in, pfs::PfsMap& out,
                     pfs::PfsMapParameters* params = nullptr);

/// Another vehicle's placed map (rt/pfs/v2v/received): map_pose_in_world in our odometry frame
/// (header.frame_id = world_frame_id), header.stamp = the sender's map stamp. Throws
/// std::invalid_argument when the map exceeds the IDL bounds. from_msg checks the map as
/// from_msg(PfsMap) does and the numbers for finiteness (placed_ns is not carried: 0).
void to_msg(const pfs::PlacedMap& in, const pfs::PfsMapParameters& params,
            std::string_view world_frame_id, pfs_msgs::msg::ReceivedPfsMap& out);
CheckResult from_msg(const pfs_msgs::msg::ReceivedPfsMap& in, pfs::PlacedMap& out);

/// The V2V envelope around a codec payload (the codec itself lives in core): only the DDS key.
/// The payload is self-contained (vehicle id, stamp and reference pose are inside it), so the
/// serialised sample stays within 200 bytes (docs/topics.md).
struct V2vEnvelope {
  std::uint32_t vehicle_id = 0;
  std::vector<std::uint8_t> payload;
};
/// Throws std::invalid_argument when the payload exceeds its bound.
void to_msg(const V2vEnvelope& in, pfs_msgs::msg::PfsMapV2V& out);
/// Same from a payload span (no intermediate copy).
void to_msg(std::uint32_t vehicle_id, std::span<const std::uint8_t> payload,
            pfs_msgs::msg::PfsMapV2V& out);
/// Structural check only (payload bound); decode_msg also decodes.
CheckResult from_msg(const pfs_msgs::msg::PfsMapV2V& in, V2vEnvelope& out);
/// Checks and decodes a received sample: payload bound, then pfs::decode_v2v (a failure is
/// kDecodeFailed naming the codec's reason), then the key must equal the payload's vehicle id
/// (kOutOfRange otherwise: a forged or mis-keyed sample). Decodes straight from the message's
/// buffer; `map` and `header` are what decode_v2v gives (map cleared on any rejection).
CheckResult decode_msg(const pfs_msgs::msg::PfsMapV2V& in, pfs::PfsMap& map,
                       pfs::V2vHeader& header);

/// A debug grid as nav_msgs/OccupancyGrid: occupancy 0..100, -1 unknown, row-major from the cell
/// at the origin, rows along +y.
struct OccupancyGridData {
  pfs::StampNs stamp_ns = 0;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  double resolution_m = 0.0;
  pfs::Pose2 origin;  ///< lower-left corner of cell (0, 0) in the frame
  std::vector<std::int8_t> data;
};
void to_msg(const OccupancyGridData& in, std::string_view frame_id,
            nav_msgs::msg::OccupancyGrid& out);
CheckResult from_msg(const nav_msgs::msg::OccupancyGrid& in, OccupancyGridData& out);

/// Assigns `value` to a bounded IDL string (string<N>, which the generated code truncates
/// silently). Returns false, and assigns nothing, when it does not fit.
template <std::size_t N>
bool assign_bounded(eprosima::fastrtps::fixed_string<N>& out, std::string_view value) {
  if (value.size() > N) return false;
  out = std::string(value);
  return true;
}

}  // namespace pfsd
