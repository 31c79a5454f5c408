// pfsd/dds/cdr.hpp: a sample to its serialized payload and back, and payloads that are not
// samples (truncated, empty, bogus sequence lengths) refused instead of trusted.
#include "pfsd/dds/cdr.hpp"

#include <gtest/gtest.h>

#include "pfs_msgs/msg/EgoMotionPubSubTypes.h"
#include "pfs_msgs/msg/RadarScanPubSubTypes.h"

namespace pfsd::dds {
namespace {

pfs_msgs::msg::RadarScan a_scan() {
  pfs_msgs::msg::RadarScan m;
  m.header().frame_id("front");
  m.header().stamp().sec(12);
  m.header().stamp().nanosec(345);
  m.range_max_m(80.0f);
  for (int i = 0; i < 5; ++i) {
    pfs_msgs::msg::RadarDetection d;
    d.range_m(10.0f + static_cast<float>(i));
    d.azimuth_rad(0.1f * static_cast<float>(i));
    m.detections().push_back(d);
  }
  return m;
}

TEST(Cdr, RoundTripKeepsEveryField) {
  const pfs_msgs::msg::RadarScan in = a_scan();
  std::vector<std::uint8_t> bytes;
  serialize<pfs_msgs::msg::RadarScanPubSubType>(in, bytes);
  ASSERT_GE(bytes.size(), 4u);
  EXPECT_EQ(bytes[0], 0x00);  // encapsulation: CDR little endian
  EXPECT_EQ(bytes[1], 0x01);
  pfs_msgs::msg::RadarScan out;
  ASSERT_TRUE(deserialize<pfs_msgs::msg::RadarScanPubSubType>(bytes, out));
  EXPECT_EQ(out, in);
  // And the bytes of the copy are the bytes of the original.
  std::vector<std::uint8_t> again;
  serialize<pfs_msgs::msg::RadarScanPubSubType>(out, again);
  EXPECT_EQ(again, bytes);
}

TEST(Cdr, TruncatedPayloadsAreRefused) {
  std::vector<std::uint8_t> bytes;
  serialize<pfs_msgs::msg::RadarScanPubSubType>(a_scan(), bytes);
  pfs_msgs::msg::RadarScan out;
  for (std::size_t n = 0; n + 1 < bytes.size(); n += 3) {
    EXPECT_FALSE(deserialize<pfs_msgs::msg::RadarScanPubSubType>(
        std::span<const std::uint8_t>(bytes.data(), n), out))
        << n << " of " << bytes.size() << " bytes";
  }
}

TEST(Cdr, ASequenceLengthBeyondThePayloadIsRefused) {
  std::vector<std::uint8_t> bytes;
  pfs_msgs::msg::RadarScan empty = a_scan();
  empty.detections().clear();
  serialize<pfs_msgs::msg::RadarScanPubSubType>(empty, bytes);
  // The detections' length is the last 4 bytes of a scan without detections.
  ASSERT_GE(bytes.size(), 8u);
  bytes[bytes.size() - 1] = 0x7f;
  pfs_msgs::msg::RadarScan out;
  EXPECT_FALSE(deserialize<pfs_msgs::msg::RadarScanPubSubType>(bytes, out));
}

TEST(Cdr, EgoMotionRoundTrip) {
  pfs_msgs::msg::EgoMotion in;
  in.speed_mps(13.5);
  in.yaw_rate_radps(-0.25);
  in.header().stamp().sec(7);
  std::vector<std::uint8_t> bytes;
  serialize<pfs_msgs::msg::EgoMotionPubSubType>(in, bytes);
  pfs_msgs::msg::EgoMotion out;
  ASSERT_TRUE(deserialize<pfs_msgs::msg::EgoMotionPubSubType>(bytes, out));
  EXPECT_EQ(out, in);
}

}  // namespace
}  // namespace pfsd::dds
