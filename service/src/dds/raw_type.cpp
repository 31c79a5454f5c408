#include "pfsd/dds/raw_type.hpp"

#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstring>
#include <stdexcept>

namespace pfsd::dds {

namespace rtps = eprosima::fastrtps::rtps;

RawType::RawType(std::unique_ptr<eprosima::fastdds::dds::TopicDataType> real,
                 std::uint32_t max_bytes)
    : real_(std::move(real)) {
  setName(real_->getName());
  m_typeSize = max_bytes > 0 ? max_bytes : real_->m_typeSize;
  m_isGetKeyDefined = real_->m_isGetKeyDefined;
}

RawType::~RawType() = default;

bool RawType::serialize(void* data, rtps::SerializedPayload_t* payload) {
  const auto* s = static_cast<const RawSample*>(data);
  if (s->bytes.size() < 4 || s->bytes.size() > payload->max_size) return false;
  std::memcpy(payload->data, s->bytes.data(), s->bytes.size());
  payload->length = static_cast<std::uint32_t>(s->bytes.size());
  // The encapsulation's second byte: 0 big endian, 1 little endian (classic CDR).
  payload->encapsulation = (s->bytes[1] & 1) != 0 ? CDR_LE : CDR_BE;
  return true;
}

bool RawType::deserialize(rtps::SerializedPayload_t* payload, void* data) {
  auto* s = static_cast<RawSample*>(data);
  s->bytes.assign(payload->data, payload->data + payload->length);
  return true;
}

std::function<std::uint32_t()> RawType::getSerializedSizeProvider(void* data) {
  return [data] { return static_cast<std::uint32_t>(static_cast<RawSample*>(data)->bytes.size()); };
}

void* RawType::createData() { return new RawSample(); }

void RawType::deleteData(void* data) { delete static_cast<RawSample*>(data); }

bool RawType::getKey(void* data, rtps::InstanceHandle_t* handle, bool force_md5) {
  if (!m_isGetKeyDefined) return false;
  const auto* s = static_cast<const RawSample*>(data);
  rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(s->bytes.size()));
  std::memcpy(payload.data, s->bytes.data(), s->bytes.size());
  payload.length = static_cast<std::uint32_t>(s->bytes.size());
  void* typed = real_->createData();
  bool ok = false;
  try {
    ok = real_->deserialize(&payload, typed) && real_->getKey(typed, handle, force_md5);
  } catch (const std::exception&) {  // fastcdr throws BadParamException on a bad encapsulation
    ok = false;
  }
  real_->deleteData(typed);
  // Fast DDS drops a sample whose key cannot be computed before any reader sees it: give the
  // unreadable ones an instance of their own, so the reader hands them out and they are counted.
  if (!ok) *handle = unreadable_key();
  return true;
}

rtps::InstanceHandle_t RawType::unreadable_key() {
  rtps::InstanceHandle_t h;
  for (std::size_t i = 0; i < 16; ++i) h.value[i] = 0xff;
  return h;
}

}  // namespace pfsd::dds
