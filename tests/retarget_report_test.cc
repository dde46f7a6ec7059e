// The report stage: errors through FK of the result and of the naive copy, and carried
// objects placed per frame.
#include "stages/retarget_report.h"

#include <gtest/gtest.h>

#include "mimic/rig/kinematics.h"
#include "support/mapping_fixtures.h"

namespace mimic {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

class RetargetReportTest : public mapping_fixtures::DrinkOnChildTest {
 protected:
  void SetUp() override {
    DrinkOnChildTest::SetUp();
    if (HasFatalFailure()) return;
    ASSERT_TRUE(ForwardKinematics(c.child, mapped, &track).ok());
  }
  TransferScratch& scratch = c.scratch;
  PoseTrack track;
};

TEST_F(RetargetReportTest, GoalErrorsAreMeasuredThroughForwardKinematics) {
  const int hand = c.child_map[Role::kLeftHand];
  std::vector<PlannedGoal> plan(3);
  // 0: where the hand is on the mapped motion; 1: 5 cm off over a hold; 2: a planted goal 2 cm off.
  plan[0].goal.effector = hand;
  plan[0].goal.frame = 100;
  plan[0].goal.location_ms = track.position(100, hand);
  plan[0].solver = GoalSolver::kLimb;
  plan[1] = plan[0];
  plan[1].goal.frame = 200;
  plan[1].goal.hold_start = 198;
  plan[1].goal.hold_end = 202;
  plan[1].goal.location_ms = track.position(200, hand) + Vector3d(0.0, 0.0, 0.05);
  plan[2] = plan[0];
  plan[2].goal.frame = 300;
  plan[2].goal.location_ms = track.position(300, hand) + Vector3d(0.02, 0.0, 0.0);
  plan[2].planted = true;
  double plant_error = 0.0;
  std::vector<std::string> warnings;
  const ReportModel model{c.child, setup, c.clip.motion, mapped, 1e-4};
  MeasureGoals(model, &plan, {&pose, &scratch, &plant_error, &warnings});
  EXPECT_LT(plan[0].report.error_after_m, 1e-9);
  EXPECT_TRUE(plan[0].report.reached);
  double worst = 0.0;
  for (int f = 198; f <= 202; ++f) worst = std::max(worst, (track.position(f, hand) - plan[1].goal.location_ms).norm());
  EXPECT_NEAR(plan[1].report.error_after_m, worst, 1e-9);
  EXPECT_FALSE(plan[1].report.reached);
  // Before: the naive joint-for-joint copy, posed by FK.
  FramePose naive;
  naive.Resize(c.child.num_joints());
  double naive_worst = 0.0;
  for (int f = 198; f <= 202; ++f) {
    NaiveFrame(model, f, &scratch, &naive);
    naive_worst = std::max(naive_worst, (naive.positions_ms[hand] - plan[1].goal.location_ms).norm());
  }
  EXPECT_NEAR(plan[1].report.error_before_m, naive_worst, 1e-12);
  EXPECT_GT(plan[1].report.error_before_m, 0.0);
  EXPECT_NEAR(plant_error, 0.02, 1e-9);
  EXPECT_EQ(plan[2].report.error_before_m, 0.0);
  ASSERT_EQ(warnings.size(), 1u);  // the unreached caller's goal; planted goals are not warned
  EXPECT_EQ(warnings[0].rfind("goal 1 ('" + c.child.names[hand] + "' at frame 200): out of reach, ", 0), 0u)
      << warnings[0];
}

TEST_F(RetargetReportTest, CarriedObjectsWaitFollowAndStay) {
  const int hand = c.child_map[Role::kRightHand];
  CarriedObject o;
  o.effector = hand;
  o.grasp_frame = 50;
  o.release_frame = 150;
  o.offset_position_ls = Vector3d(0.0, 0.1, 0.0);
  o.offset_rotation_ls = Quaterniond(Eigen::AngleAxisd(0.3, Vector3d::UnitX()));
  CarriedObject forever = o;
  forever.release_frame = -1;
  std::vector<CarriedTrack> out;
  ASSERT_TRUE(TrackCarried(c.child, mapped, {o, forever}, &out).ok());
  ASSERT_EQ(out.size(), 2u);
  const int nf = mapped.num_frames;
  ASSERT_EQ(static_cast<int>(out[0].positions_ms.size()), nf);
  for (int f = 50; f <= 150; f += 10) {
    EXPECT_LT(
        (out[0].positions_ms[f] - (track.position(f, hand) + track.rotation(f, hand) * o.offset_position_ls)).norm(),
        1e-12);
    EXPECT_LT(out[0].rotations_ms[f].angularDistance(track.rotation(f, hand) * o.offset_rotation_ls), 1e-9);
  }
  EXPECT_EQ(out[0].positions_ms[0], out[0].positions_ms[50]);
  EXPECT_EQ(out[0].positions_ms[nf - 1], out[0].positions_ms[150]);
  EXPECT_LT((out[1].positions_ms[nf - 1] -
             (track.position(nf - 1, hand) + track.rotation(nf - 1, hand) * o.offset_position_ls))
                .norm(),
            1e-12);
  ASSERT_TRUE(TrackCarried(c.child, mapped, {}, &out).ok());
  EXPECT_TRUE(out.empty());
}

}  // namespace
}  // namespace mimic
