// Health bookkeeping for Status: per-input counters by reject reason, rates, freshness, and
// percentiles of pipeline time and latency over a sliding window.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pfs/mapping/sample_validation.hpp"
#include "pfs/types.hpp"
#include "pfsd/dds/conversions.hpp"

namespace pfsd {

/// Every reason a sample can be dropped for: the structural checks of service/ (RejectReason),
/// core's value checks (pfs::SampleError), a full input queue (no slot at all), a queued
/// sample dropped for a newer one (the pipeline fell behind), a sample of a writer that
/// does not own its single-writer input (WriterOwnership), and bytes that do not deserialise.
class RejectCatalogue {
 public:
  static constexpr std::size_t kServiceReasons = static_cast<std::size_t>(RejectReason::kCount);
  static constexpr std::size_t kCoreReasons = pfs::kSampleErrorCount;
  static constexpr std::size_t kQueueOverflow = kServiceReasons + kCoreReasons;
  static constexpr std::size_t kQueueEvicted = kQueueOverflow + 1;
  static constexpr std::size_t kOtherWriter = kQueueEvicted + 1;
  /// Not a sample of the topic's type at all (bytes that are not its CDR): dropped inside the
  /// middleware's deserialisation (dds::SafeType), so counted by the reader's type, not here.
  static constexpr std::size_t kUndecodable = kOtherWriter + 1;
  static constexpr std::size_t kSize = kUndecodable + 1;

  static std::size_t index(RejectReason r) { return static_cast<std::size_t>(r); }
  static std::size_t index(pfs::SampleError e) {
    return kServiceReasons + static_cast<std::size_t>(e);
  }
  static std::string_view name(std::size_t index);
};

/// Counters of one input topic. Producers (DDS threads) and the pipeline thread update it;
/// the status publisher reads it. All members are atomics: no lock.
class InputHealth {
 public:
  InputHealth(std::string topic, double timeout_s, bool required)
      : topic_(std::move(topic)), timeout_ns_(static_cast<std::int64_t>(timeout_s * 1e9)),
        required_(required) {}

  void received() { received_.fetch_add(1, std::memory_order_relaxed); }
  void accepted(std::int64_t now_ns) {
    accepted_.fetch_add(1, std::memory_order_relaxed);
    last_accepted_ns_.store(now_ns, std::memory_order_relaxed);
  }
  /// A sample whose DDS source timestamp is not plausible (ahead of its arrival or too old):
  /// used, but not for latency.
  void source_clock_off() { source_clock_off_.fetch_add(1, std::memory_order_relaxed); }
  /// Another writer took a single-writer input over.
  void writer_changed() { writer_changes_.fetch_add(1, std::memory_order_relaxed); }
  /// The reader's count of undecodable samples (dds::SafeType counts them on the middleware's
  /// thread; the daemon copies the total here before each Status).
  void set_undecodable(std::uint64_t total) {
    rejected_[RejectCatalogue::kUndecodable].store(total, std::memory_order_relaxed);
  }
  void rejected(std::size_t reason_index) {
    rejected_[std::min(reason_index, RejectCatalogue::kSize - 1)].fetch_add(
        1, std::memory_order_relaxed);
  }

  const std::string& topic() const { return topic_; }
  std::uint64_t received_count() const { return received_.load(); }
  std::uint64_t accepted_count() const { return accepted_.load(); }
  std::uint64_t source_clock_off_count() const { return source_clock_off_.load(); }
  std::uint64_t writer_changes() const { return writer_changes_.load(); }
  std::uint64_t rejected_count(std::size_t reason_index) const {
    return rejected_[reason_index].load();
  }
  std::uint64_t rejected_total() const {
    std::uint64_t n = 0;
    for (const auto& r : rejected_) n += r.load();
    return n;
  }
  /// Seconds since the last accepted sample (infinity when none yet).
  double age_s(std::int64_t now_ns) const;
  /// Silent longer than its timeout. An input that is not required is stale only once it has
  /// been seen (a vehicle without a stereo camera is not degraded).
  bool stale(std::int64_t now_ns) const;
  bool ever_seen() const { return last_accepted_ns_.load() != kNever; }

 private:
  static constexpr std::int64_t kNever = INT64_MIN;
  std::string topic_;
  std::int64_t timeout_ns_;
  bool required_;
  std::atomic<std::uint64_t> received_{0};
  std::atomic<std::uint64_t> accepted_{0};
  std::atomic<std::int64_t> last_accepted_ns_{kNever};
  std::atomic<std::uint64_t> source_clock_off_{0};
  std::atomic<std::uint64_t> writer_changes_{0};
  std::array<std::atomic<std::uint64_t>, RejectCatalogue::kSize> rejected_{};
};

/// Percentiles over the last N values. Not thread-safe: one thread adds and reads.
/// Allocation-free after construction.
class PercentileWindow {
 public:
  explicit PercentileWindow(std::size_t capacity) : values_(capacity), scratch_(capacity) {}
  void add(double v) {
    values_[next_] = v;
    next_ = (next_ + 1) % values_.size();
    count_ = std::min(count_ + 1, values_.size());
  }
  std::size_t count() const { return count_; }
  /// p in [0, 1]; 0 when empty. Nearest-rank.
  double percentile(double p) {
    if (count_ == 0) return 0.0;
    std::copy(values_.begin(), values_.begin() + static_cast<std::ptrdiff_t>(count_),
              scratch_.begin());
    const auto k = static_cast<std::size_t>(std::clamp(p, 0.0, 1.0) * static_cast<double>(count_ - 1) + 0.5);
    std::nth_element(scratch_.begin(), scratch_.begin() + static_cast<std::ptrdiff_t>(k),
                     scratch_.begin() + static_cast<std::ptrdiff_t>(count_));
    return scratch_[k];
  }

 private:
  std::vector<double> values_;
  std::vector<double> scratch_;
  std::size_t next_ = 0;
  std::size_t count_ = 0;
};

/// Events per second over the interval between two reads.
class RateMeter {
 public:
  /// Returns the rate since the previous call, given the current count and time.
  double update(std::uint64_t count, std::int64_t now_ns) {
    double rate = 0.0;
    if (last_ns_ != 0 && now_ns > last_ns_) {
      rate = static_cast<double>(count - last_count_) * 1e9 / static_cast<double>(now_ns - last_ns_);
    }
    last_ns_ = now_ns;
    last_count_ = count;
    return rate;
  }

 private:
  std::int64_t last_ns_ = 0;
  std::uint64_t last_count_ = 0;
};

/// Whether an input arrives as often as it should: its accepted samples per second over windows
/// of at least `window_s`, against `expected_hz`. A camera losing images over the network is
/// then "degraded" while it still delivers some (it never goes stale). The first window starts
/// at the input's first sample, so a sensor that starts late is not judged on time it was off;
/// a sensor that stops is stale (its timeout) before its window ends. Not thread-safe: the
/// status thread updates and reads it.
class ArrivalRateCheck {
 public:
  /// expected_hz 0: never low. min_fraction in [0, 1].
  ArrivalRateCheck(double expected_hz, double min_fraction, double window_s)
      : expected_hz_(expected_hz), min_fraction_(min_fraction),
        window_ns_(static_cast<std::int64_t>(window_s * 1e9)) {}

  /// `count`: samples accepted so far; `now_ns`: a monotonic time; `age_ns`: how long ago the
  /// last of them was accepted. Windows end at the last sample, not at `now_ns`: a sensor that
  /// stops is not "low" on the silence after its last sample (it goes stale instead), and its
  /// last rate stays what it was.
  void update(std::uint64_t count, std::int64_t now_ns, std::int64_t age_ns = 0) {
    if (count == 0) return;
    const std::int64_t end_ns = now_ns - std::max<std::int64_t>(age_ns, 0);
    if (start_ns_ == kNotStarted) {
      start_ns_ = end_ns;
      start_count_ = count;
      return;
    }
    const std::int64_t span = end_ns - start_ns_;
    if (span < window_ns_ || span <= 0) return;
    rate_hz_ = static_cast<double>(count - start_count_) * 1e9 / static_cast<double>(span);
    start_ns_ = end_ns;
    start_count_ = count;
  }
  double expected_hz() const { return expected_hz_; }
  /// The rate of the last complete window (nullopt before the first one ends).
  std::optional<double> rate_hz() const { return rate_hz_; }
  bool low() const {
    return expected_hz_ > 0 && rate_hz_ && *rate_hz_ < min_fraction_ * expected_hz_;
  }

 private:
  static constexpr std::int64_t kNotStarted = INT64_MIN;
  double expected_hz_;
  double min_fraction_;
  std::int64_t window_ns_;
  std::int64_t start_ns_ = kNotStarted;
  std::uint64_t start_count_ = 0;
  std::optional<double> rate_hz_;
};

}  // namespace pfsd
