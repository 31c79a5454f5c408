#include "pfsd/dds/statistics_strip.hpp"

#include <fastdds/rtps/common/Locator.h>
#include <fastdds/rtps/network/SenderResource.h>
#include <fastdds/rtps/transport/TransportReceiverInterface.h>

#include <algorithm>

namespace pfsd::dds {

namespace frtps = eprosima::fastdds::rtps;
namespace rtps = eprosima::fastrtps::rtps;

namespace {

/// Where Fast DDS's UDP transport looks for a statistics submessage to fill in: the byte this far
/// from the end, in messages of at least kLookedAtFrom bytes.
constexpr std::size_t kLookedAtFromEnd = kStatisticsSubmessageBytes;
constexpr std::size_t kLookedAtFrom = kRtpsHeaderBytes + kStatisticsSubmessageBytes;

bool looks_like_statistics(std::span<const std::uint8_t> m) {
  return m.size() >= kLookedAtFrom && m[m.size() - kLookedAtFromEnd] == kStatisticsSubmessageId;
}

class StripStatisticsTransport final : public frtps::ChainingTransport {
 public:
  explicit StripStatisticsTransport(const StripStatisticsTransportDescriptor& descriptor)
      : ChainingTransport(descriptor) {}

  // What Fast DDS reads of a transport's configuration (message size, allow-list) is the UDP
  // transport's.
  frtps::TransportDescriptorInterface* get_configuration() override {
    return low_level_transport_->get_configuration();
  }

  bool send(rtps::SenderResource* low, const rtps::octet* buffer, std::uint32_t size,
            rtps::LocatorsIterator* begin, rtps::LocatorsIterator* end,
            const std::chrono::steady_clock::time_point& timeout) override {
    // Discovery, the event thread and each asynchronous writer's thread send concurrently; the
    // scratch buffer is needed in about 1 of 256 messages and grows once per thread.
    thread_local std::vector<std::uint8_t> scratch;
    const std::span<const std::uint8_t> out =
        without_statistics_submessage(std::span<const std::uint8_t>(buffer, size), scratch);
    return low->send(out.data(), static_cast<std::uint32_t>(out.size()), begin, end, timeout);
  }

  void receive(frtps::TransportReceiverInterface* next, const rtps::octet* buffer,
               std::uint32_t size, const rtps::Locator_t& local,
               const rtps::Locator_t& remote) override {
    next->OnDataReceived(buffer, size, local, remote);
  }
};

}  // namespace

std::span<const std::uint8_t> without_statistics_submessage(std::span<const std::uint8_t> message,
                                                            std::vector<std::uint8_t>& scratch) {
  if (message.size() < kRtpsHeaderBytes + kStatisticsSubmessageBytes) return message;
  const std::size_t at = message.size() - kStatisticsSubmessageBytes;
  if (message[at] != kStatisticsSubmessageId) return message;
  // The submessage's length field, in the byte order its flags' E bit gives: exactly the body.
  const bool little = (message[at + 1] & 1) != 0;
  const unsigned length =
      little ? message[at + 2] | (message[at + 3] << 8) : (message[at + 2] << 8) | message[at + 3];
  if (length != kStatisticsSubmessageBytes - 4) return message;
  const std::span<const std::uint8_t> stripped = message.first(at);
  if (!looks_like_statistics(stripped)) return stripped;
  scratch.assign(stripped.begin(), stripped.end());
  for (std::size_t i = 0; i < kMaxInfoTsAppended; ++i) {
    scratch.insert(scratch.end(), std::begin(kInfoTsInvalidate), std::end(kInfoTsInvalidate));
    if (!looks_like_statistics(scratch)) return scratch;
  }
  // As Fast DDS made it: its UDP transport fills in the statistics submessage, and nothing else.
  return message;
}

frtps::TransportInterface* StripStatisticsTransportDescriptor::create_transport() const {
  return new StripStatisticsTransport(*this);
}

}  // namespace pfsd::dds
