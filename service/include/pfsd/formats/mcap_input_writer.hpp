// An InputSink that writes what it receives to an MCAP file the way `pfs record` would have
// recorded it from DDS: one channel per pfsd topic (rt/...), message encoding "cdr", schemas
// named by ROS 2 type with their IDL text ("ros2idl"). Used by `pfs convert`.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pfsd/formats/input_sink.hpp"
#include "pfsd/formats/mcap.hpp"

namespace pfsd {

struct McapInputWriterOptions {
  std::string ego_frame = "base_link";  ///< header.frame_id of EgoMotion
  std::string radar_frame = "radar";    ///< header.frame_id of RadarScan
  std::string laser_frame = "laser";    ///< header.frame_id of LaserScan
  mcap::WriterOptions mcap;
};

/// Channels are added on their first message, so a file holds only the topics it has.
/// Throws mcap::McapError on I/O failure. Thread-compatible.
class McapInputWriter final : public InputSink {
 public:
  McapInputWriter(const std::string& path, McapInputWriterOptions options = {});
  ~McapInputWriter() override;

  void ego_motion(pfs::StampNs log_time_ns, const pfs::EgoMotion& sample) override;
  void radar(pfs::StampNs log_time_ns, const pfs::RadarScan& scan) override;
  void laser(pfs::StampNs log_time_ns, const pfs::LaserScan& scan) override;

  /// Writes the summary and closes the file (the destructor does too, swallowing errors).
  void close();
  std::uint64_t messages() const { return messages_; }

 private:
  struct Topic {
    std::uint16_t channel = 0;
    std::uint32_t sequence = 0;
  };
  std::uint16_t channel_for(Topic& t, const char* topic, const char* type);
  void write(Topic& t, pfs::StampNs log_time_ns, pfs::StampNs stamp_ns);

  McapInputWriterOptions options_;
  mcap::Writer writer_;
  Topic ego_, radar_, laser_;
  std::vector<std::uint8_t> buffer_;
  std::uint64_t messages_ = 0;
  struct Msgs;
  std::unique_ptr<Msgs> msgs_;  ///< reused generated message objects
};

}  // namespace pfsd
