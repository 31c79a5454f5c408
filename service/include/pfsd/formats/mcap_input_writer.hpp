// An InputSink that writes what it receives to an MCAP file the way `pfs record` would have
// recorded it from DDS (through the same RecordingWriter): one channel per pfsd topic, message
// encoding "cdr", schemas with the types' IDL. Used by `pfs convert`.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pfsd/formats/input_sink.hpp"
#include "pfsd/formats/mcap.hpp"
#include "pfsd/formats/recording.hpp"

namespace pfsd {

struct McapInputWriterOptions {
  std::string ego_frame = "base_link";  ///< header.frame_id of EgoMotion
  std::string radar_frame = "radar";    ///< header.frame_id of RadarScan
  std::string laser_frame = "laser";    ///< header.frame_id of LaserScan
  mcap::WriterOptions mcap;
};

/// Channels are added on their first message, so a file holds only the topics it has. Log time =
/// the sink's log time, publish time = the message's stamp. A LaserScan's mounting is not in the
/// message (pfsd configures it): the converter reports it. Throws mcap::McapError on I/O
/// failure. Thread-compatible.
class McapInputWriter final : public InputSink {
 public:
  McapInputWriter(const std::string& path, McapInputWriterOptions options = {});
  ~McapInputWriter() override;

  void ego_motion(pfs::StampNs log_time_ns, const pfs::EgoMotion& sample) override;
  void radar(pfs::StampNs log_time_ns, const pfs::RadarScan& scan) override;
  void laser(pfs::StampNs log_time_ns, const pfs::LaserScan& scan) override;

  /// Writes the summary and closes the file (the destructor does too, swallowing errors).
  void close();
  std::uint64_t messages() const { return writer_.statistics().message_count; }

 private:
  McapInputWriterOptions options_;
  RecordingWriter writer_;
  struct Msgs;
  std::unique_ptr<Msgs> msgs_;  ///< reused generated message objects
};

}  // namespace pfsd
