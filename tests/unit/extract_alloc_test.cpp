// Once warmed up on a grid size, Extractor::extract() performs no heap allocation. This test
// executable replaces the global operator new to count allocations.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "extract_test_grids.hpp"
#include "pfs/extract/extractor.hpp"

namespace {
std::atomic<long long> g_allocations{0};
}

// The replacements pair malloc with free on purpose; GCC cannot see that through new/delete.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace pfs {
namespace {

using testgrids::TestGrid;

TEST(ExtractAlloc, NoAllocationPerFrameOnceWarmedUp) {
  const TestGrid city = testgrids::city_grid();
  TestGrid blocked = testgrids::city_grid();
  blocked.rect(-2, -12, 2, -11.5, testgrids::kOcc);  // a wall right ahead: no segment
  ExtractorOptions o;  // defaults: tracking on
  Extractor ex(o);
  const Pose2 ego{0.0, -10.0, M_PI / 2};
  ex.extract(city.view(), ego);  // warm-up sizes every buffer
  ex.extract(city.view(), ego);
  const long long before = g_allocations.load();
  for (int k = 0; k < 5; ++k) {
    const ExtractionResult& r = ex.extract(city.view(), Pose2{0.1 * k, -10.0, M_PI / 2},
                                           Pose2{0.0, 0.0, 0.0});
    ASSERT_TRUE(r.segment_found);
    ASSERT_FALSE(r.map.primitives.empty());
  }
  const ExtractionResult& r = ex.extract(blocked.view(), Pose2{0.0, -12.5, M_PI / 2});
  EXPECT_FALSE(r.segment_found);
  ex.extract(city.view(), ego);  // back from an empty frame
  const long long after = g_allocations.load();
  EXPECT_EQ(after - before, 0) << "allocations during warmed-up extraction";
  // A change of the number of control points (pfsd's V2V rate control) re-sizes only the fit's
  // buffers, once; the frames after it allocate nothing again.
  ex.set_control_points(54);
  ex.extract(city.view(), ego);
  const long long changed = g_allocations.load();
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(ex.extract(city.view(), ego).segment_found);
  EXPECT_EQ(g_allocations.load() - changed, 0) << "allocations after a control-point change";
}

TEST(ExtractAlloc, CounterSeesAllocations) {
  const long long before = g_allocations.load();
  auto* v = new std::vector<int>(100);
  delete v;
  EXPECT_GE(g_allocations.load() - before, 2);  // the counter works
}

}  // namespace
}  // namespace pfs
