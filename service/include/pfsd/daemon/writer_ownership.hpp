// One writer at a time for an input whose samples build state (the ego-motion history): a second
// writer's samples interleaved with the first one's would move the pose (issue #18: samples
// 40 ms ahead at 200 Hz, each within the limits, took the pose over unnoticed). The first
// writer owns the input; another writer's samples are refused while the owner is heard from;
// once the owner has been silent longer than `silence_ns`, the next writer takes over.
//
// A writer is its DDS publication handle (the writer's GUID): `pfs replay` and the simulator are
// one writer each; a restarted or looped-by-restart replay is a new writer and takes over once
// the old one has been silent for the silence time.
//
// Thread-compatible: one reader's listener calls admit() (Fast DDS serialises its callbacks).
#pragma once

#include <array>
#include <cstdint>
#include <optional>

namespace pfsd {

/// A DDS publication handle: the writer's 16-byte GUID.
using WriterId = std::array<std::uint8_t, 16>;

class WriterOwnership {
 public:
  enum class Verdict : std::uint8_t {
    kOwner,     ///< the owner's sample
    kFirst,     ///< the first sample of all: its writer is now the owner
    kTakeover,  ///< the owner was silent longer than the silence time: this writer owns now
    kOther,     ///< another writer while the owner is heard from: refuse the sample
  };

  /// `silence_ns` > 0: how long the owner may be silent before another writer may take over.
  explicit WriterOwnership(std::int64_t silence_ns) : silence_ns_(silence_ns) {}

  /// Decides on a sample of `writer` at `now_ns` (a monotonic clock) and updates the owner.
  /// Only samples that are otherwise admissible should be passed: an owner that sends nothing
  /// usable is silent.
  Verdict admit(const WriterId& writer, std::int64_t now_ns) {
    if (!owner_) {
      own(writer, now_ns);
      return Verdict::kFirst;
    }
    if (*owner_ == writer) {
      last_ns_ = now_ns;
      return Verdict::kOwner;
    }
    if (now_ns - last_ns_ > silence_ns_) {
      own(writer, now_ns);
      return Verdict::kTakeover;
    }
    return Verdict::kOther;
  }

  const std::optional<WriterId>& owner() const { return owner_; }

 private:
  void own(const WriterId& writer, std::int64_t now_ns) {
    owner_ = writer;
    last_ns_ = now_ns;
  }

  std::int64_t silence_ns_;
  std::optional<WriterId> owner_;
  std::int64_t last_ns_ = 0;
};

}  // namespace pfsd
