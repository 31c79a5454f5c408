// Topic names and QoS profile names (docs/topics.md is the reference). Names follow ROS 2
// conventions: the rt/ prefix is what ROS 2 puts on the DDS topic of ROS topic /sensors/... .
#pragma once

namespace pfsd::topics {

inline constexpr const char* kRadarScan = "rt/sensors/radar/scan";
inline constexpr const char* kDisparity = "rt/sensors/stereo/disparity";
/// sensor_msgs/msg/LaserScan, as ROS 2 laser drivers publish it (ROS topic /sensors/laser/scan).
inline constexpr const char* kLaserScan = "rt/sensors/laser/scan";
inline constexpr const char* kEgoMotion = "rt/vehicle/ego_motion";
/// geometry_msgs/msg/PoseWithCovarianceStamped: the vehicle's pose in the shared ENU frame.
inline constexpr const char* kGlobalPose = "rt/vehicle/global_pose";
inline constexpr const char* kPfsMap = "rt/pfs/map";
inline constexpr const char* kPfsV2v = "rt/pfs/v2v";
inline constexpr const char* kStatus = "rt/pfs/status";
inline constexpr const char* kGrid = "rt/pfs/grid";
/// Maps received from other vehicles, placed in pfsd's map frame (keyed by vehicle), and the
/// cooperative map (ego + received; cooperative.enabled).
inline constexpr const char* kV2vReceived = "rt/pfs/v2v/received";
inline constexpr const char* kPfsMapCooperative = "rt/pfs/map/cooperative";
/// v2v.radio: separate. pfsd's V2V sample, to its radio process (in the vehicle), and the radio
/// process' own Status (what it sent and heard).
inline constexpr const char* kV2vOutbox = "rt/pfs/v2v/outbox";
inline constexpr const char* kRadioStatus = "rt/pfs/radio/status";
/// v2v.radio: separate. Other vehicles' samples the radio process accepted, to pfsd (which
/// places them).
inline constexpr const char* kV2vInbox = "rt/pfs/v2v/inbox";

}  // namespace pfsd::topics

namespace pfsd::profiles {

// Participant profiles in config/qos/pfsd_qos.xml.
inline constexpr const char* kParticipant = "pfsd.participant";          // UDP + shared memory
inline constexpr const char* kV2vParticipant = "pfsd.v2v_participant";   // UDP only, small MTU
// Writer / reader profiles, one pair per topic.
inline constexpr const char* kSensorRadarWriter = "pfsd.radar.writer";
inline constexpr const char* kSensorRadarReader = "pfsd.radar.reader";
inline constexpr const char* kSensorDisparityWriter = "pfsd.disparity.writer";
inline constexpr const char* kSensorDisparityReader = "pfsd.disparity.reader";
inline constexpr const char* kSensorLaserWriter = "pfsd.laser.writer";
inline constexpr const char* kSensorLaserReader = "pfsd.laser.reader";
inline constexpr const char* kEgoMotionWriter = "pfsd.ego_motion.writer";
inline constexpr const char* kEgoMotionReader = "pfsd.ego_motion.reader";
inline constexpr const char* kGlobalPoseWriter = "pfsd.global_pose.writer";
inline constexpr const char* kGlobalPoseReader = "pfsd.global_pose.reader";
inline constexpr const char* kMapWriter = "pfsd.map.writer";
inline constexpr const char* kMapReader = "pfsd.map.reader";
inline constexpr const char* kV2vWriter = "pfsd.v2v.writer";
inline constexpr const char* kV2vReader = "pfsd.v2v.reader";
inline constexpr const char* kStatusWriter = "pfsd.status.writer";
inline constexpr const char* kStatusReader = "pfsd.status.reader";
inline constexpr const char* kGridWriter = "pfsd.grid.writer";
inline constexpr const char* kGridReader = "pfsd.grid.reader";
inline constexpr const char* kV2vReceivedWriter = "pfsd.v2v_received.writer";
inline constexpr const char* kV2vReceivedReader = "pfsd.v2v_received.reader";
inline constexpr const char* kV2vOutboxWriter = "pfsd.v2v_outbox.writer";
inline constexpr const char* kV2vOutboxReader = "pfsd.v2v_outbox.reader";
inline constexpr const char* kV2vInboxWriter = "pfsd.v2v_inbox.writer";
inline constexpr const char* kV2vInboxReader = "pfsd.v2v_inbox.reader";

}  // namespace pfsd::profiles
