// Socket buffers sized for the largest image (pfsd/dds/socket_buffers.hpp, issue #24), the
// warning where the operating system caps them, and the daemon's configuration of them.
#include "pfsd/dds/socket_buffers.hpp"

#include <gtest/gtest.h>

#include "pfsd/config/daemon_config.hpp"
#include "service/test_files.hpp"

namespace pfsd {
namespace {

TEST(SocketBuffers, HoldTwoFullSizeImagesWithHeadroom) {
  const std::size_t pixels = 1241 * 376;  // KITTI's rectified image
  const std::uint32_t bytes = dds::socket_buffer_for_images(pixels);
  EXPECT_GE(bytes, 2 * pixels * 2 + 2 * 300);  // two serialised images and their headers
  EXPECT_LE(bytes, 3 * pixels * 2);            // not a blanket maximum
  // The operating system's default (212 992) holds not even one such image: the loss of #24.
  EXPECT_GT(pixels * 2, 212992u);
}

TEST(SocketBuffers, AHugeLimitStaysWithinWhatSetsockoptTakes) {
  EXPECT_EQ(dds::socket_buffer_for_images(std::size_t{1} << 40), 2147483647u);
}

TEST(SocketBuffers, ReadsTheCapsAndWarnsWithTheSysctlToSet) {
  testing::TempDir dir;
  dir.write("rmem_max", "212992\n");
  dir.write("wmem_max", "16777216\n");
  const dds::SocketBufferCaps caps = dds::read_socket_buffer_caps(dir.path().string());
  ASSERT_TRUE(caps.rmem_max && caps.wmem_max);
  EXPECT_EQ(*caps.rmem_max, 212992u);
  const auto warnings = dds::socket_buffer_warnings(2100000, caps);
  ASSERT_EQ(warnings.size(), 1u);  // receive only: the send cap allows the request
  EXPECT_NE(warnings[0].find("sysctl -w net.core.rmem_max=2100000"), std::string::npos)
      << warnings[0];
  EXPECT_TRUE(dds::socket_buffer_warnings(212992, caps).empty());
}

TEST(SocketBuffers, UnreadableCapsGiveNoWarning) {
  testing::TempDir dir;  // a container may hide /proc/sys: nothing to say, nothing to refuse
  const dds::SocketBufferCaps caps = dds::read_socket_buffer_caps(dir.path().string());
  EXPECT_FALSE(caps.rmem_max);
  EXPECT_TRUE(dds::socket_buffer_warnings(1u << 30, caps).empty());
}

TEST(SocketBuffers, ConfiguredOrSizedFromTheImageLimit) {
  testing::TempDir dir;
  const DaemonConfig sized =
      load_daemon_config(dir.write("a.yaml", "limits:\n  max_image_pixels: 466616\n"));
  EXPECT_EQ(in_vehicle_socket_buffer_bytes(sized), dds::socket_buffer_for_images(466616));
  const DaemonConfig set = load_daemon_config(
      dir.write("b.yaml", "service:\n  socket_buffer_bytes: 106496\n"));
  EXPECT_EQ(in_vehicle_socket_buffer_bytes(set), 106496u);
  EXPECT_THROW(load_daemon_config(dir.write("c.yaml", "service:\n  socket_buffer_bytes: -1\n")),
               ConfigError);
}

}  // namespace
}  // namespace pfsd
