#include "pfsd/dds/socket_buffers.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <limits>

namespace pfsd::dds {

namespace {

std::optional<std::uint64_t> read_number(const std::string& path) {
  std::ifstream in(path);
  std::uint64_t v = 0;
  if (!(in >> v)) return std::nullopt;
  return v;
}

std::string warning(const char* key, std::uint64_t cap, std::uint32_t wanted, const char* what) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "socket %s buffer: pfsd asks for %u bytes but %s is %llu, which caps it: large "
                "images (disparity) may be lost whole without a trace in DDS; set "
                "`sysctl -w %s=%u` (persistently: the shipped systemd/pfsd-sysctl.conf in "
                "/etc/sysctl.d/, docs/deployment.md)",
                what, static_cast<unsigned>(wanted), key, static_cast<unsigned long long>(cap),
                key, static_cast<unsigned>(wanted));
  return buf;
}

}  // namespace

std::uint32_t socket_buffer_for_images(std::size_t max_image_pixels) {
  const std::uint64_t image = static_cast<std::uint64_t>(max_image_pixels) * kBytesPerPixel;
  const std::uint64_t bytes = kImagesPerSocketBuffer * (image + image / 8);
  return static_cast<std::uint32_t>(
      std::min<std::uint64_t>(bytes, std::numeric_limits<int>::max()));
}

SocketBufferCaps read_socket_buffer_caps(const std::string& dir) {
  return {read_number(dir + "/rmem_max"), read_number(dir + "/wmem_max")};
}

std::vector<std::string> socket_buffer_warnings(std::uint32_t wanted_bytes,
                                                const SocketBufferCaps& caps) {
  std::vector<std::string> out;
  if (caps.rmem_max && *caps.rmem_max < wanted_bytes)
    out.push_back(warning("net.core.rmem_max", *caps.rmem_max, wanted_bytes, "receive"));
  if (caps.wmem_max && *caps.wmem_max < wanted_bytes)
    out.push_back(warning("net.core.wmem_max", *caps.wmem_max, wanted_bytes, "send"));
  return out;
}

}  // namespace pfsd::dds
