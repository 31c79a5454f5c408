// Readers and writers of any topic in the topic table as bytes (RawType): what pfs record and
// pfs replay use, so recorded payloads are exactly what travelled.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>

#include "pfsd/dds/dds.hpp"
#include "pfsd/dds/raw_type.hpp"
#include "pfsd/dds/topic_table.hpp"

namespace pfsd::dds {

/// What a raw reader or writer may change from the topic table's settings.
struct RawOptions {
  std::string profile;          ///< "" = the topic's profile for that direction
  std::uint32_t max_bytes = 0;  ///< largest sample kept (RawType); 0 = the type's bound
  /// Writers: the largest sample write() sends (a larger one is refused and counted); 0 = any the
  /// type holds. A participant has one type per topic, so a writer beside a reader that keeps
  /// over-bound samples (max_bytes) has that reader's size: this keeps what it sends to the bound.
  std::uint32_t max_write_bytes = 0;
  ReaderTweaks reader;
  WriterTweaks writer;
};

class RawReader : private fdds::DataReaderListener {
 public:
  using Callback = std::function<void(const RawSample&, const fdds::SampleInfo&)>;
  /// Uses the topic's reader profile; `callback` runs on a Fast DDS thread.
  RawReader(Participant& participant, const topics::TopicInfo& topic, Callback callback,
            const RawOptions& options = {});
  ~RawReader() override;
  RawReader(const RawReader&) = delete;
  RawReader& operator=(const RawReader&) = delete;
  int matched() const { return matched_.load(); }
  std::uint64_t lost() const { return lost_.load(); }
  fdds::DataReader* get() const { return reader_; }

 private:
  void on_data_available(fdds::DataReader* reader) override;
  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& s) override {
    matched_.store(s.current_count);
  }
  void on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& s) override {
    lost_.store(static_cast<std::uint64_t>(s.total_count));
  }
  Participant& participant_;
  Callback callback_;
  fdds::DataReader* reader_ = nullptr;
  RawSample sample_;
  std::atomic<int> matched_{0};
  std::atomic<std::uint64_t> lost_{0};
};

class RawWriter {
 public:
  /// Uses the topic's writer profile (the QoS pfsd's own inputs and outputs are written with).
  RawWriter(Participant& participant, const topics::TopicInfo& topic,
            const RawOptions& options = {});
  ~RawWriter();
  RawWriter(const RawWriter&) = delete;
  RawWriter& operator=(const RawWriter&) = delete;
  /// False when Fast DDS refuses the sample or it is above max_write_bytes (refused()).
  bool write(const RawSample& sample);
  std::uint64_t refused() const { return refused_; }
  int matched() const { return listener_.matched.load(); }
  fdds::DataWriter* get() const { return writer_; }
  bool wait_for_readers(int n, std::chrono::milliseconds timeout) const {
    return wait_until([&] { return matched() >= n; }, timeout);
  }

 private:
  Participant& participant_;
  WriterListener listener_;
  fdds::DataWriter* writer_ = nullptr;
  std::uint32_t max_write_bytes_ = 0;
  std::uint64_t refused_ = 0;
};

}  // namespace pfsd::dds
