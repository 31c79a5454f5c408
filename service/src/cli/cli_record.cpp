// `pfs record OUT.mcap`: subscribes to pfsd's topics (all inputs and outputs by default) and
// writes what arrives, byte for byte, into an MCAP file (docs/recording.md). SIGINT or SIGTERM
// finish the file; a killed recorder leaves every chunk it closed readable (one a second).
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>

#include "pfsd/cli/cli.hpp"
#include "pfsd/cli/cli_common.hpp"
#include "pfsd/dds/raw_io.hpp"
#include "pfsd/dds/topics.hpp"
#include "pfsd/formats/recording.hpp"

namespace pfsd::cli {
namespace {

using Clock = std::chrono::steady_clock;

struct RecordArgs {
  std::string out;
  std::vector<std::string> topics;  // empty: every topic
  double duration_s = 0.0;          // 0: until a signal
  int v2v_domain = -1;              // -1: V2V not recorded
  DdsCliOptions dds;
};

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::int64_t to_ns(const eprosima::fastrtps::rtps::Time_t& t) {
  return static_cast<std::int64_t>(t.seconds()) * 1'000'000'000 + t.nanosec();
}

int run(const RecordArgs& a) {
  install_stop_handler();
  std::vector<const topics::TopicInfo*> chosen;
  if (a.topics.empty()) {
    for (const auto& t : topics::all())
      if (t.domain == topics::Domain::kVehicle || a.v2v_domain >= 0) chosen.push_back(&t);
  } else {
    for (const auto& name : a.topics) {
      const topics::TopicInfo* t = topics::find(name);
      if (t == nullptr) {
        std::cerr << "pfs record: unknown topic " << name << " (known:";
        for (const auto& k : topics::all()) std::cerr << ' ' << k.topic;
        std::cerr << ")\n";
        return kExitConfigError;
      }
      if (t->domain == topics::Domain::kV2v && a.v2v_domain < 0) {
        std::cerr << "pfs record: " << name << " is on the V2V domain: give --v2v-domain N\n";
        return kExitConfigError;
      }
      chosen.push_back(t);
    }
  }

  std::unique_ptr<RecordingWriter> out;
  try {
    out = std::make_unique<RecordingWriter>(a.out);
  } catch (const std::exception& e) {
    std::cerr << "pfs record: " << e.what() << '\n';
    return kExitFailure;
  }
  std::mutex mutex;  // DDS threads of several readers write into the one file
  struct Count {
    std::atomic<std::uint64_t> n{0};
  };
  std::vector<std::unique_ptr<Count>> counts;
  std::vector<std::uint16_t> channel_ids;
  for (const auto* t : chosen) {
    counts.push_back(std::make_unique<Count>());
    channel_ids.push_back(out->channel(t->topic, t->ros_type));
  }

  std::unique_ptr<dds::Participant> vehicle, v2v;
  std::vector<std::unique_ptr<dds::RawReader>> readers;
  try {
    a.dds.load();
    vehicle = std::make_unique<dds::Participant>(a.dds.participant("pfs_record"));
    if (a.v2v_domain >= 0) {
      dds::ParticipantOptions vo = a.dds.participant("pfs_record.v2v");
      vo.domain_id = a.v2v_domain;
      vo.profile = profiles::kV2vParticipant;
      if (vo.transport == dds::Transport::kProfile) vo.transport = dds::Transport::kUdpOnly;
      v2v = std::make_unique<dds::Participant>(vo);
    }
    for (std::size_t i = 0; i < chosen.size(); ++i) {
      const topics::TopicInfo& t = *chosen[i];
      dds::Participant& p = t.domain == topics::Domain::kV2v ? *v2v : *vehicle;
      const std::uint16_t channel = channel_ids[i];
      Count* count = counts[i].get();
      RecordingWriter* w = out.get();
      readers.push_back(std::make_unique<dds::RawReader>(
          p, t, [&mutex, w, channel, count](const dds::RawSample& s, const dds::fdds::SampleInfo& info) {
            const std::int64_t log = now_ns();
            std::lock_guard<std::mutex> lock(mutex);
            w->write(channel, static_cast<std::uint64_t>(log),
                     static_cast<std::uint64_t>(std::max<std::int64_t>(0, to_ns(info.source_timestamp))),
                     s.bytes);
            count->n.fetch_add(1, std::memory_order_relaxed);
          }));
    }
  } catch (const std::exception& e) {
    std::cerr << "pfs record: DDS: " << e.what() << '\n';
    return kExitFailure;
  }
  std::cerr << "pfs record: recording " << chosen.size() << " topics into " << a.out
            << " (Ctrl-C to finish)\n";
  const auto start = Clock::now();
  auto next_flush = start + std::chrono::seconds(1);
  const auto progress = [&] {
    std::ostringstream line;
    line << "[pfs record] " << std::chrono::duration_cast<std::chrono::seconds>(Clock::now() - start).count() << " s:";
    for (std::size_t i = 0; i < chosen.size(); ++i) line << ' ' << chosen[i]->topic << ' ' << counts[i]->n.load();
    std::cerr << line.str() << '\n';
  };
  while (!stop_requested()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const auto now = Clock::now();
    if (a.duration_s > 0.0 && now - start >= std::chrono::duration<double>(a.duration_s)) break;
    if (now >= next_flush) {
      // A chunk a second at most: a killed recorder loses no more than that.
      std::lock_guard<std::mutex> lock(mutex);
      out->flush();
      next_flush = now + std::chrono::seconds(1);
      if (std::chrono::duration_cast<std::chrono::seconds>(now - start).count() % 5 == 0) progress();
    }
  }
  readers.clear();  // no callback after this
  progress();
  try {
    std::lock_guard<std::mutex> lock(mutex);
    out->close();
  } catch (const std::exception& e) {
    std::cerr << "pfs record: " << e.what() << '\n';
    return kExitFailure;
  }
  std::cerr << "pfs record: " << out->statistics().message_count << " messages in "
            << out->statistics().chunk_count << " chunks written to " << a.out << '\n';
  return kExitOk;
}

}  // namespace

void add_record_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<RecordArgs>();
  CLI::App* sub = app.add_subcommand(
      "record", "Record pfsd's topics (inputs and outputs) into an MCAP file, byte for byte");
  sub->add_option("out", args->out, "MCAP file to write")->required();
  sub->add_option("--topics", args->topics, "Topics to record (default: every topic)")
      ->delimiter(',');
  sub->add_option("--duration", args->duration_s, "Seconds to record (default: until Ctrl-C)")
      ->check(CLI::Range(0.0, 1e7));
  sub->add_option("--v2v-domain", args->v2v_domain,
                  "Also record rt/pfs/v2v on this DDS domain (pfsd's v2v.domain_id)")
      ->check(CLI::Range(0, 232));
  args->dds.add_to(*sub);
  sub->callback([args, &exit_code] { exit_code = run(*args); });
}

}  // namespace pfsd::cli
