// The latest placed map of each other vehicle, for the pipeline thread (and the cooperative
// fusion to come): bounded, so a flood of forged vehicle ids cannot grow memory or the work of
// a cycle. When full, a new vehicle takes the entry of the stalest one (the oldest placement).
// Entries are preallocated and recycled by swapping buffers: no allocation once warmed up.
// Thread-compatible: the pipeline thread owns it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "pfs/v2v_placement.hpp"

namespace pfsd {

class ReceivedMaps {
 public:
  /// `max_vehicles` >= 1; `points_reserve`: control points each entry's buffers are sized for.
  explicit ReceivedMaps(std::size_t max_vehicles, std::size_t points_reserve = 256);

  /// Where the next placement is written (place_received_map's `out`), then commit() or not.
  pfs::PlacedMap& scratch() { return scratch_; }
  /// The scratch becomes its vehicle's latest map: replaces that vehicle's entry, or takes a
  /// free one, or (full) the stalest vehicle's, which is forgotten (evictions()): its id is
  /// returned.
  std::optional<std::uint32_t> commit();
  /// Forgets the maps placed more than `max_age_s` before `now_ns` (our clock), calling
  /// `gone(vehicle_id)` for each.
  template <class Gone>
  void expire(std::int64_t now_ns, double max_age_s, Gone&& gone) {
    const auto max_ns = static_cast<std::int64_t>(max_age_s * 1e9);
    for (std::size_t i = 0; i < count_;) {
      if (now_ns - entries_[i].placed_ns > max_ns) {
        gone(entries_[i].vehicle_id);
        std::swap(entries_[i], entries_[count_ - 1]);
        --count_;
      } else {
        ++i;
      }
    }
  }
  void expire(std::int64_t now_ns, double max_age_s) {
    expire(now_ns, max_age_s, [](std::uint32_t) {});
  }

  /// The current set, in no particular order.
  std::span<const pfs::PlacedMap> current() const {
    return {entries_.data(), count_};
  }
  std::size_t size() const { return count_; }
  std::size_t capacity() const { return entries_.size(); }
  std::uint64_t evictions() const { return evictions_; }

 private:
  std::vector<pfs::PlacedMap> entries_;
  std::size_t count_ = 0;
  pfs::PlacedMap scratch_;
  std::uint64_t evictions_ = 0;
};

}  // namespace pfsd
