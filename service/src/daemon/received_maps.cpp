#include "pfsd/daemon/received_maps.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace pfsd {

namespace {
void reserve(pfs::PlacedMap& m, std::size_t points) {
  m.map.control_points.reserve(points);
  m.map.attributes.reserve(points);
  m.map.primitives.reserve(32);
}
}  // namespace

ReceivedMaps::ReceivedMaps(std::size_t max_vehicles, std::size_t points_reserve)
    : entries_(max_vehicles) {
  if (max_vehicles == 0) throw std::invalid_argument("ReceivedMaps: max_vehicles must be >= 1");
  for (auto& e : entries_) reserve(e, points_reserve);
  reserve(scratch_, points_reserve);
}

std::optional<std::uint32_t> ReceivedMaps::commit() {
  std::optional<std::uint32_t> evicted;
  std::size_t i = 0;
  while (i < count_ && entries_[i].vehicle_id != scratch_.vehicle_id) ++i;
  if (i == count_) {
    if (count_ < entries_.size()) {
      ++count_;
    } else {
      // Full: the vehicle heard from longest ago goes.
      i = 0;
      for (std::size_t k = 1; k < count_; ++k)
        if (entries_[k].placed_ns < entries_[i].placed_ns) i = k;
      ++evictions_;
      evicted = entries_[i].vehicle_id;
    }
  }
  std::swap(entries_[i], scratch_);  // the old entry's buffers become the next scratch
  return evicted;
}

}  // namespace pfsd
