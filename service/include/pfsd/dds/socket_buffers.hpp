// UDP socket buffers of the in-vehicle participant. A disparity image is hundreds of RTPS
// fragments sent in one burst; with the operating system's default receive buffer (212 992
// bytes on Debian) most of a 1241 x 376 image overflowed it and, best effort, the whole image
// was lost (issue #24: 3 of 100 arrived from a Cyclone DDS publisher). Linux grants a request
// only up to net.core.rmem_max / wmem_max, silently: pfsd says at start what to set.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace pfsd::dds {

/// Images a receive buffer sized by socket_buffer_for_images holds: one being read while the
/// next one's fragments arrive.
inline constexpr std::size_t kImagesPerSocketBuffer = 2;
/// A serialised DisparityImage is 2 bytes a pixel plus a header of under 300 bytes; RTPS adds
/// about 40 bytes a fragment (64 kB fragments) and the kernel its own per-datagram overhead:
/// an eighth on top covers both with room to spare.
inline constexpr std::size_t kBytesPerPixel = 2;

/// Bytes of the socket buffers asked for when the configuration names none: room for
/// kImagesPerSocketBuffer images of max_image_pixels, capped to what an int holds (setsockopt).
std::uint32_t socket_buffer_for_images(std::size_t max_image_pixels);

/// The operating system's caps on socket buffer requests (net.core.rmem_max and wmem_max), where
/// they can be read.
struct SocketBufferCaps {
  std::optional<std::uint64_t> rmem_max;
  std::optional<std::uint64_t> wmem_max;
};
/// Reads rmem_max and wmem_max from `dir` (the real one: /proc/sys/net/core).
SocketBufferCaps read_socket_buffer_caps(const std::string& dir = "/proc/sys/net/core");

/// The warnings for a participant that asks for `wanted_bytes` of receive and send buffer: one
/// per cap below it, each saying what it costs and the sysctl that lifts it. Empty when the caps
/// allow the request or cannot be read.
std::vector<std::string> socket_buffer_warnings(std::uint32_t wanted_bytes,
                                                const SocketBufferCaps& caps);

}  // namespace pfsd::dds
