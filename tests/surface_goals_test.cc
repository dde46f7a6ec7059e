// Surface goals out of reach (surface_goals.h): moved to the nearest point of the surface the
// limb reaches, at the source's gap from it; left alone (warned) where none is in reach.
#include "stages/surface_goals.h"

#include <gtest/gtest.h>

#include <cmath>

namespace mimic {
namespace {

using Eigen::Vector3d;

// A straight arm along +X from a shoulder at (0, 0, 1.5): reach 0.55 m, on every frame.
struct Arm {
  Skeleton s;
  Motion m;
  int shoulder, elbow, hand;
  Arm() {
    const int root = s.AddJoint("root", -1, Vector3d(0, 0, 1.0));
    shoulder = s.AddJoint("shoulder", root, Vector3d(0, 0, 0.5));
    elbow = s.AddJoint("elbow", shoulder, Vector3d(0.3, 0, 0));
    hand = s.AddJoint("hand", elbow, Vector3d(0.25, 0, 0));
    m = Motion::Rest(5, s.num_joints(), 30.0);
  }
  PlannedGoal Goal(const Vector3d& location, double wall_x) const {
    PlannedGoal pg;
    pg.goal.effector = hand;
    pg.goal.frame = 0;
    pg.goal.hold_start = 0;
    pg.goal.hold_end = 4;
    pg.goal.location_ms = location;
    pg.goal.surface_ms.center = Vector3d(wall_x + 0.05, 0, 1.5);  // its face toward the arm at x = wall_x
    pg.goal.surface_ms.half_extents = Vector3d(0.05, 1.0, 1.0);
    pg.limb.upper = shoulder;
    pg.limb.lower = elbow;
    pg.limb.end = hand;
    pg.limb.arm = true;
    pg.report.remaining_m = 0.1;  // the limb solve fell short
    return pg;
  }
};

TEST(SurfaceGoals, UnreachedGoalMovesToTheNearestReachablePointAtItsGap) {
  const Arm arm;
  // 2 cm off a wall at x = 0.4, 0.5 m below the shoulder: out of reach.
  std::vector<PlannedGoal> plan = {arm.Goal(Vector3d(0.38, 0.0, 1.0), 0.4)};
  bool moved = false;
  std::vector<std::string> warnings;
  ASSERT_TRUE(SlideOnSurfaces(arm.s, arm.m, 1e-4, {&plan, &moved, &warnings}).ok());
  ASSERT_TRUE(moved);
  // The reachable points 2 cm off the wall: a circle of radius sqrt(r^2 - 0.38^2) around
  // (0.38, 0, 1.5), r = the reach less the solve's slack; the nearest to the goal is straight up.
  const double r = 0.995 * 0.55;
  const Vector3d want(0.38, 0.0, 1.5 - std::sqrt(r * r - 0.38 * 0.38));
  const Vector3d& got = plan[0].goal.location_ms;
  EXPECT_LE((got - want).norm(), 1e-3) << got.transpose();
  EXPECT_NEAR(plan[0].report.surface_moved_m, (want - Vector3d(0.38, 0.0, 1.0)).norm(), 1e-3);
  EXPECT_LE((plan[0].report.surface_location_ms - got).norm(), 1e-12);
  EXPECT_EQ(warnings.size(), 1u);
}

TEST(SurfaceGoals, ReachedOrOutOfReachEverywhereStays) {
  const Arm arm;
  // Reached (remaining 0): untouched.
  std::vector<PlannedGoal> plan = {arm.Goal(Vector3d(0.38, 0.0, 1.3), 0.4)};
  plan[0].report.remaining_m = 0.0;
  bool moved = true;
  std::vector<std::string> warnings;
  ASSERT_TRUE(SlideOnSurfaces(arm.s, arm.m, 1e-4, {&plan, &moved, &warnings}).ok());
  EXPECT_FALSE(moved);
  EXPECT_TRUE(warnings.empty());
  // A wall 0.7 m away is beyond the arm's reach everywhere: kept, warned.
  plan = {arm.Goal(Vector3d(0.7, 0.0, 1.2), 0.7)};
  ASSERT_TRUE(SlideOnSurfaces(arm.s, arm.m, 1e-4, {&plan, &moved, &warnings}).ok());
  EXPECT_FALSE(moved);
  EXPECT_LE((plan[0].goal.location_ms - Vector3d(0.7, 0.0, 1.2)).norm(), 0.0);
  EXPECT_EQ(plan[0].report.surface_moved_m, 0.0);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("out of reach on its surface too"), std::string::npos) << warnings[0];
}

}  // namespace
}  // namespace mimic
