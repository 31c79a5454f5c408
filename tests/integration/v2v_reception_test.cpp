// What pfsd hears on the V2V network, replayed from issue #18's hostile publisher: pfsd (the
// Daemon, on its own thread, vehicle 5) subscribes on the V2V domain while a peer publishes
// samples on loopback.
// - Over-bound payloads (300 bytes where the IDL says 188) and truncated CDR vanished inside
//   Fast DDS without a counter; a sample under pfsd's own vehicle id changed no counter; and the
//   V2V counters appeared in no Status field. Now each is counted under its reason in the
//   InputStatus of rt/pfs/v2v, and valid samples of another vehicle still count as accepted.
// - A peer that sends no multicast (Cyclone DDS with AllowMulticast false) got 0 of 50 samples
//   through: the V2V reader announced its multicast locator only. The peer here is a Fast DDS
//   participant whose transport never sends to a multicast address and which discovers over
//   unicast only (initial peer 127.0.0.1).
// DDS domains 220-223 belong to this file.
#include <gtest/gtest.h>

#include <fastdds/rtps/common/LocatorSelector.hpp>
#include <fastdds/rtps/transport/ChainingTransport.h>
#include <fastdds/rtps/transport/ChainingTransportDescriptor.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "../unit/v2v_test_maps.hpp"
#include "pfs/v2v_codec.hpp"
#include "pfs_msgs/msg/PfsMapV2VPubSubTypes.h"
#include "pfs_msgs/msg/StatusPubSubTypes.h"
#include "pfsd/daemon/daemon.hpp"
#include "pfsd/dds/cdr.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/dds.hpp"
#include "pfsd/dds/msg_bounds.hpp"
#include "pfsd/dds/topics.hpp"
#include "support/daemon_thread.hpp"
#include "support/dds_peer.hpp"

namespace pfsd {
namespace {

using namespace std::chrono_literals;
namespace rtps = eprosima::fastrtps::rtps;
namespace frtps = eprosima::fastdds::rtps;

struct Domains {
  int vehicle;
  int v2v;
};
constexpr Domains kHostile{220, 221};
constexpr Domains kUnicast{222, 223};
constexpr std::uint32_t kOwnId = 5;

std::string write_config(const Domains& d) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("pfsd_v2v_reception_" + std::to_string(d.v2v) + ".yaml");
  std::ofstream(path) << "service:\n  domain_id: " << d.vehicle
                      << "\n  transport: loopback\n  vehicle_id: " << kOwnId
                      << "\n  status_period_s: 0.2\n"
                      << "  qos_file: " << PFS_SOURCE_DIR << "/config/qos/pfsd_qos.xml\n"
                      << "v2v:\n  domain_id: " << d.v2v << "\n  subscribe: true\n";
  return path.string();
}

using pfs_test::DaemonThread;

/// A valid V2V sample of vehicle `id`, serialized (encapsulation + CDR).
std::vector<std::uint8_t> valid_sample(std::uint32_t id) {
  std::mt19937_64 rng(3);
  const pfs::PfsMap map = pfs::v2v_test::road_map(rng, pfs::v2v_test::Spacing::kCurvature, 0.02);
  pfs::V2vEncodeOptions eo;
  eo.max_bytes = bounds::kV2vPayloadBytes;
  std::vector<std::uint8_t> payload;
  pfs::encode_v2v(map, id, eo, payload);
  pfs_msgs::msg::PfsMapV2V msg;
  msg.vehicle_id(id);
  msg.payload() = payload;  // to_msg would refuse the over-bound ones built from it
  std::vector<std::uint8_t> bytes;
  dds::serialize<pfs_msgs::msg::PfsMapV2VPubSubType>(msg, bytes);
  return bytes;
}

/// Well-formed CDR of a PfsMapV2V whose payload is `n` bytes, beyond the IDL's bound of 188.
std::vector<std::uint8_t> over_bound_sample(std::uint32_t id, std::size_t n) {
  pfs_msgs::msg::PfsMapV2V msg;
  msg.vehicle_id(id);
  msg.payload().assign(n, 0xAB);
  std::vector<std::uint8_t> bytes;
  dds::serialize<pfs_msgs::msg::PfsMapV2VPubSubType>(msg, bytes);
  return bytes;
}

/// The hostile publisher's type: sends any bytes under PfsMapV2V's wire name, up to 4 kB, keyed
/// by the four bytes where vehicle_id sits (as the generated type keys: big endian).
class AnyBytesV2vType : public eprosima::fastdds::dds::TopicDataType {
 public:
  AnyBytesV2vType() {
    pfs_msgs::msg::PfsMapV2VPubSubType real;
    setName(real.getName());
    m_typeSize = 4096;
    m_isGetKeyDefined = true;
  }
  bool serialize(void* data, rtps::SerializedPayload_t* payload) override {
    const auto& b = *static_cast<std::vector<std::uint8_t>*>(data);
    if (b.size() > payload->max_size) return false;
    std::memcpy(payload->data, b.data(), b.size());
    payload->length = static_cast<std::uint32_t>(b.size());
    payload->encapsulation = CDR_LE;
    return true;
  }
  bool deserialize(rtps::SerializedPayload_t*, void*) override { return false; }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] {
      return static_cast<std::uint32_t>(static_cast<std::vector<std::uint8_t>*>(data)->size());
    };
  }
  void* createData() override { return new std::vector<std::uint8_t>(); }
  void deleteData(void* data) override { delete static_cast<std::vector<std::uint8_t>*>(data); }
  bool getKey(void* data, rtps::InstanceHandle_t* handle, bool) override {
    const auto& b = *static_cast<std::vector<std::uint8_t>*>(data);
    *handle = rtps::InstanceHandle_t{};
    for (int i = 0; i < 4; ++i) handle->value[i] = b.size() >= 8 ? b[7 - i] : 0xEE;
    return true;
  }
};

/// A peer on the V2V domain with one writer of AnyBytesV2vType.
class Peer {
 public:
  explicit Peer(const dds::fdds::DomainParticipantQos& qos, int domain) {
    auto* factory = dds::fdds::DomainParticipantFactory::get_instance();
    participant_ = factory->create_participant(domain, qos);
    if (participant_ == nullptr) return;
    dds::fdds::TypeSupport type(new AnyBytesV2vType());
    type.register_type(participant_);
    topic_ = participant_->create_topic(topics::kPfsV2v, type.get_type_name(),
                                        dds::fdds::TOPIC_QOS_DEFAULT);
    publisher_ = participant_->create_publisher(dds::fdds::PUBLISHER_QOS_DEFAULT);
    dds::fdds::DataWriterQos wq = dds::fdds::DATAWRITER_QOS_DEFAULT;
    wq.reliability().kind = dds::fdds::BEST_EFFORT_RELIABILITY_QOS;
    wq.durability().kind = dds::fdds::VOLATILE_DURABILITY_QOS;
    wq.history().kind = dds::fdds::KEEP_LAST_HISTORY_QOS;
    wq.history().depth = 1;
    wq.data_sharing().off();
    writer_ = publisher_->create_datawriter(topic_, wq, &listener_, dds::fdds::StatusMask::all());
  }
  ~Peer() {
    if (participant_ == nullptr) return;
    participant_->delete_contained_entities();
    dds::fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  bool ok() const { return writer_ != nullptr; }
  bool wait_matched() const {
    return dds::wait_until([&] { return listener_.matched.load() >= 1; }, 10s);
  }
  bool write(std::vector<std::uint8_t> bytes) { return writer_->write(&bytes); }

 private:
  dds::fdds::DomainParticipant* participant_ = nullptr;
  dds::fdds::Topic* topic_ = nullptr;
  dds::fdds::Publisher* publisher_ = nullptr;
  dds::fdds::DataWriter* writer_ = nullptr;
  dds::WriterListener listener_;
};

dds::fdds::DomainParticipantQos loopback_qos() {
  dds::fdds::DomainParticipantQos qos = dds::fdds::PARTICIPANT_QOS_DEFAULT;
  auto udp = std::make_shared<frtps::UDPv4TransportDescriptor>();
  udp->maxMessageSize = 1400;
  udp->interfaceWhiteList.emplace_back("127.0.0.1");
  qos.transport().use_builtin_transports = false;
  qos.transport().user_transports.push_back(udp);
  qos.name("hostile peer");
  return qos;
}

/// UDP that never sends to a multicast address, as Cyclone DDS with AllowMulticast false: a
/// reader it can reach only through a multicast locator does not get its samples.
class UnicastOnlyTransport : public frtps::ChainingTransport {
 public:
  explicit UnicastOnlyTransport(const frtps::ChainingTransportDescriptor& d)
      : ChainingTransport(d), config_(d.low_level_descriptor) {}
  frtps::TransportDescriptorInterface* get_configuration() override { return config_.get(); }
  void select_locators(rtps::LocatorSelector& selector) const override {
    auto& entries = selector.transport_starts();
    for (std::size_t i = 0; i < entries.size(); ++i) {
      rtps::LocatorSelectorEntry* e = entries[i];
      if (!e->transport_should_process) continue;
      bool selected = false;
      for (std::size_t j = 0; j < e->unicast.size(); ++j) {
        if (IsLocatorSupported(e->unicast[j]) && !selector.is_selected(e->unicast[j])) {
          e->state.unicast.push_back(j);
          selected = true;
        }
      }
      if (selected) selector.select(i);
    }
  }
  bool send(rtps::SenderResource* low, const rtps::octet* buffer, std::uint32_t size,
            rtps::LocatorsIterator* begin, rtps::LocatorsIterator* end,
            const std::chrono::steady_clock::time_point& timeout) override {
    std::vector<rtps::Locator_t> unicast;
    for (rtps::LocatorsIterator& it = *begin; it != *end; ++it) {
      if (rtps::IPLocator::isMulticast(*it)) {
        multicast_dropped.fetch_add(1);
      } else {
        unicast.push_back(*it);
      }
    }
    if (unicast.empty()) return true;
    VectorIterator b(unicast, 0), e(unicast, unicast.size());
    return low->send(buffer, size, &b, &e, timeout);
  }
  void receive(frtps::TransportReceiverInterface* next, const rtps::octet* buffer,
               std::uint32_t size, const rtps::Locator_t& local,
               const rtps::Locator_t& remote) override {
    next->OnDataReceived(buffer, size, local, remote);
  }
  static inline std::atomic<std::uint64_t> multicast_dropped{0};

 private:
  std::shared_ptr<frtps::TransportDescriptorInterface> config_;
// Fast DDS's LocatorsIterator has virtual functions and a public non-virtual destructor; this
// one lives on the stack only.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnon-virtual-dtor"
  class VectorIterator final : public rtps::LocatorsIterator {
   public:
    VectorIterator(const std::vector<rtps::Locator_t>& v, std::size_t i) : v_(v), i_(i) {}
    VectorIterator& operator++() override {
      ++i_;
      return *this;
    }
    bool operator==(const rtps::LocatorsIterator& o) const override {
      return i_ == static_cast<const VectorIterator&>(o).i_;
    }
    bool operator!=(const rtps::LocatorsIterator& o) const override { return !(*this == o); }
    const rtps::Locator_t& operator*() const override { return v_[i_]; }

   private:
    const std::vector<rtps::Locator_t>& v_;
    std::size_t i_;
  };
#pragma GCC diagnostic pop
};

struct UnicastOnlyDescriptor : frtps::ChainingTransportDescriptor {
  UnicastOnlyDescriptor()
      : ChainingTransportDescriptor(std::make_shared<frtps::UDPv4TransportDescriptor>()) {
    auto udp = std::static_pointer_cast<frtps::UDPv4TransportDescriptor>(low_level_descriptor);
    udp->maxMessageSize = 1400;
    udp->interfaceWhiteList.emplace_back("127.0.0.1");
    // The initial peer 127.0.0.1 stands for the well-known unicast ports of participant ids
    // 0..range-1: ids grow within a process, and this test's earlier participants took some.
    udp->maxInitialPeersRange = 32;
  }
  frtps::TransportInterface* create_transport() const override {
    return new UnicastOnlyTransport(*this);
  }
};

/// Discovery over unicast only: announcements to 127.0.0.1's well-known unicast ports, no
/// multicast locator of its own.
dds::fdds::DomainParticipantQos unicast_only_qos() {
  dds::fdds::DomainParticipantQos qos = dds::fdds::PARTICIPANT_QOS_DEFAULT;
  qos.transport().use_builtin_transports = false;
  qos.transport().user_transports.push_back(std::make_shared<UnicastOnlyDescriptor>());
  rtps::Locator_t local;
  rtps::IPLocator::setIPv4(local, 127, 0, 0, 1);
  auto& builtin = qos.wire_protocol().builtin;
  builtin.metatrafficUnicastLocatorList.clear();
  builtin.metatrafficUnicastLocatorList.push_back(local);
  builtin.metatrafficMulticastLocatorList.clear();
  builtin.initialPeersList.clear();
  builtin.initialPeersList.push_back(local);
  qos.wire_protocol().default_unicast_locator_list.clear();
  qos.wire_protocol().default_unicast_locator_list.push_back(local);
  qos.wire_protocol().default_multicast_locator_list.clear();
  qos.name("unicast-only peer");
  return qos;
}

/// The latest Status pfsd published.
class StatusListener {
 public:
  explicit StatusListener(int domain)
      : participant_(options(domain)),
        reader_(participant_, topics::kStatus, profiles::kStatusReader,
                [this](const pfs_msgs::msg::Status& s, const dds::fdds::SampleInfo&) {
                  std::lock_guard<std::mutex> lock(mutex_);
                  last_ = s;
                }) {}
  /// The rt/pfs/v2v entry of the latest Status, when there is one.
  std::optional<pfs_msgs::msg::InputStatus> v2v() {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& in : last_.inputs())
      if (in.topic().to_string() == topics::kPfsV2v) return in;
    return std::nullopt;
  }
  std::string summary() {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_.summary().to_string();
  }

 private:
  static dds::ParticipantOptions options(int domain) {
    return pfs_test::loopback_participant(domain, "status listener");
  }
  // What the reader's callback touches first: it may call back while it is being made.
  std::mutex mutex_;
  pfs_msgs::msg::Status last_;
  dds::Participant participant_;
  dds::Reader<pfs_msgs::msg::Status, pfs_msgs::msg::StatusPubSubType> reader_;
};

std::uint64_t rejected(const pfs_msgs::msg::InputStatus& in, const std::string& reason) {
  return pfs_test::rejected_count(in, reason);
}

class V2vReception : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dds::disable_intraprocess_delivery();
    dds::load_profiles(PFS_SOURCE_DIR "/config/qos/pfsd_qos.xml");
  }
};

// 20 rounds, 50 ms apart (one sample per instance and round: the reader keeps the last of
// each): a valid sample of vehicle 100, a 300-byte payload (vehicle 101), a truncated one
// (vehicle 102: the sequence length says 150, 20 bytes follow), a 2 kB one split over two
// datagrams (vehicle 103) and a valid sample under pfsd's own id.
TEST_F(V2vReception, HostileSamplesAreCountedByReasonInStatus) {
  constexpr int kRounds = 20;
  DaemonThread pfsd(write_config(kHostile));
  StatusListener status(kHostile.vehicle);
  Peer peer(loopback_qos(), kHostile.v2v);
  ASSERT_TRUE(peer.ok());
  ASSERT_TRUE(peer.wait_matched());
  std::this_thread::sleep_for(300ms);  // the reader's side of discovery too

  const std::vector<std::uint8_t> valid = valid_sample(100);
  const std::vector<std::uint8_t> over = over_bound_sample(101, 300);
  std::vector<std::uint8_t> truncated = over_bound_sample(102, 150);
  truncated.resize(12 + 20);
  const std::vector<std::uint8_t> huge = over_bound_sample(103, 2000);
  const std::vector<std::uint8_t> own = valid_sample(kOwnId);
  for (int r = 0; r < kRounds; ++r) {
    ASSERT_TRUE(peer.write(valid));
    ASSERT_TRUE(peer.write(over));
    ASSERT_TRUE(peer.write(truncated));
    ASSERT_TRUE(peer.write(huge));
    ASSERT_TRUE(peer.write(own));
    std::this_thread::sleep_for(50ms);
  }
  constexpr std::uint64_t kMost = kRounds * 9 / 10;  // best effort on loopback loses a few
  std::optional<pfs_msgs::msg::InputStatus> in;
  dds::wait_until(
      [&] {
        in = status.v2v();
        return in && in->accepted() >= kMost && rejected(*in, "own_vehicle_id") >= kMost &&
               rejected(*in, "bound_exceeded") >= 2 * kMost && rejected(*in, "malformed") >= kMost;
      },
      3s);
  ASSERT_TRUE(in.has_value()) << "Status has no entry for rt/pfs/v2v";
  EXPECT_GE(in->accepted(), kMost);
  EXPECT_LE(in->accepted(), static_cast<std::uint64_t>(kRounds));
  EXPECT_GE(rejected(*in, "bound_exceeded"), 2 * kMost) << "300-byte and 2 kB payloads";
  EXPECT_GE(rejected(*in, "malformed"), kMost) << "truncated CDR";
  EXPECT_GE(rejected(*in, "own_vehicle_id"), kMost);
  EXPECT_GE(in->received(), 5 * kMost);
  EXPECT_NE(status.summary().find("V2V heard"), std::string::npos) << status.summary();
  EXPECT_GE(pfsd.stats().v2v_received.load(), in->accepted());  // Status is a little older
  EXPECT_GE(pfsd.stats().v2v_rejected.load(), 4 * kMost);
}

// 50 samples from a peer that sends no multicast: pfsd hears them.
TEST_F(V2vReception, APeerThatSendsNoMulticastIsHeard) {
  constexpr int kSamples = 50;
  DaemonThread pfsd(write_config(kUnicast));
  Peer peer(unicast_only_qos(), kUnicast.v2v);
  ASSERT_TRUE(peer.ok());
  ASSERT_TRUE(peer.wait_matched());
  std::this_thread::sleep_for(300ms);
  const std::vector<std::uint8_t> valid = valid_sample(100);
  for (int i = 0; i < kSamples; ++i) {
    ASSERT_TRUE(peer.write(valid));
    std::this_thread::sleep_for(20ms);
  }
  dds::wait_until([&] { return pfsd.stats().v2v_received.load() >= kSamples; }, 2s);
  EXPECT_GE(pfsd.stats().v2v_received.load(), static_cast<std::uint64_t>(kSamples * 9 / 10))
      << "of " << kSamples << " samples from a unicast-only peer";
  EXPECT_EQ(pfsd.stats().v2v_rejected.load(), 0u);
}

}  // namespace
}  // namespace pfsd
