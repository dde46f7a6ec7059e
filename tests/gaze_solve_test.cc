// Gaze on the target: the rig's line of sight, one frame's solve, and the stage's keys.
#include "stages/gaze_solve.h"

#include <gtest/gtest.h>

#include "mimic/retarget/transfer.h"
#include "support/mapping_fixtures.h"

namespace mimic {
namespace {

using Eigen::Vector3d;
using mapping_fixtures::kDegTol;

class GazeSolveTest : public mapping_fixtures::DrinkOnChildTest {
 protected:
  void SetUp() override {
    DrinkOnChildTest::SetUp();
    if (HasFatalFailure()) return;
    Result<GazeRig> r = MakeGazeRig(c.child, c.child_map);
    ASSERT_TRUE(r.ok()) << r.status.message;
    rig = r.value;
  }
  // A point 1.5 m away, 40 degrees to the side of the head's line of sight at `frame`.
  Vector3d PointAside(int frame) {
    LoadFrame(mapped, frame, &pose, c.child);
    const int h = rig.line_of_sight.head;
    const Vector3d dir = pose.rotations_ms[h] * rig.line_of_sight.forward_ls;
    const Vector3d turned = Eigen::AngleAxisd(0.7, Vector3d::UnitZ()) * dir;
    return PointOnJoint(pose, h, rig.line_of_sight.origin_ls) + 1.5 * turned;
  }
  GazeRig rig;
};

TEST_F(GazeSolveTest, RigFromTheMapWithEyes) {
  EXPECT_EQ(rig.line_of_sight.head, c.child_map[Role::kHead]);
  EXPECT_EQ(rig.neck, c.child_map[Role::kNeck]);
  EXPECT_EQ(rig.eyes[0], c.child_map[Role::kLeftEye]);
  EXPECT_NEAR(rig.forward_ms.norm(), 1.0, 1e-12);
  EXPECT_LT(rig.forward_ms.y(), -0.9);  // Blender's front is -Y
  LineOfSight bad;
  bad.head = c.child.num_joints();
  const Result<GazeRig> r = MakeGazeRig(c.child, c.child_map, bad);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.status.message, "line of sight: head joint, origin or forward is not usable");
}

TEST_F(GazeSolveTest, OneFrameLooksAtThePointAndTheNeckTakesItsShare) {
  const Vector3d point = PointAside(300);
  EXPECT_GT(GazeErrorDeg(rig, pose, point), 30.0);
  const Eigen::Quaterniond neck_before = pose.rotations[rig.neck];
  SolveGaze({c.child, rig, 0.25, c.clip.motion, InterpolationMode::kWarp}, point, &pose);
  EXPECT_LT(GazeErrorDeg(rig, pose, point), 1e-6);
  EXPECT_GT(pose.rotations[rig.neck].angularDistance(neck_before), 0.05);
  // No neck share: the neck stays.
  LoadFrame(mapped, 300, &pose, c.child);
  SolveGaze({c.child, rig, 0.0, c.clip.motion, InterpolationMode::kWarp}, point, &pose);
  EXPECT_LT(GazeErrorDeg(rig, pose, point), 1e-6);
  EXPECT_LT(pose.rotations[rig.neck].angularDistance(neck_before), 1e-12);
}

TEST_F(GazeSolveTest, StageKeysTheNeckHeadChainAndWarnsOnASecondPointAtOneFrame) {
  const std::vector<GazeGoal> gaze = {
      {300, PointAside(300)}, {100, PointAside(100)}, {300, PointAside(300) + Vector3d(0, 0, 0.3)}};
  ChainKeys keys = ChainKeysFor(chains.joints[static_cast<int>(ChainKind::kNeckHead)], setup.source_of_target);
  Motion m = mapped;
  InterpolateScratch scratch;
  std::vector<std::string> warnings;
  ASSERT_TRUE(SolveGazeGoals({c.child, rig, 0.25, c.clip.motion, InterpolationMode::kWarp}, gaze,
                             {&m, &keys, &pose, &scratch, &warnings})
                  .ok());
  EXPECT_EQ(keys.frames, (std::vector<int>{100, 300}));
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "gaze 2: a second gaze point at the same frame wins");
  for (int k : {1, 2}) {
    LoadFrame(m, gaze[k].frame, &pose, c.child);
    EXPECT_LT(GazeErrorDeg(rig, pose, gaze[k].point_ms), kDegTol) << k;
  }
  // Joints outside the chain keep the mapped values.
  const int hand = c.child_map[Role::kLeftHand];
  for (int f = 0; f < m.num_frames; f += 17) EXPECT_EQ(m.rotation(f, hand).coeffs(), mapped.rotation(f, hand).coeffs());
}

}  // namespace
}  // namespace mimic
