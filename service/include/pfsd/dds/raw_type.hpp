// A topic type that keeps samples as the bytes that travel (encapsulation + CDR): registered
// under a real type's name, so it matches that type's writers and readers, and hands out or takes
// the serialized payload exactly as it is on the wire. pfs record uses it to store what it
// received byte for byte; pfs replay to publish recorded bytes unchanged. Keys (rt/pfs/v2v) are
// computed by the real type from the bytes; bytes the real type cannot read all share one
// instance (kUnreadableKey) instead of being dropped unseen, so a reader can count them.
#pragma once

#include <fastdds/dds/topic/TopicDataType.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pfsd::dds {

/// One sample as bytes.
struct RawSample {
  std::vector<std::uint8_t> bytes;
};

class RawType : public eprosima::fastdds::dds::TopicDataType {
 public:
  /// `real` is the generated support of the type (its name, size bound and key are used).
  /// `max_bytes` > 0 replaces the real type's size bound as the largest sample kept (a reader
  /// that must see, and count, samples beyond the IDL bounds: Fast DDS drops a sample larger
  /// than its type's bound before any callback).
  explicit RawType(std::unique_ptr<eprosima::fastdds::dds::TopicDataType> real,
                   std::uint32_t max_bytes = 0);
  ~RawType() override;

  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override;
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override;
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override;
  void* createData() override;
  void deleteData(void* data) override;
  /// The instance of every keyed sample whose key the real type cannot read (all bytes 0xff).
  static eprosima::fastrtps::rtps::InstanceHandle_t unreadable_key();
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle,
              bool force_md5 = false) override;

 private:
  std::unique_ptr<eprosima::fastdds::dds::TopicDataType> real_;
};

}  // namespace pfsd::dds
