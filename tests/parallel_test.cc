#include "mimic/base/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <vector>

namespace mimic {
namespace {

TEST(ParallelRangesTest, CoversEveryIterationOnceWhateverTheSize) {
  for (int n : {0, 1, 7, 100, 4095, 4096, 100001}) {
    std::vector<int> hits(n, 0);
    std::atomic<int> ranges{0};
    ParallelRanges(n, 2048, [&](int begin, int end) {
      ASSERT_LE(0, begin);
      ASSERT_LE(begin, end);
      ASSERT_LE(end, n);
      for (int i = begin; i < end; ++i) ++hits[i];
      ++ranges;
    });
    for (int i = 0; i < n; ++i) ASSERT_EQ(hits[i], 1) << "n " << n << " index " << i;
    EXPECT_LE(ranges.load(), MaxThreads());
    if (n < 4096) {
      EXPECT_LE(ranges.load(), 1) << "short loops run inline";
    }
  }
}

}  // namespace
}  // namespace mimic
