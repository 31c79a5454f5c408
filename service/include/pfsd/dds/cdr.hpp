// A generated IDL type to and from its serialized payload: the encapsulation header (4 bytes,
// classic CDR little endian) and the CDR body, exactly what goes into an RTPS DATA submessage and
// what an MCAP file with message encoding "cdr" holds (ROS 2 does the same).
#pragma once

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <vector>

namespace pfsd::dds {

/// Serializes `msg` into `out` (resized to the payload's length; capacity reused). Throws
/// std::length_error when the type's support refuses it (e.g. beyond its maximum size).
template <class PubSubType, class Msg>
void serialize(const Msg& msg, std::vector<std::uint8_t>& out) {
  PubSubType type;
  const std::uint32_t max = type.getSerializedSizeProvider(const_cast<Msg*>(&msg))();
  eprosima::fastrtps::rtps::SerializedPayload_t payload(max);
  if (!type.serialize(const_cast<Msg*>(&msg), &payload))
    throw std::length_error("cannot serialize a " + std::string(type.getName()));
  out.assign(payload.data, payload.data + payload.length);
}

/// As serialize(), but into `out`'s own storage (the same bytes): no allocation once out's
/// capacity suffices, for a writer that serializes on a real-time thread.
template <class Msg>
void serialize_reusing(const Msg& msg, std::vector<std::uint8_t>& out) {
  out.resize(4 + Msg::getCdrSerializedSize(msg));
  eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(out.data()), out.size());
  eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN,
                             eprosima::fastcdr::Cdr::DDS_CDR);
  cdr.serialize_encapsulation();
  msg.serialize(cdr);
  out.resize(cdr.getSerializedDataLength());
}

/// Deserializes a payload (encapsulation + CDR) into `msg`. Returns false, leaving `msg` in an
/// unspecified but valid state, when the bytes are not a valid sample of the type (truncated,
/// over-long sequences, wrong encapsulation): outside input is checked, never trusted.
template <class PubSubType, class Msg>
bool deserialize(std::span<const std::uint8_t> bytes, Msg& msg) {
  if (bytes.size() < 4 || bytes.size() > 0x7fffffffu) return false;
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  std::memcpy(payload.data, bytes.data(), bytes.size());
  payload.length = static_cast<std::uint32_t>(bytes.size());
  try {
    return type.deserialize(&payload, &msg);
  } catch (const std::exception&) {  // fastcdr throws NotEnoughMemoryException on short input
    return false;
  }
}

}  // namespace pfsd::dds
