// Bounds of the IDL sequences and strings (idl/pfs_msgs/msg/*.idl), and the project's own limits
// for the unbounded ones of the ROS 2 types it reads (std_msgs, nav_msgs, sensor_msgs). The
// generated code does not check them (sequence<T, N> becomes an unchecked std::vector, string<N>
// truncates silently), so the project checks them itself on both sides.
// tests/service/msg_bounds_test.cpp reads the IDL files and fails when these constants drift.
#pragma once

#include <cstddef>

namespace pfsd::bounds {

inline constexpr std::size_t kRadarDetections = 1024;       // RadarScan.detections
inline constexpr std::size_t kDisparityPixels = 4194304;    // DisparityImage.data (2048 x 2048)
inline constexpr std::size_t kControlPoints = 256;          // PfsMap.control_points, .attributes
inline constexpr std::size_t kPrimitives = 32;              // PfsMap.primitives
inline constexpr std::size_t kV2vPayloadBytes = 188;        // PfsMapV2V.payload: 200 B sample
/// Not an IDL bound: the largest serialised PfsMapV2V (encapsulation 4, vehicle_id 4, sequence
/// length 4, payload), what the V2V writer sends at most; 56 bytes of RTPS around it make the
/// largest V2V datagram (docs/topics.md).
inline constexpr std::size_t kV2vSampleBytes = 4 + 4 + 4 + kV2vPayloadBytes;
inline constexpr std::size_t kStatusInputs = 8;             // Status.inputs
inline constexpr std::size_t kRejectReasons = 16;           // InputStatus.rejected
inline constexpr std::size_t kReasonChars = 31;             // RejectCount.reason
inline constexpr std::size_t kTopicChars = 63;              // InputStatus.topic
inline constexpr std::size_t kSummaryChars = 255;           // Status.summary
/// Not an IDL bound (std_msgs/Header.frame_id is unbounded for ROS 2 compatibility): the
/// project's own limit, so a hostile sample cannot make us copy megabytes of frame name.
inline constexpr std::size_t kFrameIdChars = 256;
/// Not an IDL bound (nav_msgs/OccupancyGrid.data is unbounded): the project's own limit.
inline constexpr std::size_t kGridCells = 4096 * 4096;
/// Not an IDL bound (sensor_msgs/LaserScan.ranges and .intensities are unbounded, as in ROS 2,
/// for wire compatibility): the most beams limits.max_laser_beams may allow. from_msg rejects
/// a scan above the configured limit.
inline constexpr std::size_t kLaserBeams = 16384;

}  // namespace pfsd::bounds
