// Clearance as a stage: box depth, refusals, and the hands kept out of a box on their path.
#include "stages/clearance.h"

#include <gtest/gtest.h>

#include <cmath>

#include "mimic/retarget/transfer.h"
#include "mimic/rig/kinematics.h"
#include "support/mapping_fixtures.h"

namespace mimic {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

OrientedBox Box(const Vector3d& center, const Vector3d& half) {
  OrientedBox b;
  b.center = center;
  b.half_extents = half;
  return b;
}

TEST(ClearanceBox, DepthAndNormalOfTheNearestFace) {
  OrientedBox b = Box(Vector3d(1.0, 0.0, 0.5), Vector3d(0.2, 0.1, 0.3));
  Vector3d n;
  EXPECT_NEAR(BoxDepth(b, Vector3d(1.15, 0.0, 0.5), &n), 0.05, 1e-12);
  EXPECT_LT((n - Vector3d::UnitX()).norm(), 1e-12);
  EXPECT_NEAR(BoxDepth(b, Vector3d(1.0, -0.08, 0.5), &n), 0.02, 1e-12);
  EXPECT_LT((n + Vector3d::UnitY()).norm(), 1e-12);
  EXPECT_LT(BoxDepth(b, Vector3d(1.5, 0.0, 0.5), nullptr), 0.0);
  // Turned 90 degrees about z: the box's x axis is the world's y.
  b.rotation = Quaterniond(Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitZ()));
  EXPECT_NEAR(BoxDepth(b, Vector3d(1.0, 0.15, 0.5), &n), 0.05, 1e-12);
  EXPECT_LT((n - Vector3d::UnitY()).norm(), 1e-12);
}

TEST(ClearanceRefusals, BadObstaclesAndSettingsWithTheirMessages) {
  Obstacle good;
  good.box_ms = Box(Vector3d::Zero(), Vector3d::Constant(0.1));
  EXPECT_TRUE(ValidateObstacle(good, 0).ok());
  const std::string box_message = "obstacle 3: needs a finite centre and rotation and half extents > 0";
  auto refused = [](const Obstacle& o, const std::string& message, const char* what) {
    const Status st = ValidateObstacle(o, 3);
    EXPECT_FALSE(st.ok()) << what;
    EXPECT_EQ(st.message, message) << what;
  };
  {
    Obstacle o = good;
    o.box_ms.center.x() = std::nan("");
    refused(o, box_message, "NaN centre");
  }
  {
    Obstacle o = good;
    o.box_ms.rotation = Quaterniond(0, 0, 0, 0);
    refused(o, box_message, "zero rotation");
  }
  {
    Obstacle o = good;
    o.box_ms.half_extents.z() = 0.0;
    refused(o, box_message, "flat box");
  }
  {
    Obstacle o = good;
    o.box_ms.half_extents.y() = INFINITY;
    refused(o, box_message, "infinite box");
  }
  const std::string frames_message = "obstacle 3: frame range must be ordered, from frame 0 on";
  {
    Obstacle o = good;
    o.first_frame = -1;
    refused(o, frames_message, "negative first frame");
  }
  {
    Obstacle o = good;
    o.first_frame = 10;
    o.last_frame = 5;
    refused(o, frames_message, "unordered");
  }
  EXPECT_TRUE(ValidateClearanceSettings(ClearanceSettings()).ok());
  const std::string settings_message = "clearance settings out of range (margin >= 0, iterations >= 0)";
  ClearanceSettings s;
  s.margin_m = -0.01;
  EXPECT_EQ(ValidateClearanceSettings(s).message, settings_message);
  s = ClearanceSettings();
  s.margin_m = std::nan("");
  EXPECT_EQ(ValidateClearanceSettings(s).message, settings_message);
  s = ClearanceSettings();
  s.max_iterations = -1;
  EXPECT_EQ(ValidateClearanceSettings(s).message, settings_message);
}

// CMU 131_01 on a child: a 12 cm box on the mapped right hand's path at frame 500; the stage
// takes the hand out of it by waypoints, and a goal touching the box is excused.
TEST(ClearanceStage, KeepsTheHandOutOfABoxOnItsPath) {
  mapping_fixtures::MappedClip c;
  const std::string error =
      mapping_fixtures::LoadMappedClip(mapping_fixtures::SharedData("bvh/cmu_131_01_start_walk_stop.bvh"), 9.0, &c);
  ASSERT_TRUE(error.empty()) << error;
  const Motion& mapped = c.mapped;
  PoseTrack t;
  ASSERT_TRUE(ForwardKinematics(c.child, mapped, &t).ok());
  const int hand = c.child_map[Role::kRightHand];
  Obstacle box;
  box.box_ms = Box(t.position(500, hand), Vector3d::Constant(0.06));
  FramePose pose;
  pose.Resize(c.child.num_joints());
  DlsScratch dls;
  InterpolateScratch interpolate;
  LimbScratch work;
  work.pose = &pose;
  work.dls = &dls;
  work.interpolate = &interpolate;
  const LimbRig rig{
      &c.child, &c.child_map, &c.chains, &c.setup.source_of_target, &c.clip.motion, Vector3d(0.0, -1.0, 0.0)};
  ClearanceSettings settings;
  settings.enabled = true;
  Motion m = mapped;
  ChainAnchors anchors;
  ClearanceReport report;
  std::vector<std::string> warnings;
  ASSERT_TRUE(KeepClear({rig, {}, settings, {box}, {}}, {&m, &anchors, &work, &report, &warnings}).ok());
  EXPECT_TRUE(report.checked);
  EXPECT_GT(report.frames_inside_before, 0);
  EXPECT_EQ(report.frames_inside_after, 0);
  EXPECT_GT(report.waypoints, 0);
  EXPECT_TRUE(warnings.empty());
  EXPECT_FALSE(anchors[static_cast<int>(ChainKind::kRightArm)].empty());
  ASSERT_TRUE(ForwardKinematics(c.child, m, &t).ok());
  for (int f = 0; f < m.num_frames; ++f) {
    EXPECT_GT((t.position(f, hand) - box.box_ms.center).cwiseAbs().maxCoeff(), 0.06 - 1e-9) << "frame " << f;
  }
  // A goal of that arm touching the box over the frames the hand is inside: nothing to clear.
  PlannedGoal touch;
  touch.goal.effector = hand;
  touch.goal.frame = 500;
  touch.goal.hold_start = 0;
  touch.goal.hold_end = m.num_frames - 1;
  touch.goal.obstacle = 0;
  touch.limb = LimbOf(c.child, c.child_map, hand);
  touch.solver = GoalSolver::kLimb;
  Motion n = mapped;
  ChainAnchors none;
  ClearanceReport excused;
  ASSERT_TRUE(KeepClear({rig, {}, settings, {box}, {touch}}, {&n, &none, &work, &excused, &warnings}).ok());
  EXPECT_EQ(excused.frames_inside_before, 0);
  EXPECT_EQ(excused.waypoints, 0);
  EXPECT_EQ(n.rotations, mapped.rotations);
}

}  // namespace
}  // namespace mimic
