// Where a recording converter puts what it reads: pfsd's core input types, in log-time order.
// `pfs convert` writes them to an MCAP file; tests feed them straight into core.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "pfs/sensor_data.hpp"

namespace pfsd {

/// Receives measurements in non-decreasing log time. `log_time_ns` is when the recording has the
/// message (MCAP's log_time); the message's own stamp_ns is when it was measured, on the same
/// clock. A converter calls the sink from one thread.
class InputSink {
 public:
  virtual ~InputSink() = default;
  virtual void ego_motion(pfs::StampNs log_time_ns, const pfs::EgoMotion& sample) = 0;
  virtual void radar(pfs::StampNs log_time_ns, const pfs::RadarScan& scan) = 0;
  virtual void laser(pfs::StampNs log_time_ns, const pfs::LaserScan& scan) = 0;
};

/// A sink that keeps everything (tests, small recordings).
struct RecordedInputs final : InputSink {
  template <class T>
  struct Logged {
    pfs::StampNs log_time_ns = 0;
    T value;
  };
  std::vector<Logged<pfs::EgoMotion>> ego;
  std::vector<Logged<pfs::RadarScan>> radar_scans;
  std::vector<Logged<pfs::LaserScan>> laser_scans;

  void ego_motion(pfs::StampNs t, const pfs::EgoMotion& s) override { ego.push_back({t, s}); }
  void radar(pfs::StampNs t, const pfs::RadarScan& s) override { radar_scans.push_back({t, s}); }
  void laser(pfs::StampNs t, const pfs::LaserScan& s) override { laser_scans.push_back({t, s}); }
};

/// Bad input in a recording. what() is "<file>:<line>: <reason>" (line 0: the file as a whole).
class InputError : public std::runtime_error {
 public:
  InputError(const std::string& file, std::size_t line, const std::string& reason)
      : std::runtime_error(file + ":" + std::to_string(line) + ": " + reason),
        file_(file),
        line_(line) {}
  const std::string& file() const { return file_; }
  std::size_t line() const { return line_; }

 private:
  std::string file_;
  std::size_t line_;
};

/// Seconds on a recording's clock to nanoseconds. Throws std::out_of_range for a value that is
/// not finite or does not fit (|t| above ~292 years).
pfs::StampNs stamp_ns_from_seconds(double seconds);

}  // namespace pfsd
