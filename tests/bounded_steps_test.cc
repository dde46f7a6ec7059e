// The lowest curve above a wanted one with bounded steps (bounded_steps.h): the swing lift's
// solver, on small hand-checked cases.
#include "mimic/base/bounded_steps.h"

#include <gtest/gtest.h>

#include <vector>

namespace mimic {
namespace {

// Checks every bound of a result.
void ExpectWithin(const std::vector<double>& x, const std::vector<char>& pinned, const std::vector<double>& lo,
                  const std::vector<double>& hi) {
  for (size_t i = 0; i < x.size(); ++i) {
    if (pinned[i]) {
      EXPECT_DOUBLE_EQ(x[i], 0.0) << i;
    }
    EXPECT_GE(x[i], 0.0) << i;
    if (i > 0) {
      EXPECT_GE(x[i] - x[i - 1], lo[i] - 1e-12) << i;
      EXPECT_LE(x[i] - x[i - 1], hi[i] + 1e-12) << i;
    }
  }
}

TEST(BoundedStepsTest, RisesEarlyEnoughToMeetTheWantAndFallsAfterIt) {
  // Pinned ends, a want of 3 in the middle, steps of at most 1 either way: a tent.
  const std::vector<double> want = {0, 0, 0, 0, 3, 0, 0, 0, 0};
  const std::vector<char> pinned = {1, 0, 0, 0, 0, 0, 0, 0, 1};
  const std::vector<double> lo(9, -1.0), hi(9, 1.0);
  std::vector<double> x;
  ASSERT_TRUE(LowestWithinSteps(want, pinned, lo, hi, &x));
  EXPECT_EQ(x, (std::vector<double>{0, 0, 1, 2, 3, 2, 1, 0, 0}));
  ExpectWithin(x, pinned, lo, hi);
}

TEST(BoundedStepsTest, AWantTooCloseToAPinnedEndIsCutDown) {
  const std::vector<double> want = {0, 5, 5, 0, 0};
  const std::vector<char> pinned = {1, 0, 0, 0, 1};
  const std::vector<double> lo(5, -1.0), hi(5, 2.0);
  std::vector<double> x;
  ASSERT_TRUE(LowestWithinSteps(want, pinned, lo, hi, &x));
  // Up at most 2 a step from the start, down at most 1 a step to the end.
  EXPECT_EQ(x, (std::vector<double>{0, 2, 2, 1, 0}));
  ExpectWithin(x, pinned, lo, hi);
}

TEST(BoundedStepsTest, AForcedStepIsTakenWhereThereIsRoom) {
  // Step into frame 3 must fall by at least 1 (hi = -1): the curve has to be up before it.
  const std::vector<double> want(6, 0.0);
  const std::vector<char> pinned = {1, 0, 0, 0, 0, 1};
  std::vector<double> lo(6, -2.0), hi(6, 2.0);
  hi[3] = -1.0;
  std::vector<double> x;
  ASSERT_TRUE(LowestWithinSteps(want, pinned, lo, hi, &x));
  EXPECT_EQ(x, (std::vector<double>{0, 0, 1, 0, 0, 0}));
  ExpectWithin(x, pinned, lo, hi);
  // A forced rise (lo > 0) the same way.
  lo.assign(6, -2.0);
  hi.assign(6, 2.0);
  lo[2] = 0.5;
  ASSERT_TRUE(LowestWithinSteps(want, pinned, lo, hi, &x));
  EXPECT_EQ(x, (std::vector<double>{0, 0, 0.5, 0, 0, 0}));
}

TEST(BoundedStepsTest, RefusesBoundsThatCannotHoldAndLeavesTheOutputAlone) {
  const std::vector<double> want(4, 0.0);
  const std::vector<char> pinned = {1, 0, 0, 1};
  std::vector<double> x = {7.0};
  // A fall forced right after a pinned zero cannot stay at or above zero.
  std::vector<double> lo(4, -1.0), hi(4, 1.0);
  hi[1] = -0.5;
  EXPECT_FALSE(LowestWithinSteps(want, pinned, lo, hi, &x));
  // Crossed bounds.
  hi.assign(4, 1.0);
  lo[2] = 2.0;
  EXPECT_FALSE(LowestWithinSteps(want, pinned, lo, hi, &x));
  EXPECT_EQ(x, std::vector<double>{7.0});
}

TEST(BoundedStepsTest, NothingPinnedMeetsTheWantWherever) {
  const std::vector<double> want = {4, 0, 0, 0};
  const std::vector<char> pinned(4, 0);
  const std::vector<double> lo(4, -1.0), hi(4, 1.0);
  std::vector<double> x;
  ASSERT_TRUE(LowestWithinSteps(want, pinned, lo, hi, &x));
  EXPECT_EQ(x, (std::vector<double>{4, 3, 2, 1}));
}

}  // namespace
}  // namespace mimic
