#include "pfsd/daemon/radio_watch.hpp"

namespace pfsd {

RadioWatch::RadioWatch(std::uint32_t own_vehicle_id, double timeout_s)
    : own_vehicle_id_(own_vehicle_id), timeout_ns_(static_cast<std::int64_t>(timeout_s * 1e9)) {}

void RadioWatch::heard(const pfs_msgs::msg::Status& radio_status, std::int64_t mono_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (radio_status.vehicle_id() != own_vehicle_id_) {
    ++foreign_;
    return;
  }
  if (last_mono_ns_ != 0 && !up_locked(mono_ns)) ++returns_;
  last_ = radio_status;
  last_mono_ns_ = mono_ns;
}

bool RadioWatch::up_locked(std::int64_t mono_ns) const {
  return last_mono_ns_ != 0 && mono_ns - last_mono_ns_ <= timeout_ns_;
}

bool RadioWatch::up(std::int64_t mono_ns) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return up_locked(mono_ns);
}

std::optional<pfs_msgs::msg::InputStatus> RadioWatch::input(std::int64_t mono_ns,
                                                            const char* topic) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!up_locked(mono_ns)) return std::nullopt;
  for (const auto& in : last_.inputs())
    if (in.topic().to_string() == topic) return in;
  return std::nullopt;
}

std::uint64_t RadioWatch::returns() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return returns_;
}

std::uint64_t RadioWatch::foreign() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return foreign_;
}

}  // namespace pfsd
