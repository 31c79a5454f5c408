// A fixed pool of preallocated slots between the DDS threads (producers) and the pipeline
// thread (the single consumer). A producer fills a free slot and queues it; the consumer takes
// queued slots, uses them and gives them back. Nothing is allocated after construction as long
// as samples fit the capacity the slots were prepared with. When the pipeline falls behind and
// no slot is free, the oldest queued sample is dropped (newest data wins); admit() says so, so
// the caller can count it per topic and reason.
// Thread-safe: any number of producers, one consumer.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <utility>
#include <vector>

namespace pfsd {

/// What admit() did with a sample.
enum class Admission : std::uint8_t {
  kQueued = 0,          ///< in a free slot
  kQueuedOldestDropped, ///< in the slot of the oldest queued sample, which is lost
  kRefused,             ///< fill returned false (the slot went back unused)
  kNoSlot,              ///< every slot is held by producers or the consumer: the sample is lost
};

template <class T>
class SlotQueue {
 public:
  /// `prepare` is called once per slot, e.g. to reserve vector capacity.
  SlotQueue(std::size_t slots, const std::function<void(T&)>& prepare = {})
      : slots_(slots), free_(), queued_() {
    free_.reserve(slots);
    queued_.reserve(slots);
    for (std::size_t i = 0; i < slots; ++i) {
      if (prepare) prepare(slots_[i]);
      free_.push_back(i);
    }
  }

  /// Fills a slot with `fill(T&) -> bool` and queues it when fill returns true. Returns what
  /// fill returned. Called on producer threads; `fill` runs outside the queue's lock.
  template <class Fill>
  bool produce(Fill&& fill) {
    const Admission a = admit(std::forward<Fill>(fill));
    return a == Admission::kQueued || a == Admission::kQueuedOldestDropped;
  }

  /// As produce(), saying what happened. Check a sample before: a slot taken for a sample that
  /// fill then refuses may have cost the oldest queued one.
  template <class Fill>
  Admission admit(Fill&& fill) {
    std::size_t index;
    bool evicted = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (free_.empty()) {
        if (queued_.empty()) {  // every slot is held by producers or the consumer
          ++dropped_;
          return Admission::kNoSlot;
        }
        index = queued_.front();  // drop the oldest queued sample
        queued_.erase(queued_.begin());
        ++dropped_;
        evicted = true;
      } else {
        index = free_.back();
        free_.pop_back();
      }
    }
    const bool keep = fill(slots_[index]);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (keep) {
        queued_.push_back(index);
      } else {
        free_.push_back(index);
      }
    }
    if (keep && notify_) notify_();
    if (!keep) return Admission::kRefused;
    return evicted ? Admission::kQueuedOldestDropped : Admission::kQueued;
  }

  /// The oldest queued slot, or nullptr. The consumer must release() it when done.
  T* take() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (queued_.empty()) return nullptr;
    const std::size_t index = queued_.front();
    queued_.erase(queued_.begin());  // at most a handful of entries: cheaper than a deque
    return &slots_[index];
  }

  void release(T* slot) {
    std::lock_guard<std::mutex> lock(mutex_);
    free_.push_back(static_cast<std::size_t>(slot - slots_.data()));
  }

  std::uint64_t dropped() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }
  std::size_t queued() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return queued_.size();
  }

  /// Called (on the producer thread) after a sample was queued, e.g. to wake the consumer.
  void set_notify(std::function<void()> notify) { notify_ = std::move(notify); }

 private:
  std::vector<T> slots_;
  std::vector<std::size_t> free_;
  std::vector<std::size_t> queued_;
  mutable std::mutex mutex_;
  std::uint64_t dropped_ = 0;
  std::function<void()> notify_;
};

}  // namespace pfsd
