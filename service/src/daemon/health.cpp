#include "pfsd/daemon/health.hpp"

#include <limits>

namespace pfsd {

std::string_view RejectCatalogue::name(std::size_t index) {
  if (index < kServiceReasons) return reason_name(static_cast<RejectReason>(index));
  if (index < kQueueOverflow) {
    return pfs::to_string(static_cast<pfs::SampleError>(index - kServiceReasons));
  }
  if (index == kQueueOverflow) return "queue_overflow";
  if (index == kQueueEvicted) return "queue_evicted";
  if (index == kOtherWriter) return "other_writer";
  return "undecodable";
}

double InputHealth::age_s(std::int64_t now_ns) const {
  const std::int64_t last = last_accepted_ns_.load();
  if (last == kNever) return std::numeric_limits<double>::infinity();
  return static_cast<double>(now_ns - last) * 1e-9;
}

bool InputHealth::stale(std::int64_t now_ns) const {
  const std::int64_t last = last_accepted_ns_.load();
  if (last == kNever) return required_;
  return now_ns - last > timeout_ns_;
}

}  // namespace pfsd
