// The counting allocator itself: the controls that prove the hot-path and the huge-count tests'
// zeros and bounds can fail.
#include "support/alloc_counter.h"

#include <gtest/gtest.h>

#include <memory>
#include <thread>
#include <vector>

namespace guff::test {
namespace {

// Keeps the compiler from removing an allocation whose result is unused.
void keep(const void* p) { asm volatile("" : : "g"(p) : "memory"); }

TEST(AllocationCounter, CountsAndRecordsTheLargestAllocation) {
  AllocationCounter counter;
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(counter.largest(), 0u);
  auto small = std::make_unique<char[]>(100);
  keep(small.get());
  auto big = std::make_unique<char[]>(3u << 20);
  keep(big.get());
  auto medium = std::make_unique<char[]>(5000);
  keep(medium.get());
  EXPECT_EQ(counter.count(), 3u);
  EXPECT_EQ(counter.largest(), size_t{3u << 20});
}

TEST(AllocationCounter, NestedCountersEachSeeTheirOwnLargestAndTheOuterSeesAll) {
  AllocationCounter outer;
  auto a = std::make_unique<char[]>(1000);
  keep(a.get());
  {
    AllocationCounter inner;
    EXPECT_EQ(inner.largest(), 0u);
    auto b = std::make_unique<char[]>(200);
    keep(b.get());
    EXPECT_EQ(inner.largest(), 200u);
    EXPECT_EQ(inner.count(), 1u);
  }
  EXPECT_EQ(outer.largest(), 1000u);
  {
    AllocationCounter inner;
    auto c = std::make_unique<char[]>(70000);
    keep(c.get());
    EXPECT_EQ(inner.largest(), 70000u);
  }
  EXPECT_EQ(outer.largest(), 70000u);
  EXPECT_EQ(outer.count(), 3u);
}

TEST(AllocationCounter, CountsOnlyTheCurrentThread) {
  AllocationCounter counter;
  std::vector<int>* other = nullptr;
  {
    std::thread t([&] { other = new std::vector<int>(1u << 20); });
    t.join();
  }
  const size_t largest = counter.largest();
  ASSERT_NE(other, nullptr);
  EXPECT_EQ(other->size(), size_t{1u << 20});
  delete other;
  // std::thread allocates its small state on this thread; the other thread's 4 MiB vector is not ours.
  EXPECT_LT(largest, size_t{1u << 20});
}

}  // namespace
}  // namespace guff::test
