// `pfs convert carmen|comma2k19 IN OUT.mcap`: a real recording in another format to an MCAP file
// of pfsd's input topics, which `pfs replay` plays through the same pipeline as a live drive.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "pfsd/cli/cli.hpp"
#include "pfsd/formats/carmen.hpp"
#include "pfsd/formats/comma2k19.hpp"
#include "pfsd/formats/mcap_input_writer.hpp"

namespace pfsd::cli {
namespace {

/// Passes everything on and tells stderr how far it got, every 10000 messages.
class ProgressSink final : public InputSink {
 public:
  explicit ProgressSink(InputSink& next) : next_(next) {}
  void ego_motion(pfs::StampNs t, const pfs::EgoMotion& s) override {
    next_.ego_motion(t, s);
    tick();
  }
  void radar(pfs::StampNs t, const pfs::RadarScan& s) override {
    next_.radar(t, s);
    tick();
  }
  void laser(pfs::StampNs t, const pfs::LaserScan& s) override {
    next_.laser(t, s);
    tick();
  }

 private:
  void tick() {
    if (++count_ % 10000 == 0) std::fprintf(stderr, "pfs convert: %zu messages\r", count_);
  }
  InputSink& next_;
  std::size_t count_ = 0;
};

struct ConvertArgs {
  std::string input, output;
  double scan_rate_hz = carmen::Options{}.scan_rate_hz;
  double ego_rate_hz = carmen::Options{}.ego_rate_hz;
  std::string ego_from = "poses";
  bool skip_malformed = false;
  McapInputWriterOptions writer;
};

/// Runs one conversion: bad input is exit 2 naming file and line, a failed write exit 1.
template <class Convert>
int run(const ConvertArgs& a, Convert&& convert) {
  try {
    if (std::filesystem::exists(a.output) && std::filesystem::equivalent(a.output, a.input)) {
      std::cerr << "pfs convert: the output " << a.output << " is the input\n";
      return kExitConfigError;
    }
    McapInputWriter writer(a.output, a.writer);
    ProgressSink progress(writer);
    convert(progress);
    writer.close();
    std::fprintf(stderr, "pfs convert: wrote %llu messages to %s\n",
                 static_cast<unsigned long long>(writer.messages()), a.output.c_str());
    return kExitOk;
  } catch (const InputError& e) {
    std::cerr << "pfs convert: bad input: " << e.what() << '\n';
    std::filesystem::remove(a.output);  // no half file that looks like a recording
    return kExitConfigError;
  } catch (const std::invalid_argument& e) {
    std::cerr << "pfs convert: " << e.what() << '\n';
    std::filesystem::remove(a.output);
    return kExitConfigError;
  } catch (const std::exception& e) {
    std::cerr << "pfs convert: error: " << e.what() << '\n';
    std::filesystem::remove(a.output);
    return kExitFailure;
  }
}

int run_carmen(const ConvertArgs& a) {
  carmen::Options o;
  o.scan_rate_hz = a.scan_rate_hz;
  o.ego_rate_hz = a.ego_rate_hz;
  o.ego_source = a.ego_from == "fields" ? carmen::EgoSource::kFields : carmen::EgoSource::kPoses;
  o.skip_malformed = a.skip_malformed;
  return run(a, [&](InputSink& sink) {
    const carmen::Summary s = carmen::convert(a.input, o, sink);
    std::fprintf(stderr,
                 "pfs convert: %s: %zu lines (%zu ODOM, %zu FLASER, %zu other, %zu malformed "
                 "skipped); %s; %zu scans, %zu ego-motion samples over %.1f s, %.1f m; laser at "
                 "x %.3f y %.3f m yaw %.4f rad on the robot (largest deviation %.4f m)\n",
                 a.input.c_str(), s.lines, s.odom_lines, s.laser_lines, s.other_lines,
                 s.malformed_lines, s.timed ? "timed" : "no time in the log: scans at --scan-rate",
                 s.scans, s.ego_samples, s.duration_s, s.distance_m, s.laser.mounting.x_m,
                 s.laser.mounting.y_m, s.laser.mounting.yaw_rad, s.laser.max_deviation_m);
  });
}

int run_comma2k19(const ConvertArgs& a) {
  return run(a, [&](InputSink& sink) {
    const comma2k19::Summary s = comma2k19::convert(a.input, comma2k19::Options{}, sink);
    std::fprintf(stderr,
                 "pfs convert: %s: %zu radar rows -> %zu scans with %zu tracks (%zu empty "
                 "slots, %zu outside the FOV or range); %zu speed rows -> %zu ego-motion samples "
                 "(%zu outside the IMU's time); IMU vertical axis %c (sign %+.0f, tilt %.1f "
                 "deg); %.1f s\n",
                 a.input.c_str(), s.radar_rows, s.radar_scans, s.radar_tracks, s.tracks_invalid,
                 s.tracks_outside_limits, s.speed_rows, s.ego_samples, s.ego_without_imu,
                 "xyz"[s.imu.vertical_axis], s.imu.up_sign, s.imu.tilt_rad * 180.0 / M_PI,
                 pfs::seconds_between(s.first_stamp_ns, s.last_stamp_ns));
  });
}

}  // namespace

void add_convert_command(CLI::App& app, int& exit_code) {
  CLI::App* sub = app.add_subcommand(
      "convert",
      "Convert a real recording (CARMEN log, comma2k19 segment) into an MCAP file of "
      "pfsd's input topics");
  sub->require_subcommand(1);
  auto args = std::make_shared<ConvertArgs>();

  CLI::App* c = sub->add_subcommand(
      "carmen",
      "CARMEN log (.clf, .log, plain or .gz/.bz2): FLASER -> rt/sensors/laser/scan, "
      "ODOM -> rt/vehicle/ego_motion");
  c->add_option("input", args->input, "CARMEN log")->required()->check(CLI::ExistingFile);
  c->add_option("output", args->output, "MCAP file to write")->required();
  c->add_option("--scan-rate", args->scan_rate_hz,
                "Scans per second for a log without time (all stamps 0)")
      ->check(CLI::Range(0.001, 1000.0))
      ->capture_default_str();
  c->add_option("--ego-rate", args->ego_rate_hz,
                "Ego-motion samples per second between two poses (0 = one per pose)")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  c->add_option("--ego-from", args->ego_from,
                "Ego-motion of a timed log from the ODOM poses or the ODOM tv/rv fields")
      ->check(CLI::IsMember({"poses", "fields"}))
      ->capture_default_str();
  c->add_option("--laser-frame", args->writer.laser_frame, "header.frame_id of the laser scans")
      ->capture_default_str();
  c->add_flag("--skip-malformed", args->skip_malformed,
              "Skip and count malformed ODOM/FLASER lines instead of stopping at the first");
  c->callback([args, &exit_code] { exit_code = run_carmen(*args); });

  CLI::App* k = sub->add_subcommand(
      "comma2k19",
      "comma2k19 segment as CSV files (can_radar, can_speed, imu_*): radar tracks "
      "-> rt/sensors/radar/scan, CAN speed + IMU yaw rate -> rt/vehicle/ego_motion");
  k->add_option("input", args->input, "Directory of the segment's CSV files")
      ->required()
      ->check(CLI::ExistingDirectory);
  k->add_option("output", args->output, "MCAP file to write")->required();
  k->add_option("--radar-frame", args->writer.radar_frame, "header.frame_id of the radar scans")
      ->capture_default_str();
  k->callback([args, &exit_code] { exit_code = run_comma2k19(*args); });
}

}  // namespace pfsd::cli
