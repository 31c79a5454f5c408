#include "pfsd/formats/mcap_input_writer.hpp"

#include <stdexcept>

#include "pfs_msgs/msg/EgoMotionPubSubTypes.h"
#include "pfs_msgs/msg/RadarScanPubSubTypes.h"
#include "pfsd/dds/cdr.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/topics.hpp"
#include "pfsd/formats/idl_texts.hpp"

namespace pfsd {

struct McapInputWriter::Msgs {
  pfs_msgs::msg::EgoMotion ego;
  pfs_msgs::msg::RadarScan radar;
};

namespace {
std::uint64_t log_time(pfs::StampNs t) {
  if (t < 0) throw std::invalid_argument("a negative log time cannot go into an MCAP file");
  return static_cast<std::uint64_t>(t);
}
}  // namespace

McapInputWriter::McapInputWriter(const std::string& path, McapInputWriterOptions options)
    : options_(std::move(options)), writer_(path, options_.mcap), msgs_(std::make_unique<Msgs>()) {}

McapInputWriter::~McapInputWriter() = default;

std::uint16_t McapInputWriter::channel_for(Topic& t, const char* topic, const char* type) {
  if (t.channel == 0) {
    const std::string schema = ros2idl_schema(type);
    const std::uint16_t id = writer_.add_schema(
        type, "ros2idl", {reinterpret_cast<const std::uint8_t*>(schema.data()), schema.size()});
    t.channel = writer_.add_channel(id, topic, "cdr");
  }
  return t.channel;
}

void McapInputWriter::write(Topic& t, pfs::StampNs log_time_ns, pfs::StampNs stamp_ns) {
  writer_.write(t.channel, t.sequence++, log_time(log_time_ns), log_time(stamp_ns), buffer_.data(),
                buffer_.size());
  ++messages_;
}

void McapInputWriter::ego_motion(pfs::StampNs log_time_ns, const pfs::EgoMotion& sample) {
  channel_for(ego_, topics::kEgoMotion, "pfs_msgs/msg/EgoMotion");
  to_msg(sample, options_.ego_frame, msgs_->ego);
  dds::serialize<pfs_msgs::msg::EgoMotionPubSubType>(msgs_->ego, buffer_);
  write(ego_, log_time_ns, sample.stamp_ns);
}

void McapInputWriter::radar(pfs::StampNs log_time_ns, const pfs::RadarScan& scan) {
  channel_for(radar_, topics::kRadarScan, "pfs_msgs/msg/RadarScan");
  to_msg(scan, options_.radar_frame, msgs_->radar);
  dds::serialize<pfs_msgs::msg::RadarScanPubSubType>(msgs_->radar, buffer_);
  write(radar_, log_time_ns, scan.stamp_ns);
}

void McapInputWriter::laser(pfs::StampNs, const pfs::LaserScan&) {
  // sensor_msgs/LaserScan (its IDL and to_msg) comes with the laser branch.
  throw std::logic_error(
      "laser scans cannot be written yet: this build has no sensor_msgs/LaserScan message");
}

void McapInputWriter::close() { writer_.close(); }

}  // namespace pfsd
