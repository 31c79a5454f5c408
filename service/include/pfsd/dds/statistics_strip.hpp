// Debian's Fast DDS 2.9.1 is built with FASTDDS_STATISTICS, and then appends a 60-byte
// statistics submessage (id 0x80: destination locator, send time, message and byte counters) to
// every RTPS message it sends, whether statistics are enabled at run time or not
// (RTPSMessageGroup::send, add_stats_submsg); 2.9 has no switch for it. Only a Fast DDS reader
// with its statistics module on reads it (network latency); nothing in a V2V receiver does, and
// on the V2V link it was 60 of every sample datagram's at most 316 bytes. StripStatisticsTransport
// sits between Fast DDS and its UDPv4 transport (a ChainingTransport) and sends each message
// without it; what it receives goes up unchanged.
#pragma once

#include <fastdds/rtps/transport/ChainingTransport.h>
#include <fastdds/rtps/transport/ChainingTransportDescriptor.h>

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace pfsd::dds {

/// The statistics submessage as Fast DDS 2.9 writes it: id, and its 4-byte header plus 56 bytes
/// of body (sizeof StatisticsSubmessageData), always last in the message.
inline constexpr std::uint8_t kStatisticsSubmessageId = 0x80;
inline constexpr std::size_t kStatisticsSubmessageBytes = 60;
inline constexpr std::size_t kRtpsHeaderBytes = 20;
/// What is appended when the message without the statistics submessage would look as if it had
/// one (below): an empty INFO_TS with the invalidate flag, so no submessage after it has a
/// timestamp (there is none after it). Flags: E (little endian) | I (invalidate).
inline constexpr std::uint8_t kInfoTsInvalidate[4] = {0x09, 0x03, 0x00, 0x00};

/// At most this many are appended: 44 bytes, so a V2V sample datagram (at most 256 bytes without
/// the statistics submessage) stays within 300.
inline constexpr std::size_t kMaxInfoTsAppended = 11;

/// `message` without its trailing statistics submessage: a prefix of `message`, or `scratch`
/// when something had to be appended. A message with no statistics submessage at its end is
/// returned as it is.
///
/// Fast DDS's UDP transport (2.9.1, UDPTransportInterface::send) fills in the statistics
/// submessage it believes it finds by one byte: 0x80 sixty bytes before the end of any message of
/// 80 bytes or more. A shortened message whose byte there happens to be 0x80 (1 in 256 for a V2V
/// payload's bytes) would get its last 56 bytes overwritten on the wire; such a message gets
/// empty INFO_TS submessages (4 bytes each, each moving that spot 4 bytes on) appended until that
/// byte is something else. When the bytes at all of the next kMaxInfoTsAppended spots are 0x80 as
/// well (1 in 2^96 for random bytes; a run of 0x80 bytes 48 long), the message is returned as it
/// is, statistics submessage and all.
std::span<const std::uint8_t> without_statistics_submessage(std::span<const std::uint8_t> message,
                                                            std::vector<std::uint8_t>& scratch);

/// A ChainingTransport around `low_level` (a UDPv4TransportDescriptor) that sends every message
/// through without_statistics_submessage. maxMessageSize and the interface allow-list stay the
/// low-level descriptor's: set them before making this one.
class StripStatisticsTransportDescriptor
    : public eprosima::fastdds::rtps::ChainingTransportDescriptor {
 public:
  explicit StripStatisticsTransportDescriptor(
      std::shared_ptr<eprosima::fastdds::rtps::TransportDescriptorInterface> low_level)
      : ChainingTransportDescriptor(std::move(low_level)) {}
  eprosima::fastdds::rtps::TransportInterface* create_transport() const override;
};

}  // namespace pfsd::dds
