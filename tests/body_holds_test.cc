// Hands and knees on the floor and holds kept by the whole body (body_holds.h), through the
// one retarget call, on CMU 131_01 (start, walk, stop; it kneels on the left knee for a
// moment) mapped onto a nine-year-old: the knee found and kept on the floor; a hand hold the arm alone cannot keep
// while the body walks on is kept by the root's shift, the planted feet with it; one no body pose can keep is reported
// as such; two holds no shift can keep (pulling opposite ways) are kept by the trunk turning.
#include "stages/body_holds.h"

#include <gtest/gtest.h>

#include <cmath>

#include "mimic/retarget/retarget.h"
#include "mimic/rig/kinematics.h"
#include "support/mapping_fixtures.h"

namespace mimic {
namespace {

using Eigen::Vector3d;

class BodyHoldsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string error =
        mapping_fixtures::LoadClipOnChild(mapping_fixtures::SharedData("bvh/cmu_131_01_start_walk_stop.bvh"), 9.0, &c);
    ASSERT_TRUE(error.empty()) << error;
    settings.feet.enabled = true;
  }

  // A right-hand goal held over [first, last] at the naive result's hand position at `first`
  // pushed `beyond` metres further from the shoulder than the arm's full reach.
  EffectorGoal HandHold(int first, int last, double beyond) {
    RetargetSettings plain = settings;
    plain.body.whole_body = false;
    RetargetResult naive;
    EXPECT_TRUE(Retarget(BareRequest(), plain, &naive).ok());
    const int hand = c.child_map[Role::kRightHand], upper = c.child_map[Role::kRightUpperArm];
    PoseTrack t;
    EXPECT_TRUE(ForwardKinematics(c.child, naive.motion, &t).ok());
    std::vector<Vector3d> heads;
    std::vector<Eigen::Quaterniond> rests;
    RestPose(c.child, &heads, &rests);
    const double reach = (heads[c.child_map[Role::kRightForearm]] - heads[upper]).norm() +
                         (heads[hand] - heads[c.child_map[Role::kRightForearm]]).norm();
    const Vector3d shoulder = t.position(first, upper), at = t.position(first, hand);
    EffectorGoal g;
    g.effector = hand;
    g.frame = first;
    g.hold_start = first;
    g.hold_end = last;
    g.location_ms = shoulder + (at - shoulder).normalized() * (reach + beyond);
    return g;
  }

  RetargetRequest BareRequest() const { return mapping_fixtures::BareRequest(c); }

  mapping_fixtures::ClipOnChild c;
  RetargetSettings settings;
};

TEST_F(BodyHoldsTest, TheWalksKneelIsFoundAndKeptOnTheFloor) {
  // 131_01 goes down on its left knee at about frames 376-402 (hips at 0.50 m, the knee's head
  // 2 cm above the floor); no hand touches the floor, no right knee.
  RetargetResult out;
  ASSERT_TRUE(Retarget(BareRequest(), settings, &out).ok());
  ASSERT_TRUE(out.body.measured);
  EXPECT_TRUE(out.body.contacts[0].empty());
  EXPECT_TRUE(out.body.contacts[1].empty());
  EXPECT_TRUE(out.body.contacts[3].empty());
  ASSERT_EQ(out.body.contacts[2].size(), 1u);
  EXPECT_LE(out.body.contacts[2][0].start, 390);
  EXPECT_GE(out.body.contacts[2][0].end, 390);
  EXPECT_EQ(out.body.goals, out.body.contacts[2][0].end - out.body.contacts[2][0].start + 1);  // one per frame
  EXPECT_LE(out.body.height_error_m[2], 0.01);
  EXPECT_LE(out.body.travel_m[2], 0.01);
  // The knee's goal point itself is not met to the millimetre here: its leg's foot is planted
  // on its toe at the same time, and the foot's two-bone solve moves the knee after the thigh
  // put it on its goal; height and travel are what the floor asks.
  EXPECT_EQ(out.body.unreachable_frames, 0);
}

TEST_F(BodyHoldsTest, TheBodyKeepsAHoldTheArmAloneCannot) {
  // 0.2 s of the walk (120 fps) with the hand held 12 cm beyond the arm's reach where it starts.
  RetargetRequest r = BareRequest();
  r.goals.push_back(HandHold(200, 224, 0.12));
  RetargetSettings arm_only = settings;
  arm_only.body.whole_body = false;
  arm_only.spine_assist = false;
  RetargetResult before, after;
  ASSERT_TRUE(Retarget(r, arm_only, &before).ok());
  ASSERT_TRUE(Retarget(r, settings, &after).ok());
  EXPECT_GT(before.goals[0].error_after_m, 0.03);
  EXPECT_LE(after.goals[0].error_after_m, 1e-3) << "root shift " << after.body.root_shift_m;
  EXPECT_GT(after.body.root_shift_m, 0.0);
  EXPECT_EQ(after.body.unreachable_frames, 0);
  EXPECT_LE(after.feet.plant_error_m, before.feet.plant_error_m + 1e-3);
  // Smooth: the root's step per frame within the source's largest (scaled) plus 5 mm.
  double src_step = 0.0, res_step = 0.0;
  const int nt = c.child.num_joints(), ns = c.clip.skeleton.num_joints();
  for (int f = 1; f < after.motion.num_frames; ++f) {
    res_step = std::max(res_step, (after.motion.translations[f * nt] - after.motion.translations[(f - 1) * nt]).norm());
    src_step =
        std::max(src_step, (c.clip.motion.translations[f * ns] - c.clip.motion.translations[(f - 1) * ns]).norm());
  }
  EXPECT_LE(res_step, src_step + 0.005);
}

TEST_F(BodyHoldsTest, AHoldNoBodyPoseKeepsIsReportedOutOfReach) {
  // Two metres beyond the arm: no root shift within the feet's reach keeps it and the feet.
  RetargetRequest r = BareRequest();
  r.goals.push_back(HandHold(300, 340, 2.0));
  RetargetResult out;
  ASSERT_TRUE(Retarget(r, settings, &out).ok());
  EXPECT_FALSE(out.goals[0].reached);
  EXPECT_GT(out.body.unreachable_frames, 30);
}

TEST_F(BodyHoldsTest, WhereNoShiftKeepsTwoHoldsTheTrunkTurns) {
  // Both hands held 0.2 s while the body stands (the walk's start), at shoulder height, the
  // right one forward, the left one back, each 1 cm beyond the straight arm. No shift serves
  // both (they pull opposite ways); the trunk turning about the hips (a yaw) does.
  constexpr int kFirst = 40, kLast = 64;
  RetargetSettings plain = settings;
  plain.body.whole_body = false;
  RetargetResult naive;
  ASSERT_TRUE(Retarget(BareRequest(), plain, &naive).ok());
  PoseTrack t;
  ASSERT_TRUE(ForwardKinematics(c.child, naive.motion, &t).ok());
  std::vector<Vector3d> heads;
  std::vector<Eigen::Quaterniond> rests;
  RestPose(c.child, &heads, &rests);
  const int uppers[2] = {c.child_map[Role::kLeftUpperArm], c.child_map[Role::kRightUpperArm]};
  const int hands[2] = {c.child_map[Role::kLeftHand], c.child_map[Role::kRightHand]};
  const int forearms[2] = {c.child_map[Role::kLeftForearm], c.child_map[Role::kRightForearm]};
  const Vector3d across = t.position(kFirst, uppers[0]) - t.position(kFirst, uppers[1]);
  const Vector3d forward = across.cross(Vector3d::UnitZ()).normalized();
  RetargetRequest r = BareRequest();
  for (int side = 0; side < 2; ++side) {
    const double reach =
        (heads[forearms[side]] - heads[uppers[side]]).norm() + (heads[hands[side]] - heads[forearms[side]]).norm();
    const Vector3d shoulder = t.position(kFirst, uppers[side]);
    EffectorGoal g;
    g.effector = hands[side];
    g.frame = g.hold_start = kFirst;
    g.hold_end = kLast;
    g.location_ms = shoulder + (side == 1 ? 1.0 : -1.0) * forward * (reach + 0.01);
    r.goals.push_back(g);
  }
  RetargetSettings shift_only = settings;
  shift_only.spine_assist = false;
  RetargetResult out;
  ASSERT_TRUE(Retarget(r, shift_only, &out).ok());
  EXPECT_GT(out.body.trunk_turn_rad, 0.05);
  EXPECT_GT(out.body.turned_frames, kLast - kFirst);
  EXPECT_EQ(out.body.unreachable_frames, 0);
  for (const GoalReport& g : out.goals) EXPECT_LE(g.error_after_m, 1e-3);
}

TEST(BodyHoldSettingsTest, RefusesOutOfRangeWithTheRanges) {
  BodyHoldSettings s;
  EXPECT_TRUE(ValidateBodyHoldSettings(s).ok());
  s.max_extension = 0.4;
  const Status st = ValidateBodyHoldSettings(s);
  EXPECT_FALSE(st.ok());
  EXPECT_NE(st.message.find("max_extension in (0.5, 1]"), std::string::npos) << st.message;
  s = BodyHoldSettings();
  s.knee_tolerance_m = 0.0;
  EXPECT_FALSE(ValidateBodyHoldSettings(s).ok());
}

}  // namespace
}  // namespace mimic
