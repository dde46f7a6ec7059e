// Goal planning: limbs, solvers, frame index, passes, and the shared goal geometry, on CMU
// 14_37 mapped onto a nine-year-old.
#include "stages/goal_plan.h"

#include <gtest/gtest.h>

#include "mimic/rig/kinematics.h"
#include "support/mapping_fixtures.h"

namespace mimic {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

class GoalPlanTest : public mapping_fixtures::DrinkOnChildTest {
 protected:
  EffectorGoal Goal(int effector, int frame) const {
    EffectorGoal g;
    g.effector = effector;
    g.frame = frame;
    return g;
  }
};

TEST_F(GoalPlanTest, LimbsOfHandsFeetAndFingers) {
  const BoneMap& m = c.child_map;
  const Limb left = LimbOf(c.child, m, m[Role::kLeftHand]);
  EXPECT_TRUE(left.arm);
  EXPECT_EQ(left.chain, ChainKind::kLeftArm);
  EXPECT_EQ(left.upper, m[Role::kLeftUpperArm]);
  EXPECT_EQ(left.lower, m[Role::kLeftForearm]);
  EXPECT_EQ(left.end, m[Role::kLeftHand]);
  EXPECT_EQ(left.clavicle, m[Role::kLeftClavicle]);
  const Limb foot = LimbOf(c.child, m, m[Role::kRightFoot]);
  EXPECT_FALSE(foot.arm);
  EXPECT_EQ(foot.chain, ChainKind::kRightLeg);
  EXPECT_EQ(foot.upper, m[Role::kRightThigh]);
  // A joint below the hand (a finger) belongs to the hand's limb; the head to none.
  const std::vector<std::vector<int>> children = c.child.Children();
  ASSERT_FALSE(children[m[Role::kLeftHand]].empty());
  EXPECT_EQ(LimbOf(c.child, m, children[m[Role::kLeftHand]][0]).end, m[Role::kLeftHand]);
  EXPECT_LT(LimbOf(c.child, m, m[Role::kHead]).upper, 0);
}

TEST_F(GoalPlanTest, SolversAndWarnings) {
  const BoneMap& m = c.child_map;
  std::vector<EffectorGoal> goals = {Goal(m[Role::kLeftHand], 10), Goal(0, 20), Goal(m[Role::kHead], 30)};
  goals[2].keep_orientation = true;
  std::vector<PlannedGoal> plan;
  std::vector<std::string> warnings;
  PlanGoals({c.child, m, chains, 0.7}, goals, &plan, &warnings);
  ASSERT_EQ(plan.size(), 3u);
  EXPECT_EQ(plan[0].solver, GoalSolver::kLimb);
  EXPECT_EQ(plan[1].solver, GoalSolver::kRoot);
  EXPECT_EQ(plan[2].solver, GoalSolver::kChain);
  // The head's DLS joints: up to four of its own chain's ancestors, each with the given limit.
  ASSERT_FALSE(plan[2].chain_dls.empty());
  EXPECT_LE(plan[2].chain_dls.size(), 4u);
  for (const DlsJoint& d : plan[2].chain_dls) {
    EXPECT_EQ(chains.chain_of_joint[d.joint], chains.chain_of_joint[m[Role::kHead]]);
    EXPECT_DOUBLE_EQ(d.max_deviation_rad, 0.7);
  }
  for (const PlannedGoal& pg : plan) EXPECT_FALSE(pg.planted);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "goal 2: orientation is kept only for hands and feet");
}

TEST_F(GoalPlanTest, FrameIndexPutsAbsoluteGoalsFirstAndSplitsRootGoals) {
  const BoneMap& m = c.child_map;
  EffectorGoal relative = Goal(m[Role::kRightHand], 12);
  relative.kind = GoalLocationKind::kRelative;
  relative.relative_joint = m[Role::kLeftHand];
  EffectorGoal held = Goal(m[Role::kLeftHand], 12);
  held.hold_start = 11;
  held.hold_end = 13;
  const std::vector<EffectorGoal> goals = {relative, held, Goal(0, 12)};
  std::vector<PlannedGoal> plan;
  std::vector<std::string> warnings;
  PlanGoals({c.child, m, chains, 0.7}, goals, &plan, &warnings);
  GoalFrames limbs, roots;
  IndexGoalFrames(plan, &limbs, &roots);
  ASSERT_EQ(limbs.size(), 3u);  // the hold's frames 11..13
  EXPECT_EQ(limbs.at(12), (std::vector<int>{1, 0}));
  EXPECT_EQ(limbs.at(11), (std::vector<int>{1}));
  ASSERT_EQ(roots.size(), 1u);
  EXPECT_EQ(roots.at(12), (std::vector<int>{2}));
  // The relative goal hangs on the other, driven, hand: second pass.
  AssignPasses(c.child, chains, &plan);
  EXPECT_EQ(plan[0].pass, 1);
  EXPECT_EQ(plan[1].pass, 0);
  // The same goal on the head (a chain no goal drives) stays in the first pass.
  plan[0].goal.relative_joint = m[Role::kHead];
  AssignPasses(c.child, chains, &plan);
  EXPECT_EQ(plan[0].pass, 0);
}

TEST_F(GoalPlanTest, LimbTargetReachAndPole) {
  const BoneMap& m = c.child_map;
  // The child's rest pose (identity local rotations).
  pose.Update(c.child);
  const std::vector<std::vector<int>> children = c.child.Children();
  PlannedGoal pg;
  pg.goal = Goal(children[m[Role::kLeftHand]][0], 0);  // a finger
  pg.goal.effector_offset_ls = Vector3d(0.02, 0.0, 0.0);
  pg.goal.location_ms = Vector3d(0.1, -0.2, 1.0);
  pg.limb = LimbOf(c.child, m, pg.goal.effector);
  const IkTarget t = LimbTarget(pg, pose);
  EXPECT_EQ(t.effector, m[Role::kLeftHand]);
  // The target's point on the hand is the finger's sensor point.
  EXPECT_LT((EffectorPoint(pose, t) - PointOnJoint(pose, pg.goal.effector, pg.goal.effector_offset_ls)).norm(), 1e-12);
  EXPECT_EQ(t.position_ms, pg.goal.location_ms);
  EXPECT_FALSE(t.has_orientation);
  std::vector<Vector3d> heads;
  std::vector<Quaterniond> rests;
  RestPose(c.child, &heads, &rests);
  const double reach = LimbReach(pg.limb, heads);
  EXPECT_NEAR(reach,
              (heads[pg.limb.lower] - heads[pg.limb.upper]).norm() + (heads[pg.limb.end] - heads[pg.limb.lower]).norm(),
              1e-12);
  EXPECT_GT(reach, 0.3);
  const Vector3d forward(0.0, -1.0, 0.0);
  EXPECT_EQ(LimbPole(false, forward), forward);
  const Vector3d elbow = LimbPole(true, forward);
  EXPECT_LT(elbow.z(), 0.0);  // down
  EXPECT_GT(elbow.y(), 0.0);  // and back (against forward)
}

}  // namespace
}  // namespace mimic
