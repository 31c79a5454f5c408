#include "pfsd/daemon/v2v_receiver.hpp"

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>

#include <exception>
#include <string>

#include "pfsd/daemon/tuning.hpp"
#include "pfsd/dds/msg_bounds.hpp"
#include "pfsd/dds/topics.hpp"

namespace pfsd {

bool read_v2v_sample(std::span<const std::uint8_t> serialized, pfs_msgs::msg::PfsMapV2V& msg) {
  if (serialized.size() < 4) return false;
  try {
    // fastcdr reads through a non-const pointer but does not write.
    eprosima::fastcdr::FastBuffer buffer(
        reinterpret_cast<char*>(const_cast<std::uint8_t*>(serialized.data())), serialized.size());
    eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN,
                               eprosima::fastcdr::Cdr::DDS_CDR);
    cdr.read_encapsulation();  // throws BadParamException on an unknown encapsulation
    msg.deserialize(cdr);      // throws NotEnoughMemoryException past the end
  } catch (const std::exception&) {
    return false;
  }
  return true;
}

V2vReceiver::V2vReceiver(std::uint32_t own_vehicle_id, double timeout_s)
    : own_vehicle_id_(own_vehicle_id),
      health_(topics::kPfsV2v, timeout_s, false),
      log_(tuning::kRejectLogPeriodNs) {
  msg_.payload().reserve(bounds::kV2vPayloadBytes);
}

void V2vReceiver::enable_handoff(std::size_t slots, InputHealth& placement) {
  placement_ = &placement;
  handoff_ = std::make_unique<SlotQueue<DecodedV2v>>(slots, [](DecodedV2v& d) {
    d.map.control_points.reserve(256);
    d.map.attributes.reserve(256);
    d.map.primitives.reserve(32);
  });
}

V2vReceiver::Outcome V2vReceiver::admit(std::span<const std::uint8_t> serialized,
                                        bool from_own_writer, std::int64_t now_ns) {
  if (from_own_writer) {
    own_echoes_.fetch_add(1, std::memory_order_relaxed);
    return Outcome::kOwnEcho;
  }
  health_.received();
  if (!read_v2v_sample(serialized, msg_)) {
    return reject(RejectReason::kMalformed,
                  std::to_string(serialized.size()) + " bytes that are not a PfsMapV2V sample");
  }
  if (const CheckResult r = decode_msg(msg_, map_, header_)) return reject(r->reason, r->detail);
  if (header_.vehicle_id == own_vehicle_id_) {
    return reject(RejectReason::kOwnVehicleId,
                  "a sample under our own vehicle id " + std::to_string(own_vehicle_id_) +
                      " from another writer (forged, or two vehicles with one id)");
  }
  health_.accepted(now_ns);
  if (handoff_) {
    placement_->received();
    const Admission a = handoff_->admit([&](DecodedV2v& slot) {
      std::swap(slot.map, map_);  // buffers trade places: no allocation
      slot.header = header_;
      slot.arrival_ns = now_ns;
      return true;
    });
    if (a == Admission::kQueuedOldestDropped || a == Admission::kNoSlot)
      placement_->rejected(RejectCatalogue::kQueueEvicted);
  }
  return Outcome::kAccepted;
}

V2vReceiver::Outcome V2vReceiver::reject(RejectReason reason, const std::string& detail) {
  health_.rejected(RejectCatalogue::index(reason));
  log_.warn(std::string(topics::kPfsV2v) + ": rejected a sample (" +
            std::string(reason_name(reason)) + "): " + detail);
  return Outcome::kRejected;
}

std::string V2vReceiver::describe() const {
  std::string s = "received " + std::to_string(health_.received_count()) + ", accepted " +
                  std::to_string(health_.accepted_count()) + ", rejected " +
                  std::to_string(health_.rejected_total());
  std::string reasons;
  for (std::size_t i = 0; i < RejectCatalogue::kSize; ++i) {
    const std::uint64_t n = health_.rejected_count(i);
    if (n == 0) continue;
    if (!reasons.empty()) reasons += ", ";
    reasons += std::string(RejectCatalogue::name(i)) + " " + std::to_string(n);
  }
  if (!reasons.empty()) s += " (" + reasons + ")";
  return s;
}

}  // namespace pfsd
