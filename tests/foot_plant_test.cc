// Planted feet as a stage: preparing (floors, contacts), goal making, the root lowering and
// the refusals, on CMU 131_01 (start, walk, stop) mapped onto a nine-year-old.
#include "stages/foot_plant.h"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "mimic/retarget/transfer.h"
#include "support/mapping_fixtures.h"

namespace mimic {
namespace {

using Eigen::Vector3d;

class FootPlantTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string error =
        mapping_fixtures::LoadClipOnChild(mapping_fixtures::SharedData("bvh/cmu_131_01_start_walk_stop.bvh"), 9.0, &c);
    ASSERT_TRUE(error.empty()) << error;
    FootPoints src_feet[2];
    for (int side = 0; side < 2; ++side) {
      Result<FootPoints> f = MakeFootPoints(c.clip.skeleton, c.map, side == 0);
      ASSERT_TRUE(f.ok());
      src_feet[side] = f.value;
    }
    source_legs = ComputeLegs(c.clip.skeleton, c.map, c.clip.motion, src_feet);
    ASSERT_TRUE(source_legs.have_soles && source_legs.have_knees);
    TransferOptions o;
    o.floor_m = LowestSoleHeight(source_legs.soles);
    ASSERT_TRUE(PrepareTransfer(c.clip.skeleton, c.map, c.child, c.child_map, o, &setup).ok());
    ASSERT_TRUE(TransferMotion(setup, c.clip.skeleton, c.clip.motion, c.child, &mapped, &scratch).ok());
    FootPoints feet[2];
    for (int side = 0; side < 2; ++side) feet[side] = MakeFootPoints(c.child, c.child_map, side == 0).value;
    naive_legs = ComputeLegs(c.child, c.child_map, mapped, feet);
    pose.Resize(c.child.num_joints());
    settings.enabled = true;
  }
  Status Prepare(std::vector<std::string>* warnings) {
    return PrepareFootPlant(Model(setup.root_scale), {&in, &report, warnings});
  }
  FootPlantModel Model(double root_scale) const {
    return {c.child, c.child_map, c.clip.motion, source_legs, naive_legs, root_scale, scratch.floor_m, settings};
  }
  mapping_fixtures::ClipOnChild c;
  LegTracks source_legs, naive_legs;
  TransferSetup setup;
  TransferScratch scratch;
  Motion mapped;
  FramePose pose;
  FootPlantSettings settings;
  PlantInput in;
  FootReport report;
};

TEST_F(FootPlantTest, PreparesFloorsContactsAndTheTransfersScale) {
  std::vector<std::string> warnings;
  ASSERT_TRUE(Prepare(&warnings).ok());
  EXPECT_TRUE(warnings.empty());
  ASSERT_TRUE(report.measured);
  EXPECT_DOUBLE_EQ(report.source_floor_m, scratch.floor_m);
  EXPECT_DOUBLE_EQ(report.target_floor_m, LowestSoleHeight(naive_legs.soles));
  EXPECT_DOUBLE_EQ(in.floor_m, report.target_floor_m);
  for (int k = 0; k < 4; ++k) EXPECT_FALSE(report.contacts[k].empty()) << k;
  // The plant's stride scale is the transfer's root scale, a user-set one included.
  EXPECT_DOUBLE_EQ(in.scale, setup.root_scale);
  ASSERT_TRUE(PrepareFootPlant(Model(0.5), {&in, &report, &warnings}).ok());
  EXPECT_DOUBLE_EQ(in.scale, 0.5);
  // A given floor is the target's floor too.
  settings.floor_height_m = 0.01;
  ASSERT_TRUE(Prepare(&warnings).ok());
  EXPECT_DOUBLE_EQ(report.target_floor_m, 0.01);
}

TEST_F(FootPlantTest, NoLegsNoPlantingAndAWarning) {
  naive_legs.have_soles = false;
  std::vector<std::string> warnings;
  ASSERT_TRUE(Prepare(&warnings).ok());
  EXPECT_FALSE(report.measured);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "feet: the rigs do not map thighs, shins and feet on both sides; feet are not planted");
}

TEST_F(FootPlantTest, GoalsPerFootInFrameOrderOnTheFloor) {
  std::vector<std::string> warnings;
  ASSERT_TRUE(Prepare(&warnings).ok());
  std::vector<PlannedGoal> goals;
  ASSERT_TRUE(MakePlantGoals(in, {report, mapped, {}, Vector3d(0.0, -1.0, 0.0)}, &pose, &goals).ok());
  ASSERT_FALSE(goals.empty());
  int last_frame[2] = {-1, -1};
  bool sides_seen[2] = {false, false};
  for (const PlannedGoal& pg : goals) {
    ASSERT_TRUE(pg.side == 0 || pg.side == 1);
    sides_seen[pg.side] = true;
    EXPECT_TRUE(pg.planted);
    EXPECT_EQ(pg.solver, GoalSolver::kLimb);
    EXPECT_EQ(pg.limb.chain, pg.side == 0 ? ChainKind::kLeftLeg : ChainKind::kRightLeg);
    EXPECT_EQ(pg.goal.first(), pg.goal.last());  // one goal per frame
    EXPECT_GT(pg.goal.frame, last_frame[pg.side]);
    last_frame[pg.side] = pg.goal.frame;
    // No planted point, held or swinging, stands below the floor.
    EXPECT_GE(pg.goal.location_ms.z(), in.floor_m - 1e-9);
    EXPECT_TRUE(pg.goal.keep_orientation);  // a planted foot keeps the mapped foot's turn
  }
  EXPECT_TRUE(sides_seen[0] && sides_seen[1]);
}

// During each contact of the source the goals on that point hardly move over the floor: a
// heel contact's heel goals, a toe contact's toe goals (frames where the other point carries
// the goal are checked through the solved pose by the feet tests, tests/python/test_gaits.py).
TEST_F(FootPlantTest, HeldPointsStayPutThroughEachContact) {
  std::vector<std::string> warnings;
  ASSERT_TRUE(Prepare(&warnings).ok());
  std::vector<PlannedGoal> goals;
  ASSERT_TRUE(MakePlantGoals(in, {report, mapped, {}, Vector3d(0.0, -1.0, 0.0)}, &pose, &goals).ok());
  int checked = 0;
  double worst = 0.0;
  for (int side = 0; side < 2; ++side) {
    for (int k = 0; k < 2; ++k) {
      const int joint = k == 0 ? in.feet[side].foot : in.feet[side].toe;
      for (const ContactInterval& contact : report.contacts[2 * side + k]) {
        std::optional<Vector3d> first;
        for (const PlannedGoal& pg : goals) {
          if (pg.side != side || pg.goal.effector != joint || pg.goal.frame < contact.start ||
              pg.goal.frame > contact.end)
            continue;
          if (!first) first = pg.goal.location_ms;
          worst = std::max(worst, (pg.goal.location_ms - *first).head<2>().norm());
          ++checked;
        }
      }
    }
  }
  // Exactly held, but where heel and toe are both down the higher of the two takes what the
  // toe's bend leaves of their distance (the foot pivots on the point that bears).
  std::printf("%d held goals, largest travel %.4f m\n", checked, worst);
  EXPECT_GT(checked, 400);
  EXPECT_LT(worst, 0.01);
}

TEST_F(FootPlantTest, StageLowersTheRootWithinItsLimitAndYieldsToCallersLegGoals) {
  std::vector<std::string> warnings;
  ASSERT_TRUE(Prepare(&warnings).ok());
  // A caller's goal on the left leg over [100, 200]: no planted left-leg goal there.
  PlannedGoal caller;
  caller.goal.effector = c.child_map[Role::kLeftFoot];
  caller.goal.frame = 150;
  caller.goal.hold_start = 100;
  caller.goal.hold_end = 200;
  caller.limb = LimbOf(c.child, c.child_map, caller.goal.effector);
  caller.solver = GoalSolver::kLimb;
  std::vector<PlannedGoal> plan = {caller};
  Motion m = mapped;
  ASSERT_TRUE(PlantFeet(in, settings, Vector3d(0.0, -1.0, 0.0), {&m, &pose, &plan, &report}).ok());
  EXPECT_TRUE(report.planted);
  EXPECT_EQ(report.plant_goals, static_cast<int>(plan.size()) - 1);
  EXPECT_FALSE(plan[0].planted);
  int left = 0;
  for (size_t i = 1; i < plan.size(); ++i) {
    EXPECT_TRUE(plan[i].planted);
    if (plan[i].side != 0) continue;
    ++left;
    EXPECT_TRUE(plan[i].goal.frame < 100 || plan[i].goal.frame > 200) << plan[i].goal.frame;
  }
  EXPECT_GT(left, 0);  // the left foot is planted elsewhere
  EXPECT_LE(report.root_drop_m, settings.max_root_drop_m + 1e-12);
  // Only the root's height changed.
  for (int f = 0; f < m.num_frames; f += 11) {
    const Vector3d d = c.child.rest_rotations_ls[0] * (m.translation(f, 0) - mapped.translation(f, 0));
    EXPECT_LT(d.head<2>().norm(), 1e-12);
    EXPECT_LE(d.z(), 1e-12);
    EXPECT_GE(d.z(), -settings.max_root_drop_m - 1e-12);
    EXPECT_EQ(m.rotations[static_cast<size_t>(f) * m.num_joints + 3],
              mapped.rotations[static_cast<size_t>(f) * m.num_joints + 3]);
  }
}

TEST_F(FootPlantTest, MeasuresTheResult) {
  std::vector<std::string> warnings;
  ASSERT_TRUE(Prepare(&warnings).ok());
  ASSERT_TRUE(MeasureFeet(Model(setup.root_scale), in, mapped, &report).ok());
  // The mapped motion measured as the result is the naive copy.
  EXPECT_EQ(report.skate_result.skating_steps, report.skate_naive.skating_steps);
  EXPECT_EQ(report.skate_result.contact_steps, report.skate_naive.contact_steps);
  EXPECT_DOUBLE_EQ(report.knee_jump_result_rad, report.knee_jump_naive_rad);
  EXPECT_GT(report.skate_source.contact_steps, 0);
}

TEST(FootPlantSettingsTest, RefusesOutOfRangeWithTheRanges) {
  const std::string ranges =
      "foot planting settings out of range (max_extension in (0.5, 1], ease, drop >= 0, "
      "touch window in [0, 1] s, swing blend > 0 s)";
  EXPECT_TRUE(ValidateFootPlantSettings(FootPlantSettings()).ok());
  auto refused = [&](void (*change)(FootPlantSettings*), const char* what) {
    FootPlantSettings s;
    change(&s);
    const Status st = ValidateFootPlantSettings(s);
    EXPECT_FALSE(st.ok()) << what;
    EXPECT_EQ(st.message, ranges) << what;
  };
  refused([](FootPlantSettings* s) { s->max_extension = 0.5; }, "max extension 0.5");
  refused([](FootPlantSettings* s) { s->max_extension = 1.01; }, "max extension above 1");
  refused([](FootPlantSettings* s) { s->root_ease_s = -0.1; }, "ease");
  refused([](FootPlantSettings* s) { s->max_root_drop_m = std::nan(""); }, "drop");
  refused([](FootPlantSettings* s) { s->touch_window_s = 1.5; }, "touch window");
  refused([](FootPlantSettings* s) { s->swing_blend_s = 0.0; }, "swing blend");
  refused([](FootPlantSettings* s) { s->swing_blend_s = INFINITY; }, "swing blend infinite");
  // The contact detector's options are checked too, with its own message.
  FootPlantSettings s;
  s.contact.smoothing_sigma_s = -1.0;
  const Status st = ValidateFootPlantSettings(s);
  EXPECT_FALSE(st.ok());
  EXPECT_EQ(st.message, ValidateFloorContactOptions(s.contact).message);
}

}  // namespace
}  // namespace mimic
