#include "pfsd/dds/topic_table.hpp"

#include "geometry_msgs/msg/PoseWithCovarianceStampedPubSubTypes.h"
#include "nav_msgs/msg/OccupancyGridPubSubTypes.h"
#include "pfs_msgs/msg/DisparityImagePubSubTypes.h"
#include "pfs_msgs/msg/EgoMotionPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapV2VPubSubTypes.h"
#include "pfs_msgs/msg/RadarScanPubSubTypes.h"
#include "pfs_msgs/msg/ReceivedPfsMapPubSubTypes.h"
#include "pfs_msgs/msg/StatusPubSubTypes.h"
#include "pfsd/dds/topics.hpp"
#include "sensor_msgs/msg/LaserScanPubSubTypes.h"

namespace pfsd::topics {
namespace {

template <class T>
std::unique_ptr<eprosima::fastdds::dds::TopicDataType> make() {
  return std::make_unique<T>();
}

const TopicInfo kTopics[] = {
    {kRadarScan, "pfs_msgs/msg/RadarScan", profiles::kSensorRadarReader,
     profiles::kSensorRadarWriter, Direction::kInput, Domain::kVehicle,
     make<pfs_msgs::msg::RadarScanPubSubType>},
    {kDisparity, "pfs_msgs/msg/DisparityImage", profiles::kSensorDisparityReader,
     profiles::kSensorDisparityWriter, Direction::kInput, Domain::kVehicle,
     make<pfs_msgs::msg::DisparityImagePubSubType>},
    {kEgoMotion, "pfs_msgs/msg/EgoMotion", profiles::kEgoMotionReader, profiles::kEgoMotionWriter,
     Direction::kInput, Domain::kVehicle, make<pfs_msgs::msg::EgoMotionPubSubType>},
    {kGlobalPose, "geometry_msgs/msg/PoseWithCovarianceStamped", profiles::kGlobalPoseReader,
     profiles::kGlobalPoseWriter, Direction::kInput, Domain::kVehicle,
     make<geometry_msgs::msg::PoseWithCovarianceStampedPubSubType>},
    {kLaserScan, "sensor_msgs/msg/LaserScan", profiles::kSensorLaserReader,
     profiles::kSensorLaserWriter, Direction::kInput, Domain::kVehicle,
     make<sensor_msgs::msg::LaserScanPubSubType>},
    {kPfsMap, "pfs_msgs/msg/PfsMap", profiles::kMapReader, profiles::kMapWriter,
     Direction::kOutput, Domain::kVehicle, make<pfs_msgs::msg::PfsMapPubSubType>},
    {kPfsMapCooperative, "pfs_msgs/msg/PfsMap", profiles::kMapReader, profiles::kMapWriter,
     Direction::kOutput, Domain::kVehicle, make<pfs_msgs::msg::PfsMapPubSubType>},
    {kStatus, "pfs_msgs/msg/Status", profiles::kStatusReader, profiles::kStatusWriter,
     Direction::kOutput, Domain::kVehicle, make<pfs_msgs::msg::StatusPubSubType>},
    {kGrid, "nav_msgs/msg/OccupancyGrid", profiles::kGridReader, profiles::kGridWriter,
     Direction::kOutput, Domain::kVehicle, make<nav_msgs::msg::OccupancyGridPubSubType>},
    {kPfsV2v, "pfs_msgs/msg/PfsMapV2V", profiles::kV2vReader, profiles::kV2vWriter,
     Direction::kOutput, Domain::kV2v, make<pfs_msgs::msg::PfsMapV2VPubSubType>},
    {kV2vReceived, "pfs_msgs/msg/ReceivedPfsMap", profiles::kV2vReceivedReader,
     profiles::kV2vReceivedWriter, Direction::kOutput, Domain::kVehicle,
     make<pfs_msgs::msg::ReceivedPfsMapPubSubType>},
    {kV2vOutbox, "pfs_msgs/msg/PfsMapV2V", profiles::kV2vOutboxReader,
     profiles::kV2vOutboxWriter, Direction::kOutput, Domain::kVehicle,
     make<pfs_msgs::msg::PfsMapV2VPubSubType>},
    {kV2vInbox, "pfs_msgs/msg/PfsMapV2V", profiles::kV2vInboxReader, profiles::kV2vInboxWriter,
     Direction::kOutput, Domain::kVehicle, make<pfs_msgs::msg::PfsMapV2VPubSubType>},
    {kRadioStatus, "pfs_msgs/msg/Status", profiles::kStatusReader, profiles::kStatusWriter,
     Direction::kOutput, Domain::kVehicle, make<pfs_msgs::msg::StatusPubSubType>},
};

}  // namespace

std::span<const TopicInfo> all() { return kTopics; }

const TopicInfo* find(const std::string& topic) {
  for (const TopicInfo& t : kTopics)
    if (topic == t.topic) return &t;
  return nullptr;
}

}  // namespace pfsd::topics
