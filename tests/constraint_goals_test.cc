// Constraints -> goals: roles, SELF offsets, grasp orientations, carried offsets, skipped
// constraints, on CMU 14_37 mapped onto a nine-year-old.
#include "mimic/retarget/constraint_goals.h"

#include <gtest/gtest.h>

#include "mimic/retarget/transfer.h"
#include "mimic/rig/kinematics.h"
#include "support/mapping_fixtures.h"

namespace mimic {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

class ConstraintGoalsTest : public mapping_fixtures::DrinkOnChildTest {
 protected:
  void SetUp() override {
    DrinkOnChildTest::SetUp();
    if (HasFatalFailure()) return;
    ASSERT_TRUE(ForwardKinematics(c.clip.skeleton, c.clip.motion, &src).ok());
  }
  Status Map(const std::vector<ReviewedConstraint>& constraints, const std::vector<SourceCarry>& carries,
             MappedGoals* out) {
    return MapConstraintsToGoals(c.clip.skeleton, c.clip.motion, c.map, c.child, c.child_map, constraints, carries,
                                 out);
  }
  PoseTrack src;
};

TEST_F(ConstraintGoalsTest, FixedGraspAndSelfConstraintsBecomeGoals) {
  const int hand = c.map[Role::kLeftHand], head = c.map[Role::kHead];
  ReviewedConstraint grasp;
  grasp.id = 0;
  grasp.frame = 26;
  grasp.hold_start = 20;
  grasp.hold_end = 30;
  grasp.sensor = hand;
  grasp.type = TagType::kMobile;
  grasp.location = src.position(26, hand);
  grasp.action = ConstraintAction::kGrasp;
  grasp.obstacle = 2;
  ReviewedConstraint mouth;
  mouth.id = 1;
  mouth.frame = 245;
  mouth.sensor = hand;
  mouth.type = TagType::kSelf;
  mouth.bone = head;
  mouth.location = Vector3d(0.02, -0.1, 0.03);
  MappedGoals out;
  ASSERT_TRUE(Map({grasp, mouth}, {}, &out).ok());
  ASSERT_EQ(out.goals.size(), 2u);
  EXPECT_TRUE(out.warnings.empty());
  EXPECT_EQ(out.constraint_of_goal, (std::vector<int>{0, 1}));
  const EffectorGoal& g = out.goals[0];
  EXPECT_EQ(g.effector, c.child_map[Role::kLeftHand]);
  EXPECT_EQ(g.kind, GoalLocationKind::kAbsolute);
  EXPECT_EQ(g.location_ms, grasp.location);
  EXPECT_EQ(g.first(), 20);
  EXPECT_EQ(g.last(), 30);
  EXPECT_EQ(g.obstacle, 2);
  // The grasp keeps the source hand's world rotation from its rest.
  ASSERT_TRUE(g.keep_orientation);
  std::vector<Vector3d> hs, ht;
  std::vector<Quaterniond> rs, rt;
  RestPose(c.clip.skeleton, &hs, &rs);
  RestPose(c.child, &ht, &rt);
  const Quaterniond source_turn = src.rotation(26, hand) * rs[hand].conjugate();
  const Quaterniond target_turn = g.orientation_ms * rt[g.effector].conjugate();
  EXPECT_LT(source_turn.angularDistance(target_turn), 1e-9);
  // SELF: on the child's head, the offset carried over by the bone's size.
  const EffectorGoal& m = out.goals[1];
  EXPECT_EQ(m.kind, GoalLocationKind::kRelative);
  EXPECT_EQ(m.relative_joint, c.child_map[Role::kHead]);
  EXPECT_FALSE(m.keep_orientation);
  // The fixture's transfer is the default one, as the mapping's.
  const Result<Vector3d> offset = MapOffsetToTarget(setup, m.relative_joint, mouth.location);
  ASSERT_TRUE(offset.ok());
  EXPECT_LT((m.relative_offset_ls - offset.value).norm(), 1e-12);
  EXPECT_LT(m.relative_offset_ls.norm(), mouth.location.norm());  // a child's head is smaller
}

TEST_F(ConstraintGoalsTest, SensorsWithoutATargetBoneAreSkippedAndNamed) {
  // The child's map without the right hand (and the fingers below it).
  BoneMap no_right = c.child_map;
  const int right = c.child_map[Role::kRightHand];
  for (int& j : no_right.joints) {
    if (j >= 0 && c.child.IsAncestorOrSelf(right, j)) j = -1;
  }
  ReviewedConstraint touch;
  touch.id = 7;
  touch.frame = 100;
  touch.sensor = c.map[Role::kRightHand];
  touch.location = Vector3d(0.3, -0.2, 0.9);
  MappedGoals out;
  const Status st = MapConstraintsToGoals(c.clip.skeleton, c.clip.motion, c.map, c.child, no_right, {touch}, {}, &out);
  ASSERT_TRUE(st.ok()) << st.message;
  EXPECT_TRUE(out.goals.empty());
  ASSERT_EQ(out.warnings.size(), 1u);
  EXPECT_EQ(out.warnings[0],
            "constraint 7: sensor '" + c.clip.skeleton.names[touch.sensor] + "' has no target bone; skipped");
}

TEST_F(ConstraintGoalsTest, CarriedObjectsTakeTheGraspOffsetIntoTheTargetHandsFrame) {
  SourceCarry k;
  k.sensor = c.map[Role::kRightHand];
  k.start = 40;
  k.end = c.clip.motion.num_frames - 1;
  k.grasp_offset_ls = Vector3d(0.0, 0.08, 0.02);
  k.grasp_rotation_ls = Quaterniond(Eigen::AngleAxisd(0.4, Vector3d::UnitY()));
  SourceCarry put_down = k;
  put_down.end = 300;
  MappedGoals out;
  ASSERT_TRUE(Map({}, {k, put_down}, &out).ok());
  ASSERT_EQ(out.carried.size(), 2u);
  EXPECT_EQ(out.carry_of, (std::vector<int>{0, 1}));
  EXPECT_EQ(out.carried[0].effector, c.child_map[Role::kRightHand]);
  EXPECT_EQ(out.carried[0].grasp_frame, 40);
  EXPECT_EQ(out.carried[0].release_frame, -1);  // carried to the end
  EXPECT_EQ(out.carried[1].release_frame, 300);
  // In world axes at rest the offset is the same on both rigs.
  std::vector<Vector3d> hs, ht;
  std::vector<Quaterniond> rs, rt;
  RestPose(c.clip.skeleton, &hs, &rs);
  RestPose(c.child, &ht, &rt);
  EXPECT_LT((rt[out.carried[0].effector] * out.carried[0].offset_position_ls - rs[k.sensor] * k.grasp_offset_ls).norm(),
            1e-12);
}

TEST_F(ConstraintGoalsTest, RefusesJointsAndFramesOutsideTheRigsAndClip) {
  ReviewedConstraint bad;
  bad.id = 3;
  bad.sensor = c.map[Role::kLeftHand];
  bad.frame = c.clip.motion.num_frames;
  MappedGoals out;
  Status st = Map({bad}, {}, &out);
  EXPECT_FALSE(st.ok());
  EXPECT_EQ(st.message, "constraint 3: frame " + std::to_string(bad.frame) + " is outside the clip");
  bad.frame = 10;
  bad.type = TagType::kSelf;
  st = Map({bad}, {}, &out);
  EXPECT_EQ(st.message, "constraint 3: the SELF site's bone is not a source joint");
  SourceCarry k;
  st = Map({}, {k}, &out);
  EXPECT_EQ(st.message, "carry 0: sensor is not a source joint");
}

}  // namespace
}  // namespace mimic
