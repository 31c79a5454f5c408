// Once warmed up on a grid size, Extractor::extract() performs no heap allocation. This test
// executable replaces the global operator new to count allocations.
#include <gtest/gtest.h>

#include "extract_test_grids.hpp"
#include "pfs/extract/extractor.hpp"
#include "support/alloc_counter.hpp"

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
  const long long before = pfs_test::allocation_count();
  for (int k = 0; k < 5; ++k) {
    const ExtractionResult& r = ex.extract(city.view(), Pose2{0.1 * k, -10.0, M_PI / 2},
                                           Pose2{0.0, 0.0, 0.0});
    ASSERT_TRUE(r.segment_found);
    ASSERT_FALSE(r.map.primitives.empty());
  }
  const ExtractionResult& r = ex.extract(blocked.view(), Pose2{0.0, -12.5, M_PI / 2});
  EXPECT_FALSE(r.segment_found);
  ex.extract(city.view(), ego);  // back from an empty frame
  const long long after = pfs_test::allocation_count();
  EXPECT_EQ(after - before, 0) << "allocations during warmed-up extraction";
  // A change of the number of control points (pfsd's V2V rate control) re-sizes only the fit's
  // buffers, once; the frames after it allocate nothing again.
  ex.set_control_points(54);
  ex.extract(city.view(), ego);
  const long long changed = pfs_test::allocation_count();
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(ex.extract(city.view(), ego).segment_found);
  EXPECT_EQ(pfs_test::allocation_count() - changed, 0) << "allocations after a control-point change";
}

// keep_out_of_unknown makes every unknown-backed edge a hard check: the check buffer is sized
// for all edges of the grid, so the frames still allocate nothing (issue #19).
TEST(ExtractAlloc, NoAllocationPerFrameKeptOutOfUnknown) {
  TestGrid city = testgrids::city_grid();
  city.noise(0.05, 3);  // random probabilities: many unknown-backed edges (and the blocks' rims)
  ExtractorOptions o;
  o.keep_out_of_unknown = true;
  Extractor ex(o);
  const Pose2 ego{0.0, -10.0, M_PI / 2};
  ex.extract(city.view(), ego);
  ex.extract(city.view(), ego);
  const long long before = pfs_test::allocation_count();
  for (int k = 0; k < 5; ++k)
    ASSERT_TRUE(ex.extract(city.view(), Pose2{0.1 * k, -10.0, M_PI / 2}, Pose2{}).segment_found);
  EXPECT_EQ(pfs_test::allocation_count() - before, 0) << "allocations during warmed-up extraction";
}

TEST(ExtractAlloc, CounterSeesAllocations) {
  const long long before = pfs_test::allocation_count();
  auto* v = new std::vector<int>(100);
  delete v;
  EXPECT_GE(pfs_test::allocation_count() - before, 2);  // the counter works
}

}  // namespace
}  // namespace pfs
