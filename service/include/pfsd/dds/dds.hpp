// A thin layer over Fast DDS 2.9: participants built from XML profiles plus the settings that
// must be enforced in code, and typed writers and readers. Constructors create their entities and
// throw DdsError when one cannot be made; destructors delete what they created.
#pragma once

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <atomic>
#include <set>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <thread>
#include <string>
#include <vector>

namespace pfsd::dds {

namespace fdds = eprosima::fastdds::dds;

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Loads a Fast DDS XML profiles file (throws DdsError naming the file when it cannot). Also
/// turns intra-process delivery off for the whole process (see disable_intraprocess_delivery).
void load_profiles(const std::string& xml_path);

/// Profile names, by kind.
struct ProfileNames {
  std::set<std::string> participants;
  std::set<std::string> writers;  ///< <data_writer> and <publisher>
  std::set<std::string> readers;  ///< <data_reader> and <subscriber>
};
/// Which of `wanted` the profiles file `path`, whose text is `xml`, lacks ("participant
/// profile 'x'", ...). No participant is needed. A file that load_profiles loaded with these
/// very bytes is looked up in the participant factory; any other (a file changed for a reload)
/// is parsed with Fast DDS's own XML parser without loading it, so the profiles a running
/// process uses stay as they are. Throws DdsError naming `path` when the text is not Fast DDS
/// XML profiles.
std::vector<std::string> missing_profiles(const std::string& path, const std::string& xml,
                                          const ProfileNames& wanted);

/// Intra-process delivery bypasses transports, QoS throughput limits and packet sizes; pfsd
/// turns it off so that what is tested is what goes on the wire. Must be called before the
/// first participant is created.
void disable_intraprocess_delivery();

/// How a participant talks.
enum class Transport {
  kProfile,       ///< whatever the participant profile (or the Fast DDS default) says
  kUdpOnly,       ///< UDPv4 only: no shared memory (V2V, containers)
  kLoopbackOnly,  ///< UDPv4 on 127.0.0.1 only (tests)
};

/// The transport names of the configuration (service.transport) and of every tool's --transport,
/// in one place: "default", "udp", "loopback".
inline constexpr const char* kTransportNames[] = {"default", "udp", "loopback"};
/// The transport of a name in kTransportNames (throws DdsError for any other name).
Transport transport_from_name(const std::string& name);
/// The help text of a --transport option.
inline constexpr const char* kTransportHelp =
    "default (UDP + shared memory), udp (UDP only) or loopback (127.0.0.1 only)";

struct ParticipantOptions {
  int domain_id = 0;
  std::string name = "pfsd";
  std::string profile;  ///< participant profile name from the loaded XML; "" = Fast DDS default
  Transport transport = Transport::kProfile;
  std::uint32_t max_message_size = 0;  ///< UDP transports built here; 0 = Fast DDS default
  /// UDP transports built here: the IPv4 addresses of the interfaces it may use (Fast DDS's
  /// interface allow-list); empty = all. Loopback-only keeps 127.0.0.1 whatever this says.
  std::vector<std::string> interface_addresses;
  /// UDP transports built here: send every RTPS message without the 60-byte statistics
  /// submessage Debian's Fast DDS appends to each (statistics_strip.hpp). The V2V participant's:
  /// a V2V sample datagram is then at most 256 bytes, not 316.
  bool strip_statistics_submessage = false;
  /// UDP receive and send socket buffers in bytes (Fast DDS's built-in UDP transport, or the
  /// one built here); 0 = the operating system's default. Linux caps a request at
  /// net.core.rmem_max / wmem_max (socket_buffers.hpp says so at start).
  std::uint32_t socket_buffer_bytes = 0;
  /// Flow controller for asynchronous writers of this participant: bytes per period. 0 = none.
  std::int32_t flow_max_bytes_per_period = 0;
  std::uint64_t flow_period_ms = 100;
};

/// Name of the flow controller a participant with flow_max_bytes_per_period > 0 registers.
inline constexpr const char* kFlowControllerName = "pfsd.bandwidth_limit";

/// A domain participant with one publisher and one subscriber, and the topics it has made.
/// Thread-compatible; entities it hands out are owned by it.
class Participant {
 public:
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  fdds::DomainParticipant* get() const { return participant_; }
  fdds::Publisher* publisher() const { return publisher_; }
  fdds::Subscriber* subscriber() const { return subscriber_; }
  bool has_flow_controller() const { return has_flow_controller_; }

  /// The topic of that name, created (with its type registered) on first use.
  fdds::Topic* topic(const std::string& name, fdds::TypeSupport type);

  /// Writer QoS from a profile ("" = defaults); throws DdsError for an unknown profile.
  fdds::DataWriterQos writer_qos(const std::string& profile) const;
  fdds::DataReaderQos reader_qos(const std::string& profile) const;

 private:
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, fdds::Topic*> topics_;
  bool has_flow_controller_ = false;
};

/// Polls `done` every 5 ms until it holds (true) or the timeout passes (false).
template <class Predicate>
bool wait_until(Predicate done, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

/// Counts matches and missed deadlines. Every writer has its own listener: Fast DDS 2.9.1
/// crashes when a writer with a deadline has none and a participant listener takes the event.
class WriterListener : public fdds::DataWriterListener {
 public:
  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& s) override {
    matched.store(s.current_count);
  }
  void on_offered_deadline_missed(fdds::DataWriter*,
                                  const fdds::OfferedDeadlineMissedStatus&) override {
    deadlines_missed.fetch_add(1);
  }
  std::atomic<int> matched{0};
  std::atomic<std::uint64_t> deadlines_missed{0};
};

/// Adjustments applied in code after the profile, because 2.9's XML cannot say them.
struct WriterTweaks {
  bool data_sharing_off = false;      ///< e.g. V2V: data sharing would bypass the flow limit
  bool use_flow_controller = false;   ///< asynchronous, behind the participant's controller
};

/// The writer QoS `qos` with `tweaks` applied (throws DdsError when the flow controller is asked
/// for and `participant` has none).
fdds::DataWriterQos apply_writer_tweaks(fdds::DataWriterQos qos, const WriterTweaks& tweaks,
                                        const Participant& participant, const std::string& topic);

/// The generated type support with a deserialisation that cannot throw. fastddsgen's
/// `deserialize` catches only NotEnoughMemoryException, so a sample whose encapsulation or data
/// is not CDR (one forged datagram) made fastcdr throw BadParamException on Fast DDS's receive
/// thread and terminated the process. Here any exception means "not a sample": Fast DDS drops
/// it, and `malformed()` counts it with the samples the generated code refused (data too short).
template <class PubSubType>
class SafeType : public PubSubType {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    bool ok = false;
    try {
      ok = PubSubType::deserialize(payload, data);  // false: fastcdr ran out of data
    } catch (...) {
    }
    if (!ok) malformed_.fetch_add(1, std::memory_order_relaxed);
    return ok;
  }
  std::uint64_t malformed() const { return malformed_.load(std::memory_order_relaxed); }

 private:
  std::atomic<std::uint64_t> malformed_{0};
};

/// A typed writer. `Msg` is a generated type, `PubSubType` its TopicDataType.
template <class Msg, class PubSubType>
class Writer {
 public:
  Writer(Participant& participant, const std::string& topic, const std::string& profile,
         WriterTweaks tweaks = {})
      : participant_(participant) {
    const fdds::DataWriterQos qos =
        apply_writer_tweaks(participant.writer_qos(profile), tweaks, participant, topic);
    fdds::Topic* t = participant.topic(topic, fdds::TypeSupport(new SafeType<PubSubType>()));
    writer_ = participant.publisher()->create_datawriter(t, qos, &listener_,
                                                         fdds::StatusMask::all());
    if (writer_ == nullptr) throw DdsError("cannot create a writer on " + topic);
  }
  ~Writer() { participant_.publisher()->delete_datawriter(writer_); }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Returns false when the middleware refused the sample (e.g. history full, timeout).
  bool write(const Msg& msg) { return writer_->write(const_cast<Msg*>(&msg)); }
  int matched() const { return listener_.matched.load(); }
  std::uint64_t deadlines_missed() const { return listener_.deadlines_missed.load(); }
  fdds::DataWriter* get() const { return writer_; }

  /// Waits until at least `n` readers matched or the timeout passed.
  bool wait_for_readers(int n, std::chrono::milliseconds timeout) const {
    return wait_until([&] { return matched() >= n; }, timeout);
  }

 private:
  Participant& participant_;
  WriterListener listener_;
  fdds::DataWriter* writer_ = nullptr;
};

/// Adjustments of a reader's QoS applied in code after the profile, from the configuration.
struct ReaderTweaks {
  /// > 0: the reader keeps this many instances (keys) apart, with the profile's history depth
  /// each: resource_limits max_instances = n, max_samples_per_instance = depth, max_samples =
  /// n x depth. Fast DDS's default is 10 instances, and an instance whose writer is alive is
  /// never freed for a new one. 0 = the profile's limits.
  int max_instances = 0;
};

/// The reader QoS `qos` with `tweaks` applied (a function of its own, so a test can check it).
fdds::DataReaderQos apply_reader_tweaks(fdds::DataReaderQos qos, const ReaderTweaks& tweaks);

/// A typed reader whose callback runs on a Fast DDS thread for every valid sample taken. The
/// callback must be short (check, copy, return). The sample object is reused between calls.
template <class Msg, class PubSubType>
class Reader : private fdds::DataReaderListener {
 public:
  using Callback = std::function<void(const Msg&, const fdds::SampleInfo&)>;

  Reader(Participant& participant, const std::string& topic, const std::string& profile,
         Callback callback, ReaderTweaks tweaks = {})
      : participant_(participant), callback_(std::move(callback)) {
    fdds::Topic* t = participant.topic(topic, fdds::TypeSupport(new SafeType<PubSubType>()));
    // The participant's registered type (the first reader's or writer's of that type name) is
    // the one that deserialises: its count is this reader's type's.
    type_ = participant.get()->find_type(t->get_type_name());
    safe_type_ = dynamic_cast<const SafeType<PubSubType>*>(type_.get());
    reader_ = participant.subscriber()->create_datareader(
        t, apply_reader_tweaks(participant.reader_qos(profile), tweaks), this,
        fdds::StatusMask::all());
    if (reader_ == nullptr) throw DdsError("cannot create a reader on " + topic);
  }
  ~Reader() override {
    reader_->set_listener(nullptr);
    participant_.subscriber()->delete_datareader(reader_);
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  int matched() const { return matched_.load(); }
  std::uint64_t received() const { return received_.load(); }
  std::uint64_t lost() const { return lost_.load(); }
  /// Samples of this reader's type that were not its CDR (dropped by SafeType). Counted per
  /// type and participant: readers of one type on one participant share the count.
  std::uint64_t undecodable() const { return safe_type_ != nullptr ? safe_type_->malformed() : 0; }
  fdds::DataReader* get() const { return reader_; }

  bool wait_for_writers(int n, std::chrono::milliseconds timeout) const {
    return wait_until([&] { return matched() >= n; }, timeout);
  }

 private:
  void on_data_available(fdds::DataReader* reader) override {
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      received_.fetch_add(1);
      callback_(sample_, info);
    }
  }
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& s) override {
    matched_.store(s.current_count);
  }
  void on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& s) override {
    lost_.store(static_cast<std::uint64_t>(s.total_count));
  }

  Participant& participant_;
  Callback callback_;
  fdds::TypeSupport type_;
  const SafeType<PubSubType>* safe_type_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
  Msg sample_;
  std::atomic<int> matched_{0};
  std::atomic<std::uint64_t> received_{0};
  std::atomic<std::uint64_t> lost_{0};
};

}  // namespace pfsd::dds
