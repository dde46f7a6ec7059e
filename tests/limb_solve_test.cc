// Limb solving and interpolation of goals: the two passes, the spine assist, the warnings.
#include "stages/limb_solve.h"

#include <gtest/gtest.h>

#include "mimic/retarget/transfer.h"
#include "support/mapping_fixtures.h"

namespace mimic {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using mapping_fixtures::kMetreTol;

class LimbSolveTest : public mapping_fixtures::DrinkOnChildTest {
 protected:
  void SetUp() override {
    DrinkOnChildTest::SetUp();
    if (HasFatalFailure()) return;
    rig = LimbRig{&c.child, &c.child_map, &chains, &setup.source_of_target, &c.clip.motion, Vector3d(0.0, -1.0, 0.0)};
    work.pose = &pose;
    work.dls = &dls;
    work.interpolate = &interpolate;
  }
  // The mapped hand point at `frame` moved by `shift`, held over [frame - 5, frame + 5].
  EffectorGoal HandGoal(Role hand, int frame, const Vector3d& shift) {
    EffectorGoal g;
    g.effector = c.child_map[hand];
    g.frame = frame;
    g.hold_start = frame - 5;
    g.hold_end = frame + 5;
    LoadFrame(mapped, frame, &pose, c.child);
    g.location_ms = pose.positions_ms[g.effector] + shift;
    return g;
  }
  double ErrorAt(const Motion& m, const EffectorGoal& g, int f) {
    LoadFrame(m, f, &pose, c.child);
    return (PointOnJoint(pose, g.effector, g.effector_offset_ls) -
            GoalLocation(g, pose.positions_ms.data(), pose.rotations_ms.data()))
        .norm();
  }
  Status Plan(const std::vector<EffectorGoal>& goals, std::vector<PlannedGoal>* plan, GoalFrames* frames) {
    std::vector<std::string> warnings;
    PlanGoals({c.child, c.child_map, chains, 0.7}, goals, plan, &warnings);
    IndexGoalFrames(*plan, frames, nullptr);
    AssignPasses(c.child, chains, plan);
    return Status::Ok();
  }
  DlsScratch dls;
  InterpolateScratch interpolate;
  LimbRig rig;
  LimbScratch work;
  LimbSolveSettings settings;
};

TEST_F(LimbSolveTest, HeldGoalsAreMetAndOtherChainsKeepTheMappedAngles) {
  const std::vector<EffectorGoal> goals = {HandGoal(Role::kLeftHand, 200, Vector3d(0.05, -0.03, 0.02))};
  std::vector<PlannedGoal> plan;
  GoalFrames frames;
  ASSERT_TRUE(Plan(goals, &plan, &frames).ok());
  Motion m = mapped;
  ChainAnchors anchors;
  std::vector<std::string> warnings;
  ASSERT_TRUE(SolveLimbs(rig, settings, frames, {&plan, &m, &anchors, &work, &warnings}).ok());
  EXPECT_TRUE(warnings.empty());
  for (int f = goals[0].first(); f <= goals[0].last(); ++f) EXPECT_LE(ErrorAt(m, goals[0], f), kMetreTol) << f;
  EXPECT_LE(plan[0].report.remaining_m, kMetreTol);
  const std::vector<int>& arm = anchors[static_cast<int>(ChainKind::kLeftArm)];
  EXPECT_EQ(arm.size(), 11u);
  EXPECT_TRUE(anchors[static_cast<int>(ChainKind::kRightArm)].empty());
  const int other = c.child_map[Role::kRightForearm];
  for (int f = 0; f < m.num_frames; f += 13)
    EXPECT_EQ(m.rotation(f, other).coeffs(), mapped.rotation(f, other).coeffs());
}

TEST_F(LimbSolveTest, ARelativeGoalOnTheOtherConstrainedHandIsSolvedOnItsFinalMotion) {
  EffectorGoal left = HandGoal(Role::kLeftHand, 300, Vector3d(0.0, -0.1, 0.05));
  EffectorGoal right = HandGoal(Role::kRightHand, 300, Vector3d::Zero());
  right.kind = GoalLocationKind::kRelative;
  right.relative_joint = left.effector;
  right.relative_offset_ls = Vector3d(0.0, 0.06, 0.0);
  std::vector<PlannedGoal> plan;
  GoalFrames frames;
  ASSERT_TRUE(Plan({left, right}, &plan, &frames).ok());
  ASSERT_EQ(plan[1].pass, 1);
  Motion m = mapped;
  ChainAnchors anchors;
  std::vector<std::string> warnings;
  ASSERT_TRUE(SolveLimbs(rig, settings, frames, {&plan, &m, &anchors, &work, &warnings}).ok());
  for (int f = left.first(); f <= left.last(); ++f) {
    EXPECT_LE(ErrorAt(m, left, f), kMetreTol) << f;
    EXPECT_LE(ErrorAt(m, right, f), kMetreTol) << f;
  }
}

TEST_F(LimbSolveTest, TwoGoalsOnOneLimbAtAFrameWarn) {
  std::vector<PlannedGoal> plan;
  GoalFrames frames;
  ASSERT_TRUE(
      Plan({HandGoal(Role::kLeftHand, 200, Vector3d(0.02, 0, 0)), HandGoal(Role::kLeftHand, 205, Vector3d(0, 0.02, 0))},
           &plan, &frames)
          .ok());
  Motion m = mapped;
  ChainAnchors anchors;
  std::vector<std::string> warnings;
  ASSERT_TRUE(SolveLimbs(rig, settings, frames, {&plan, &m, &anchors, &work, &warnings}).ok());
  // Frames 200..205 hold both goals: one warning each, naming the later goal.
  ASSERT_EQ(warnings.size(), 6u);
  EXPECT_EQ(warnings[0], "goal 1: another goal drives the same limb at frame 200; the later one wins");
}

TEST_F(LimbSolveTest, SpineBendsWhenTheArmCannotReachAndIsKeptByTheLimbs) {
  std::vector<Vector3d> heads;
  std::vector<Quaterniond> rests;
  RestPose(c.child, &heads, &rests);
  const int f = 250;
  LoadFrame(mapped, f, &pose, c.child);
  const Limb arm = LimbOf(c.child, c.child_map, c.child_map[Role::kLeftHand]);
  const Vector3d shoulder = pose.positions_ms[arm.upper];
  const Vector3d out = (pose.positions_ms[arm.end] - shoulder).normalized();
  EffectorGoal far = HandGoal(Role::kLeftHand, f, Vector3d::Zero());
  far.location_ms = shoulder + 1.08 * LimbReach(arm, heads) * out;
  std::vector<PlannedGoal> plan;
  GoalFrames frames;
  ASSERT_TRUE(Plan({far}, &plan, &frames).ok());
  Motion m = mapped;
  ChainAnchors anchors;
  ASSERT_TRUE(SpineAssist(rig, settings, frames, {&plan, &m, &anchors, &work, nullptr}).ok());
  EXPECT_TRUE(plan[0].report.spine_used);
  const std::vector<int> spine_keys = anchors[static_cast<int>(ChainKind::kSpine)];
  EXPECT_FALSE(spine_keys.empty());
  std::vector<std::string> warnings;
  ASSERT_TRUE(SolveLimbs(rig, settings, frames, {&plan, &m, &anchors, &work, &warnings}).ok());
  // The limbs stage leaves the spine's keys as they were.
  EXPECT_EQ(anchors[static_cast<int>(ChainKind::kSpine)], spine_keys);
  EXPECT_LT(ErrorAt(m, far, f), 0.08 * LimbReach(arm, heads));
  // Without it the miss is larger.
  std::vector<PlannedGoal> plain;
  ASSERT_TRUE(Plan({far}, &plain, &frames).ok());
  Motion n = mapped;
  ChainAnchors none;
  ASSERT_TRUE(SolveLimbs(rig, settings, frames, {&plain, &n, &none, &work, &warnings}).ok());
  EXPECT_GT(ErrorAt(n, far, f), ErrorAt(m, far, f));
}

}  // namespace
}  // namespace mimic
