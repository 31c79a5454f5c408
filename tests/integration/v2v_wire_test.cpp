// V2V on the wire: what the shipped V2V profiles really send. A vehicle's V2V writer and three
// other vehicles' V2V readers (each on a participant of its own, UDP loopback), and a plain UDP
// socket joined to the V2V multicast group that counts and measures the datagrams the way a
// packet analyser on the link would. DDS domains 191-193 belong to this file.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <thread>
#include <vector>

#include "pfs_msgs/msg/PfsMapV2VPubSubTypes.h"
#include "pfsd/dds/cdr.hpp"
#include "pfsd/dds/dds.hpp"
#include "pfsd/dds/msg_bounds.hpp"
#include "pfsd/dds/raw_io.hpp"
#include "pfsd/dds/statistics_strip.hpp"
#include "pfsd/dds/topic_table.hpp"
#include "pfsd/dds/topics.hpp"

namespace pfsd {
namespace {

using namespace std::chrono_literals;
using V2vReader = dds::Reader<pfs_msgs::msg::PfsMapV2V, pfs_msgs::msg::PfsMapV2VPubSubType>;
using V2vWriter = dds::Writer<pfs_msgs::msg::PfsMapV2V, pfs_msgs::msg::PfsMapV2VPubSubType>;

dds::ParticipantOptions vehicle(int domain, const char* name, bool flow) {
  dds::ParticipantOptions o;
  o.domain_id = domain;
  o.name = name;
  o.profile = profiles::kV2vParticipant;
  o.transport = dds::Transport::kLoopbackOnly;
  o.max_message_size = 1400;
  o.strip_statistics_submessage = true;          // as pfsd's V2V participant
  if (flow) o.flow_max_bytes_per_period = 1000;  // pfsd's default: 10 kB/s in 100 ms periods
  return o;
}

/// Counts the RTPS datagrams that reach a multicast group on loopback and records their sizes
/// (UDP payload bytes), like a capture filtered on the group's address and port.
class MulticastListener {
 public:
  MulticastListener(const char* group, int port) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    if (fd_ < 0) return;
    const int one = 1;
    ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    ::setsockopt(fd_, SOL_SOCKET, SO_REUSEPORT, &one, sizeof one);
    timeval tv{0, 50'000};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<std::uint16_t>(port));
    addr.sin_addr.s_addr = htonl(INADDR_ANY);
    ip_mreq mreq{};
    ::inet_pton(AF_INET, group, &mreq.imr_multiaddr);
    ::inet_pton(AF_INET, "127.0.0.1", &mreq.imr_interface);
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
        ::setsockopt(fd_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) != 0) {
      ::close(fd_);
      fd_ = -1;
      return;
    }
    thread_ = std::thread([this] { loop(); });
  }
  ~MulticastListener() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
    if (fd_ >= 0) ::close(fd_);
  }
  bool ok() const { return fd_ >= 0; }
  /// Sizes of the datagrams that carried a DATA submessage of a user writer, after stop().
  std::vector<int> user_data_sizes() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
    return sizes_;
  }

 private:
  void loop() {
    std::vector<std::uint8_t> buf(65536);
    while (!stop_.load()) {
      const ssize_t n = ::recv(fd_, buf.data(), buf.size(), 0);
      if (n < 24 || std::memcmp(buf.data(), "RTPS", 4) != 0) continue;
      // Walk the submessages; DATA (0x15) from a user writer (entity kind 0x02/0x03).
      std::size_t p = 20;
      bool user_data = false;
      while (p + 4 <= static_cast<std::size_t>(n)) {
        const std::uint8_t id = buf[p], flags = buf[p + 1];
        const std::uint16_t len = (flags & 1) ? static_cast<std::uint16_t>(buf[p + 2] | (buf[p + 3] << 8))
                                              : static_cast<std::uint16_t>((buf[p + 2] << 8) | buf[p + 3]);
        if (id == 0x15 && p + 16 <= static_cast<std::size_t>(n)) {
          const std::uint8_t writer_kind = buf[p + 4 + 11];
          if ((writer_kind & 0xC0) == 0) user_data = true;  // not a built-in entity
        }
        if (len == 0) break;
        p += 4 + len;
      }
      if (user_data) sizes_.push_back(static_cast<int>(n));
    }
  }
  int fd_ = -1;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::vector<int> sizes_;
};

class V2vWire : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { dds::load_profiles(PFS_SOURCE_DIR "/config/qos/pfsd_qos.xml"); }
};

// With unicast reader locators the writer sent one copy of every sample per reader (the link
// carried N times what the flow controller, which counts a sample once, allowed). The V2V
// reader profile listens on a multicast group only, so each sample is one datagram however
// many vehicles listen, and every vehicle gets every sample.
TEST_F(V2vWire, OneMulticastDatagramPerSampleHoweverManyVehiclesListen) {
  constexpr int kDomain = 192;
  constexpr int kSamples = 60;
  constexpr int kVehicles = 3;
  // Fast DDS's well-known user multicast port: 7400 + 250 x domain + 1.
  MulticastListener analyser("239.255.0.1", 7400 + 250 * kDomain + 1);
  ASSERT_TRUE(analyser.ok()) << "cannot join 239.255.0.1 on loopback";

  dds::Participant sender(vehicle(kDomain, "vehicle.0", true));
  std::vector<std::unique_ptr<dds::Participant>> others;
  std::vector<std::unique_ptr<V2vReader>> readers;
  std::vector<std::unique_ptr<std::atomic<int>>> got;
  std::mutex payloads_mutex;
  std::vector<std::vector<std::uint8_t>> payloads;  // what vehicle 1 got
  for (int v = 0; v < kVehicles; ++v) {
    others.push_back(std::make_unique<dds::Participant>(
        vehicle(kDomain, ("vehicle." + std::to_string(v + 1)).c_str(), false)));
    got.push_back(std::make_unique<std::atomic<int>>(0));
    std::atomic<int>* counter = got.back().get();
    readers.push_back(std::make_unique<V2vReader>(
        *others.back(), topics::kPfsV2v, profiles::kV2vReader,
        [counter, &payloads_mutex, &payloads, v](const pfs_msgs::msg::PfsMapV2V& m,
                                                 const dds::fdds::SampleInfo&) {
          ++*counter;
          if (v != 0) return;
          std::lock_guard<std::mutex> lock(payloads_mutex);
          payloads.push_back(m.payload());
        }));
  }
  V2vWriter writer(sender, topics::kPfsV2v, profiles::kV2vWriter, dds::WriterTweaks{true, true});
  ASSERT_TRUE(writer.wait_for_readers(kVehicles, 10s));
  std::this_thread::sleep_for(300ms);  // let the readers' side of discovery settle too

  // Full-size samples at 20 Hz: 20 x 256 B is ~5.1 kB/s, inside the 10 kB/s limit. Every odd
  // one has 0x80 where Fast DDS's UDP transport looks for a statistics submessage to fill in
  // once the real one is gone (60 bytes before the end of the datagram: payload byte 128 of
  // 188, as 20 + 12 + 24 + 12 + 128 = 256 - 60); those go with an empty INFO_TS after the DATA
  // and must arrive byte for byte.
  constexpr std::size_t kLookedAt = 128;
  pfs_msgs::msg::PfsMapV2V msg;
  msg.vehicle_id(1);
  msg.payload(std::vector<std::uint8_t>(bounds::kV2vPayloadBytes, 0x5A));
  std::vector<std::vector<std::uint8_t>> sent;
  for (int i = 0; i < kSamples; ++i) {
    msg.payload()[0] = static_cast<std::uint8_t>(i);
    msg.payload()[kLookedAt] = i % 2 == 1 ? dds::kStatisticsSubmessageId : 0x5A;
    EXPECT_TRUE(writer.write(msg));
    sent.push_back(msg.payload());
    std::this_thread::sleep_for(50ms);
  }
  std::this_thread::sleep_for(300ms);
  const std::vector<int> sizes = analyser.user_data_sizes();

  for (int v = 0; v < kVehicles; ++v) {
    EXPECT_GE(got[v]->load(), kSamples - 1) << "vehicle " << v + 1 << " missed samples";
  }
  // One datagram per sample on the group (a unicast writer would put none there).
  EXPECT_GE(static_cast<int>(sizes.size()), kSamples - 1);
  EXPECT_LE(static_cast<int>(sizes.size()), kSamples);
  // What one datagram costs on the link: RTPS header 20 + INFO_TS 12 + DATA header 24 + the
  // 200-byte sample, without the 60-byte statistics submessage Debian's Fast DDS adds to every
  // datagram (statistics_strip.hpp); 4 bytes more for the samples with the empty INFO_TS.
  constexpr int kDatagram = 20 + 12 + 24 + 4 + 4 + 4 + static_cast<int>(bounds::kV2vPayloadBytes);
  int plain = 0, padded = 0;
  for (int s : sizes) {
    EXPECT_TRUE(s == kDatagram || s == kDatagram + 4) << s;
    EXPECT_LE(s, 300);
    (s == kDatagram ? plain : padded) += 1;
  }
  EXPECT_GE(plain, kSamples / 2 - 1);
  EXPECT_GE(padded, kSamples / 2 - 1);
  std::printf("V2V datagrams: %d of %d bytes of UDP payload, %d of %d\n", plain, kDatagram, padded,
              kDatagram + 4);
  // Every sample vehicle 1 got is one that was sent, unchanged.
  std::lock_guard<std::mutex> lock(payloads_mutex);
  EXPECT_GE(static_cast<int>(payloads.size()), kSamples - 1);
  for (const auto& p : payloads) {
    ASSERT_FALSE(p.empty());
    ASSERT_LT(p[0], sent.size());
    EXPECT_EQ(p, sent[p[0]]) << "sample " << int(p[0]) << " changed on the way";
  }
}

// pfsd's V2V writer writes bytes through a type as large as its reader's (4 kB: a participant
// has one type per topic, and the reader must see over-bound samples to count them); what it
// sends stays within the IDL's 200-byte sample, so one datagram is at most 256 bytes.
TEST_F(V2vWire, TheRawV2vWriterSendsNothingAboveTheSampleBound) {
  dds::Participant sender(vehicle(191, "vehicle.raw", true));
  dds::RawOptions wo;
  wo.max_bytes = 4096;
  wo.max_write_bytes = static_cast<std::uint32_t>(bounds::kV2vSampleBytes);
  wo.writer = dds::WriterTweaks{true, true};
  dds::RawWriter writer(sender, *topics::find(topics::kPfsV2v), wo);
  pfs_msgs::msg::PfsMapV2V msg;
  msg.vehicle_id(7);
  dds::RawSample sample;
  msg.payload(std::vector<std::uint8_t>(bounds::kV2vPayloadBytes, 0x5A));
  dds::serialize_reusing(msg, sample.bytes);
  ASSERT_EQ(sample.bytes.size(), bounds::kV2vSampleBytes);
  EXPECT_TRUE(writer.write(sample));
  sample.bytes.push_back(0);
  EXPECT_FALSE(writer.write(sample));
  EXPECT_EQ(writer.refused(), 1u);
}

}  // namespace
}  // namespace pfsd
