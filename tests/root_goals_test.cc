// Root goals: the root translates so the effector point lands on the location at the key
// frames, blends between them and eases out over one second beyond them.
#include "stages/root_goals.h"

#include <gtest/gtest.h>

#include "mimic/retarget/transfer.h"
#include "support/mapping_fixtures.h"

namespace mimic {
namespace {

using Eigen::Vector3d;
using mapping_fixtures::kMetreTol;

class RootGoalsTest : public mapping_fixtures::DrinkOnChildTest {
 protected:
  PlannedGoal RootGoal(int frame, const Vector3d& shift) {
    PlannedGoal pg;
    pg.goal.effector = 0;
    pg.goal.frame = frame;
    pg.goal.effector_offset_ls = Vector3d(0.0, 0.05, 0.0);
    LoadFrame(mapped, frame, &pose, c.child);
    pg.goal.location_ms = PointOnJoint(pose, 0, pg.goal.effector_offset_ls) + shift;
    pg.solver = GoalSolver::kRoot;
    return pg;
  }
  Vector3d RootAt(const Motion& m, int f) {
    LoadFrame(m, f, &pose, c.child);
    return pose.positions_ms[0];
  }
};

TEST_F(RootGoalsTest, MeetsKeysBlendsAndEasesOut) {
  const double fps = c.clip.motion.fps;
  const int a = 200, b = 300;
  ASSERT_LT(b + static_cast<int>(fps) + 1, c.clip.motion.num_frames);
  const std::vector<PlannedGoal> plan = {RootGoal(a, Vector3d(0.0, 0.0, -0.08)),
                                         RootGoal(b, Vector3d(0.1, 0.0, -0.04))};
  GoalFrames frames;
  IndexGoalFrames(plan, nullptr, &frames);
  ASSERT_EQ(frames.size(), 2u);
  Motion m = mapped;
  std::vector<std::string> warnings;
  ApplyRootGoals({c.child, c.clip.motion, plan, frames}, &m, &pose, &warnings);
  EXPECT_TRUE(warnings.empty());
  for (const PlannedGoal& pg : plan) {
    LoadFrame(m, pg.goal.frame, &pose, c.child);
    EXPECT_LE((PointOnJoint(pose, 0, pg.goal.effector_offset_ls) - pg.goal.location_ms).norm(), kMetreTol)
        << pg.goal.frame;
  }
  // Between the keys the offset is a blend of theirs; a second beyond them nothing is left.
  const Vector3d mid = RootAt(m, (a + b) / 2) - RootAt(mapped, (a + b) / 2);
  EXPECT_GE(mid.x(), -1e-9);
  EXPECT_LE(mid.x(), 0.1 + 1e-9);
  EXPECT_LE(mid.z(), -0.04 + 1e-9);
  EXPECT_GE(mid.z(), -0.08 - 1e-9);
  EXPECT_LT((RootAt(m, b + static_cast<int>(fps)) - RootAt(mapped, b + static_cast<int>(fps))).norm(), 1e-9);
  EXPECT_LT((RootAt(m, a - static_cast<int>(fps)) - RootAt(mapped, a - static_cast<int>(fps))).norm(), 1e-9);
  // Only the root's translations change.
  for (int f = 0; f < m.num_frames; f += 37) {
    for (int j = 1; j < m.num_joints; ++j) EXPECT_EQ(m.translation(f, j), mapped.translation(f, j));
  }
}

TEST_F(RootGoalsTest, SeveralAtOneFrameTheLastWins) {
  const std::vector<PlannedGoal> plan = {RootGoal(250, Vector3d(0.0, 0.0, -0.1)),
                                         RootGoal(250, Vector3d(0.0, 0.0, -0.02))};
  GoalFrames frames;
  IndexGoalFrames(plan, nullptr, &frames);
  Motion m = mapped;
  std::vector<std::string> warnings;
  ApplyRootGoals({c.child, c.clip.motion, plan, frames}, &m, &pose, &warnings);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "several root goals at frame 250; the last wins");
  LoadFrame(m, 250, &pose, c.child);
  EXPECT_LE((PointOnJoint(pose, 0, plan[1].goal.effector_offset_ls) - plan[1].goal.location_ms).norm(), kMetreTol);
}

TEST_F(RootGoalsTest, NoRootGoalsLeaveTheMotion) {
  Motion m = mapped;
  std::vector<std::string> warnings;
  ApplyRootGoals({c.child, c.clip.motion, {}, {}}, &m, &pose, &warnings);
  EXPECT_EQ(m.translations, mapped.translations);
}

}  // namespace
}  // namespace mimic
