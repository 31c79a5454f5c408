#include "pfsd/formats/mcap_input_writer.hpp"

#include <stdexcept>

#include "pfs_msgs/msg/EgoMotionPubSubTypes.h"
#include "pfs_msgs/msg/RadarScanPubSubTypes.h"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/topics.hpp"
#include "sensor_msgs/msg/LaserScanPubSubTypes.h"

namespace pfsd {

struct McapInputWriter::Msgs {
  pfs_msgs::msg::EgoMotion ego;
  pfs_msgs::msg::RadarScan radar;
  sensor_msgs::msg::LaserScan laser;
};

namespace {
std::uint64_t time_of(pfs::StampNs t) {
  if (t < 0) throw std::invalid_argument("a negative time cannot go into an MCAP file");
  return static_cast<std::uint64_t>(t);
}
}  // namespace

McapInputWriter::McapInputWriter(const std::string& path, McapInputWriterOptions options)
    : options_(std::move(options)), writer_(path, options_.mcap), msgs_(std::make_unique<Msgs>()) {}

McapInputWriter::~McapInputWriter() = default;

void McapInputWriter::ego_motion(pfs::StampNs log_time_ns, const pfs::EgoMotion& sample) {
  to_msg(sample, options_.ego_frame, msgs_->ego);
  writer_.write_msg<pfs_msgs::msg::EgoMotionPubSubType>(
      topics::kEgoMotion, msgs_->ego, time_of(log_time_ns), time_of(sample.stamp_ns));
}

void McapInputWriter::radar(pfs::StampNs log_time_ns, const pfs::RadarScan& scan) {
  to_msg(scan, options_.radar_frame, msgs_->radar);
  writer_.write_msg<pfs_msgs::msg::RadarScanPubSubType>(
      topics::kRadarScan, msgs_->radar, time_of(log_time_ns), time_of(scan.stamp_ns));
}

void McapInputWriter::laser(pfs::StampNs log_time_ns, const pfs::LaserScan& scan) {
  to_msg(scan, options_.laser_frame, msgs_->laser);
  writer_.write_msg<sensor_msgs::msg::LaserScanPubSubType>(
      topics::kLaserScan, msgs_->laser, time_of(log_time_ns), time_of(scan.stamp_ns));
}

void McapInputWriter::close() { writer_.close(); }

}  // namespace pfsd
