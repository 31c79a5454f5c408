// `pfs replay IN.mcap`: publishes a recording's inputs on pfsd's topics with their original
// spacing (scaled by --rate) and the input QoS, so pfsd runs on a recording as on a vehicle.
// `pfs replay --offline IN.mcap --out OUT.mcap`: runs pfsd's pipeline in this process instead,
// as fast as it goes, and writes the maps (docs/recording.md).
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <thread>

#include "pfsd/cli/cli.hpp"
#include "pfsd/cli/cli_common.hpp"
#include "pfsd/config/daemon_config.hpp"
#include "pfsd/config/yaml_reader.hpp"
#include "pfsd/dds/raw_io.hpp"
#include "pfsd/formats/mcap.hpp"
#include "pfsd/replay/offline_replay.hpp"

namespace pfsd::cli {
namespace {

using Clock = std::chrono::steady_clock;

struct ReplayArgs {
  std::string in;
  double rate = 1.0;
  bool loop = false;
  std::vector<std::string> topics;  // empty: every input topic in the file
  bool offline = false;
  std::string out;
  std::string config;
  DdsCliOptions dds;
};

int run_offline(const ReplayArgs& a) {
  DaemonConfig config;
  if (!a.config.empty()) config = load_daemon_config(a.config);  // ConfigError: exit 2 in main
  const auto t0 = Clock::now();
  const OfflineReplayStats s = replay_offline(a.in, a.out, config, [](double f) {
    std::fprintf(stderr, "\r[pfs replay] %5.1f %%", 100.0 * f);
    std::fflush(stderr);
  });
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  std::fprintf(stderr, "\n");
  std::printf("pfs replay --offline: %.1f s of recording in %.2f s: %llu messages, %llu inputs, "
              "%llu maps, %llu V2V samples, %llu rejected, %llu skipped%s\n",
              s.recording_s, wall, static_cast<unsigned long long>(s.messages),
              static_cast<unsigned long long>(s.inputs), static_cast<unsigned long long>(s.maps),
              static_cast<unsigned long long>(s.v2v),
              static_cast<unsigned long long>(s.rejected_total()),
              static_cast<unsigned long long>(s.skipped),
              s.truncated ? " (the file is truncated: read up to its last complete record)" : "");
  if (s.maps > 0)
    std::printf("  extraction: mean %.2f ms, max %.2f ms a map\n",
                s.extraction_ms_sum / static_cast<double>(s.maps), s.extraction_ms_max);
  for (const auto& [reason, n] : s.rejected)
    std::printf("  rejected %-28s %llu\n", reason.c_str(), static_cast<unsigned long long>(n));
  if (!a.out.empty()) std::printf("  maps written to %s\n", a.out.c_str());
  return kExitOk;
}

int run_dds(const ReplayArgs& a) {
  install_stop_handler();
  mcap::Reader reader(a.in);
  if (reader.truncated())
    std::cerr << "pfs replay: " << reader.truncation() << ": replaying what is complete\n";
  // Channels to publish: known input topics in CDR; the rest is named and skipped.
  std::map<std::uint16_t, const topics::TopicInfo*> publish;
  for (const auto& [id, ch] : reader.channels()) {
    const topics::TopicInfo* t = topics::find(ch.topic);
    const bool wanted = a.topics.empty() ? (t && t->direction == topics::Direction::kInput)
                                         : std::find(a.topics.begin(), a.topics.end(), ch.topic) != a.topics.end();
    if (!wanted) continue;
    if (t == nullptr || ch.message_encoding != "cdr") {
      std::cerr << "pfs replay: skipping channel " << ch.topic << " (" << ch.message_encoding
                << "): not a topic pfsd knows\n";
      continue;
    }
    publish[id] = t;
  }
  if (publish.empty()) {
    std::cerr << "pfs replay: " << a.in << " has no input channel to publish\n";
    return kExitFailure;
  }
  a.dds.load();
  dds::Participant participant(a.dds.participant("pfs_replay"));
  std::map<std::uint16_t, std::unique_ptr<dds::RawWriter>> writers;
  for (const auto& [id, t] : publish) writers[id] = std::make_unique<dds::RawWriter>(participant, *t);
  // Give pfsd a moment to match, as pfs sim --wait does.
  dds::wait_until([&] {
    for (const auto& [id, w] : writers)
      if (w->matched() == 0) return stop_requested();
    return true;
  }, std::chrono::milliseconds(3000));
  // A writer sees the match before the reader's side has finished its own: the first samples
  // would be lost. A moment more, as a recorder on the other end needs.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));

  std::uint64_t sent = 0, refused = 0;
  dds::RawSample sample;
  do {
    std::uint64_t first = 0;
    const auto wall0 = Clock::now();
    auto next_progress = wall0;
    reader.for_each_message(
        [&](const mcap::MessageView& m) {
          if (stop_requested()) return false;
          const auto w = writers.find(m.channel_id);
          if (w == writers.end()) return true;
          if (first == 0) first = m.log_time_ns;
          if (a.rate > 0.0) {
            const auto due = wall0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                                         static_cast<double>(m.log_time_ns - first) * 1e-9 / a.rate));
            while (!stop_requested() && Clock::now() < due)
              std::this_thread::sleep_until(std::min(due, Clock::now() + std::chrono::milliseconds(50)));
          }
          sample.bytes.assign(m.data.begin(), m.data.end());
          w->second->write(sample) ? ++sent : ++refused;
          if (Clock::now() >= next_progress) {
            std::fprintf(stderr, "[pfs replay] %.1f s, %llu samples sent\n",
                         static_cast<double>(m.log_time_ns - first) * 1e-9,
                         static_cast<unsigned long long>(sent));
            next_progress = Clock::now() + std::chrono::seconds(5);
          }
          return true;
        },
        mcap::Order::kLogTime);
  } while (a.loop && !stop_requested());
  std::fprintf(stderr, "[pfs replay] done: %llu samples sent, %llu refused\n",
               static_cast<unsigned long long>(sent), static_cast<unsigned long long>(refused));
  return kExitOk;
}

int run(const ReplayArgs& a) {
  try {
    if (a.offline) return run_offline(a);
    if (!a.out.empty()) {
      std::cerr << "pfs replay: --out needs --offline (over DDS, pfsd writes the maps)\n";
      return kExitConfigError;
    }
    return run_dds(a);
  } catch (const mcap::McapError& e) {
    std::cerr << "pfs replay: " << e.what() << '\n';
    return kExitFailure;
  } catch (const dds::DdsError& e) {
    std::cerr << "pfs replay: DDS: " << e.what() << '\n';
    return kExitFailure;
  }
}

}  // namespace

void add_replay_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<ReplayArgs>();
  CLI::App* sub = app.add_subcommand(
      "replay", "Publish a recording's inputs to pfsd, or run pfsd's pipeline on it offline");
  sub->add_option("in", args->in, "MCAP file (pfs record, pfs convert)")->required()->check(CLI::ExistingFile);
  sub->add_option("--rate", args->rate, "Speed-up over the recorded time; 0 = as fast as possible")
      ->check(CLI::Range(0.0, 1000.0));
  sub->add_flag("--loop", args->loop, "Start again at the end (until Ctrl-C)");
  sub->add_option("--topics", args->topics, "Topics to publish (default: every input topic)")
      ->delimiter(',');
  sub->add_flag("--offline", args->offline, "Run pfsd's pipeline in this process, no DDS");
  sub->add_option("--out", args->out, "With --offline: MCAP file for the maps and V2V samples");
  sub->add_option("--config", args->config, "With --offline: pfsd configuration (default: defaults)")
      ->check(CLI::ExistingFile);
  args->dds.add_to(*sub);
  sub->callback([args, &exit_code] { exit_code = run(*args); });
}

}  // namespace pfsd::cli
