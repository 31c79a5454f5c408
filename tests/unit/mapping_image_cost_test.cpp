// What one disparity image may cost in memory (issue #18, defect 9). The stereo model keeps
// grow-only per-column and per-row buffers; a 4 000 000 x 1 image, within max_image_pixels,
// grew them to width (52 bytes a column) and RSS went from 31 to 253 MB for good. Global
// operator new is replaced in this executable and counts bytes around one insertion.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "pfs/mapping/grid_mapper.hpp"

namespace {
std::atomic<long long> g_bytes{0};
}

// The replacements pair malloc with free; GCC's heuristic cannot see that and warns.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t n) {
  g_bytes.fetch_add(static_cast<long long>(n), std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return ::operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  g_bytes.fetch_add(static_cast<long long>(n), std::memory_order_relaxed);
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return ::operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace pfs {
namespace {

constexpr StampNs kMs = 1'000'000;

// A valid image of w x h pixels, all at 10 m of disparity.
DisparityImage image(std::uint32_t w, std::uint32_t h) {
  DisparityImage img;
  img.width = w;
  img.height = h;
  img.fx_px = img.fy_px = 800.0;
  img.cx_px = 0.5 * w;
  img.cy_px = 0.5 * h;
  img.baseline_m = 0.3;
  img.mounting = {1.5, 0.0, 1.4, 0.0, 0.0, 0.0};
  img.data.assign(static_cast<std::size_t>(w) * h, 0);
  img.stamp_ns = 50 * kMs;
  return img;
}

class ImageCost : public ::testing::Test {
 protected:
  ImageCost() : mapper_(GridMapperOptions{}) {
    EgoMotion e;
    e.speed_mps = 1.0;
    for (int i = 0; i <= 10; ++i) {
      e.stamp_ns = i * 10 * kMs;
      EXPECT_EQ(mapper_.add_ego_motion(e), SampleError::kNone);
    }
  }
  /// Bytes allocated by one insertion, and its result.
  long long insert(const DisparityImage& img, SampleError& error) {
    const long long before = g_bytes.load();
    error = mapper_.insert_disparity(img).error;
    return g_bytes.load() - before;
  }
  GridMapper mapper_;
};

TEST_F(ImageCost, AWideImageOfOneRowIsRefusedBeforeItGrowsTheModel) {
  const DisparityImage wide = image(4'000'000, 1);  // 4e6 pixels: within max_image_pixels
  SampleError e = SampleError::kNone;
  const long long bytes = insert(wide, e);
  EXPECT_EQ(e, SampleError::kImageTooLarge);
  EXPECT_LT(bytes, 1'000'000) << "bytes allocated by one 4 000 000 x 1 image";
  std::printf("4000000 x 1 image: %lld bytes allocated by the insertion\n", bytes);
}

TEST_F(ImageCost, ATallImageOfOneColumnIsRefusedToo) {
  const DisparityImage tall = image(1, 4'000'000);
  SampleError e = SampleError::kNone;
  const long long bytes = insert(tall, e);
  EXPECT_EQ(e, SampleError::kImageTooLarge);
  EXPECT_LT(bytes, 1'000'000) << "bytes allocated by one 1 x 4 000 000 image";
}

TEST_F(ImageCost, TheWidestAllowedImageCostsUnderAMegabyteOfModelBuffers) {
  const SampleLimits limits;
  const DisparityImage widest = image(limits.max_image_width, 16);
  SampleError e = SampleError::kImageTooLarge;
  const long long bytes = insert(widest, e);
  EXPECT_EQ(e, SampleError::kNone);
  EXPECT_LT(bytes, 1'000'000) << "bytes allocated by one " << limits.max_image_width
                              << "-column image";
  std::printf("%u x 16 image: %lld bytes allocated by the insertion\n", limits.max_image_width,
              bytes);
}

TEST(ImageSize, LimitsAreWidthHeightAndPixels) {
  SampleLimits l;
  l.max_image_width = 100;
  l.max_image_height = 50;
  l.max_image_pixels = 4000;
  EXPECT_EQ(validate_image_size(100, 40, l), SampleError::kNone);
  EXPECT_EQ(validate_image_size(101, 1, l), SampleError::kImageTooLarge);
  EXPECT_EQ(validate_image_size(1, 51, l), SampleError::kImageTooLarge);
  EXPECT_EQ(validate_image_size(100, 41, l), SampleError::kImageTooLarge);  // 4100 pixels
  EXPECT_EQ(validate_image_size(0, 10, l), SampleError::kEmptyImage);
  l.max_image_width = 0;
  EXPECT_THROW(l.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace pfs
