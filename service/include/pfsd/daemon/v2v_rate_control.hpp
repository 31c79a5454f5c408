// V2V rate control (v2v.fit_to_sample, docs/pfsd.md "V2V rate control"): how many control
// points pfsd's maps get, decided from how their V2V samples came out. A map whose boundary has
// more detail than the sample's bytes carry at the codec's error target gets fewer control points,
// so the full map and its V2V sample stay one map; once the samples fit with room to spare, the
// points come back.
#pragma once

#include <algorithm>
#include <cstddef>

#include "pfsd/dds/msg_bounds.hpp"

namespace pfsd {

class V2vRateControl {
 public:
  /// Control points taken or given back per change.
  static constexpr int kPointStep = 4;
  /// A sample "with room to spare" fits at the finest step in at most this many bytes (95 % of
  /// the payload bound, 178 B); kRoomSamples of them in a row give points back. The gap to the
  /// bound keeps a map that fits only with fewer points from see-sawing.
  static constexpr std::size_t kRoomBytes = bounds::kV2vPayloadBytes * 95 / 100;
  static constexpr int kRoomSamples = 20;  // 2 s at the default 10 Hz
  /// Maps after a change before a sample is judged again: the extractor starts a new track with
  /// the new number of points, and the tracked curve settles over a few maps.
  static constexpr int kSettleMaps = 4;
  /// A sample that misses with the fewest points shows that fewer points cannot reach the target
  /// on these maps (a dense city, a jagged room): the maps get all their points back, and no
  /// sample takes any for this many samples (10 s at the default 10 Hz), so the full map does
  /// not stay degraded for nothing.
  static constexpr int kBackoffSamples = 100;

  /// `top`: the configured control points (never exceeded); `floor`: the fewest (raised to
  /// `extractor_min`, the extractor's own minimum). Starts at `top`.
  void configure(bool enabled, int top, int floor, int extractor_min) {
    enabled_ = enabled;
    top_ = top;
    floor_ = std::min(top, std::max(floor, extractor_min));
    points_ = top;
    room_ = 0;
    since_change_ = kSettleMaps;
    backoff_ = 0;
  }

  /// Samples left before misses take points again (after a miss at the floor).
  int backoff() const { return backoff_; }

  int points() const { return points_; }

  /// After every map.
  void map_done() {
    if (since_change_ < kSettleMaps) ++since_change_;
  }

  /// After every V2V sample: its encoder report's verdict. Returns true when points() changed.
  bool sample(bool within_target, bool coarsened, std::size_t bytes) {
    if (!enabled_ || floor_ >= top_ || since_change_ < kSettleMaps) return false;
    if (backoff_ > 0) {
      --backoff_;
      return false;
    }
    int next = points_;
    if (!within_target && points_ == floor_) {
      room_ = 0;
      next = top_;
      backoff_ = kBackoffSamples;
    } else if (!within_target) {
      room_ = 0;
      next = std::max(floor_, points_ - kPointStep);
    } else if (points_ < top_ && !coarsened && bytes <= kRoomBytes) {
      if (++room_ >= kRoomSamples) {
        room_ = 0;
        next = std::min(top_, points_ + kPointStep);
      }
    } else {
      room_ = 0;
    }
    if (next == points_) return false;
    points_ = next;
    since_change_ = 0;
    return true;
  }

 private:
  bool enabled_ = false;
  int top_ = 0, floor_ = 0, points_ = 0;
  int room_ = 0;  // samples with room to spare in a row
  int since_change_ = kSettleMaps;
  int backoff_ = 0;
};

}  // namespace pfsd
