// What pfsd does with a sample heard on rt/pfs/v2v (pfsd/daemon/v2v_receiver.hpp), sample by
// sample with known answers: each kind of hostile sample of issue #18 lands under its own reason,
// and RawType still hands out, under one instance of their own, the samples whose key the real
// type cannot read (Fast DDS drops a sample whose key it cannot compute before any callback:
// Cyclone DDS sends no key hash, so the reader computes keys itself).
#include "pfsd/daemon/v2v_receiver.hpp"

#include <gtest/gtest.h>

#include <random>

#include "../unit/v2v_test_maps.hpp"
#include "pfs_msgs/msg/PfsMapV2VPubSubTypes.h"
#include "pfsd/dds/cdr.hpp"
#include "pfsd/dds/raw_type.hpp"

namespace pfsd {
namespace {

std::vector<std::uint8_t> sample(std::uint32_t key, std::uint32_t payload_id,
                                 std::size_t payload_bytes = 0) {
  pfs_msgs::msg::PfsMapV2V msg;
  msg.vehicle_id(key);
  if (payload_bytes > 0) {
    msg.payload().assign(payload_bytes, 0x5A);
  } else {
    std::mt19937_64 rng(3);
    const pfs::PfsMap map =
        pfs::v2v_test::road_map(rng, pfs::v2v_test::Spacing::kCurvature, 0.02);
    pfs::V2vEncodeOptions eo;
    eo.max_bytes = bounds::kV2vPayloadBytes;
    pfs::encode_v2v(map, payload_id, eo, msg.payload());
  }
  std::vector<std::uint8_t> bytes;
  dds::serialize_reusing(msg, bytes);
  return bytes;
}

std::uint64_t count(const InputHealth& h, RejectReason r) {
  return h.rejected_count(RejectCatalogue::index(r));
}

TEST(V2vReceiver, EveryKindOfSampleLandsUnderItsReason) {
  V2vReceiver rx(5, 1.0);
  using O = V2vReceiver::Outcome;
  EXPECT_EQ(rx.admit(sample(100, 100), false, 1), O::kAccepted);
  EXPECT_EQ(rx.last_header().vehicle_id, 100u);
  EXPECT_EQ(rx.admit(sample(5, 5), true, 2), O::kOwnEcho);  // our writer: not counted
  EXPECT_EQ(rx.admit(sample(5, 5), false, 3), O::kRejected);
  EXPECT_EQ(count(rx.health(), RejectReason::kOwnVehicleId), 1u);
  EXPECT_EQ(rx.admit(sample(101, 0, 300), false, 4), O::kRejected);
  EXPECT_EQ(count(rx.health(), RejectReason::kBoundExceeded), 1u);
  std::vector<std::uint8_t> truncated = sample(102, 0, 150);
  truncated.resize(12 + 20);
  EXPECT_EQ(rx.admit(truncated, false, 5), O::kRejected);
  const std::vector<std::uint8_t> bad_encapsulation = {0x00, 0x07, 0x00, 0x00, 1, 0, 0, 0};
  EXPECT_EQ(rx.admit(bad_encapsulation, false, 6), O::kRejected);
  EXPECT_EQ(rx.admit(std::vector<std::uint8_t>{0x00}, false, 7), O::kRejected);
  EXPECT_EQ(count(rx.health(), RejectReason::kMalformed), 3u);
  EXPECT_EQ(rx.admit(sample(103, 0, 40), false, 8), O::kRejected);  // not the V2V format
  EXPECT_EQ(count(rx.health(), RejectReason::kDecodeFailed), 1u);
  EXPECT_EQ(rx.admit(sample(104, 105), false, 9), O::kRejected);  // key is not the payload's id
  EXPECT_EQ(count(rx.health(), RejectReason::kOutOfRange), 1u);

  EXPECT_EQ(rx.health().received_count(), 8u);  // all but our own writer's
  EXPECT_EQ(rx.health().accepted_count(), 1u);
  EXPECT_EQ(rx.health().rejected_total(), 7u);
  EXPECT_EQ(rx.own_echoes(), 1u);
  EXPECT_EQ(rx.describe(),
            "received 8, accepted 1, rejected 7 (bound_exceeded 1, out_of_range 1, "
            "decode_failed 1, malformed 3, own_vehicle_id 1)");
}

TEST(RawType, KeysOfUnreadableSamplesShareOneInstanceInsteadOfFailing) {
  dds::RawType raw(std::make_unique<pfs_msgs::msg::PfsMapV2VPubSubType>(), 4096);
  EXPECT_EQ(raw.m_typeSize, 4096u);
  pfs_msgs::msg::PfsMapV2VPubSubType real;
  dds::RawSample s;
  s.bytes = sample(100, 100);
  eprosima::fastrtps::rtps::InstanceHandle_t from_raw, from_real;
  ASSERT_TRUE(raw.getKey(&s, &from_raw));
  pfs_msgs::msg::PfsMapV2V msg;
  ASSERT_TRUE(read_v2v_sample(s.bytes, msg));
  ASSERT_TRUE(real.getKey(&msg, &from_real));
  EXPECT_EQ(from_raw, from_real);

  s.bytes.resize(10);  // truncated inside the payload's length
  ASSERT_TRUE(raw.getKey(&s, &from_raw));
  EXPECT_EQ(from_raw, dds::RawType::unreadable_key());
  s.bytes = {0x00, 0x07, 0x00, 0x00, 1, 0, 0, 0};  // an encapsulation fastcdr throws on
  ASSERT_TRUE(raw.getKey(&s, &from_raw));
  EXPECT_EQ(from_raw, dds::RawType::unreadable_key());
}

}  // namespace
}  // namespace pfsd
