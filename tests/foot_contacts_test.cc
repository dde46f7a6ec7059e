#include "mimic/abstraction/foot_contacts.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "mimic/io/bvh.h"
#include "mimic/retarget/retarget.h"
#include "mimic/rig/anthropometry.h"
#include "mimic/rig/kinematics.h"
#include "support/mapping_fixtures.h"

namespace mimic {
namespace {

using Eigen::Vector3d;

constexpr double kMetreTol = 1e-3;  // constraint keys, model space
constexpr double kFps = 120.0;

// A heel that steps: planted for `stance` frames, swings (lifted 10 cm, moving 1.5 m/s) for
// `swing` frames, repeated; 1 mm noise-free. Returns the track and the true contact intervals.
std::vector<Vector3d> Steps(int stance, int swing, int cycles, double floor, std::vector<ContactInterval>* truth) {
  std::vector<Vector3d> p;
  double x = 0.0;
  for (int c = 0; c < cycles; ++c) {
    truth->push_back({static_cast<int>(p.size()), static_cast<int>(p.size()) + stance - 1});
    for (int f = 0; f < stance; ++f) p.emplace_back(x, 0.0, floor);
    for (int f = 0; f < swing; ++f) {
      const double s = (f + 1.0) / (swing + 1.0);
      p.emplace_back(x + 1.5 * (f + 1) / kFps, 0.0, floor + 0.10 * std::sin(M_PI * s));
    }
    x += 1.5 * swing / kFps;
  }
  return p;
}

TEST(FootContacts, FindsSyntheticStepsWithinFourFrames) {
  std::vector<ContactInterval> truth, found;
  const std::vector<Vector3d> p = Steps(60, 48, 4, 0.02, &truth);
  FloorContactOptions o;
  ASSERT_TRUE(DetectFloorContacts(p.data(), static_cast<int>(p.size()), kFps, 0.02, o, &found).ok());
  ASSERT_EQ(found.size(), truth.size());
  for (size_t i = 0; i < truth.size(); ++i) {
    std::printf("contact %zu: found [%d, %d], truth [%d, %d]\n", i, found[i].start, found[i].end, truth[i].start,
                truth[i].end);
    // The clip's first contact starts at frame 0; the smoothed speed blurs the ends a little.
    EXPECT_NEAR(found[i].start, truth[i].start, 4);
    EXPECT_NEAR(found[i].end, truth[i].end, 4);
  }
}

TEST(FootContacts, NoContactsWhileFloatingOrMoving) {
  std::vector<ContactInterval> truth, found;
  std::vector<Vector3d> p = Steps(60, 48, 3, 0.02, &truth);
  // Still steps 52 cm above this floor stand on something raised (a stair) ...
  ASSERT_TRUE(DetectFloorContacts(p.data(), static_cast<int>(p.size()), kFps, -0.5, {}, &found).ok());
  EXPECT_EQ(found.size(), truth.size());
  // ... unless raised supports are off.
  FloorContactOptions floor_only;
  floor_only.raised_supports = false;
  ASSERT_TRUE(DetectFloorContacts(p.data(), static_cast<int>(p.size()), kFps, -0.5, floor_only, &found).ok());
  EXPECT_TRUE(found.empty());
  // A foot raised and lowered in place (a knee lift, 2 Hz, 15 cm) is still only at its top
  // for an instant: no contact up there.
  std::vector<Vector3d> lift(240);
  for (size_t f = 0; f < lift.size(); ++f) lift[f] = Vector3d(0.0, 0.0, 0.25 + 0.075 * std::sin(4.0 * M_PI * f / kFps));
  ASSERT_TRUE(DetectFloorContacts(lift.data(), static_cast<int>(lift.size()), kFps, 0.0, {}, &found).ok());
  EXPECT_TRUE(found.empty());
  for (size_t f = 0; f < p.size(); ++f) p[f] = Vector3d(f * 1.0 / kFps, 0.0, 0.02);  // 1 m/s slide
  ASSERT_TRUE(DetectFloorContacts(p.data(), static_cast<int>(p.size()), kFps, 0.02, {}, &found).ok());
  EXPECT_TRUE(found.empty());
}

// A raised support bears the body's weight: given the limb's root (the hip), a still point counts
// only below it. Steps on a stair 52 cm above the floor under a hip 90 cm above them are still
// contacts; the same still steps 1.8 m up with the hip 0.8 m below them (a handstand's feet) are
// none; without the roots (the old rule) they would be; and a leg held up over its hip is a
// contact only on the frames where the point is below the hip again.
TEST(FootContacts, RaisedSupportIsBelowItsRoot) {
  std::vector<ContactInterval> truth, found;
  const std::vector<Vector3d> stair = Steps(60, 48, 3, 0.02, &truth);
  std::vector<Vector3d> hips(stair.size());
  for (size_t f = 0; f < stair.size(); ++f) hips[f] = Vector3d(stair[f].x(), 0.1, 0.92);
  const int n = static_cast<int>(stair.size());
  ASSERT_TRUE(DetectFloorContacts(stair.data(), n, kFps, -0.5, {}, &found, hips.data()).ok());
  EXPECT_EQ(found.size(), truth.size());
  std::vector<Vector3d> air = stair, low_hips = hips;
  for (size_t f = 0; f < air.size(); ++f) air[f].z() += 1.78, low_hips[f].z() = 1.0;
  ASSERT_TRUE(DetectFloorContacts(air.data(), n, kFps, 0.0, {}, &found).ok());
  EXPECT_EQ(found.size(), truth.size());  // at any height without the root
  ASSERT_TRUE(DetectFloorContacts(air.data(), n, kFps, 0.0, {}, &found, low_hips.data()).ok());
  EXPECT_TRUE(found.empty());
  // The floor's own contacts do not ask the root: a foot on the floor is on it, wherever the hip.
  std::vector<Vector3d> under = hips;
  for (Vector3d& q : under) q.z() = -0.3;
  ASSERT_TRUE(DetectFloorContacts(stair.data(), n, kFps, 0.02, {}, &found, under.data()).ok());
  EXPECT_EQ(found.size(), truth.size());
  // One still point 1.2 m up for 240 frames; its hip is at 1.0 m but rises to 1.4 m over
  // frames 120-239: the contact is those frames (the smoothed ends within a few frames).
  std::vector<Vector3d> held(240, Vector3d(0.0, 0.0, 1.2)), rising(240, Vector3d(0.0, 0.0, 1.0));
  for (int f = 120; f < 240; ++f) rising[f].z() = 1.4;
  ASSERT_TRUE(DetectFloorContacts(held.data(), 240, kFps, 0.0, {}, &found, rising.data()).ok());
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].start, 120);
  EXPECT_EQ(found[0].end, 239);
  rising[7].y() = std::nan("");
  EXPECT_FALSE(DetectFloorContacts(held.data(), 240, kFps, 0.0, {}, &found, rising.data()).ok());
}

TEST(FootContacts, RefusesBadInput) {
  std::vector<ContactInterval> found;
  std::vector<Vector3d> p(10, Vector3d::Zero());
  EXPECT_FALSE(DetectFloorContacts(p.data(), 1, kFps, 0.0, {}, &found).ok());
  EXPECT_FALSE(DetectFloorContacts(p.data(), 10, 0.0, 0.0, {}, &found).ok());
  FloorContactOptions bad;
  bad.speed_tolerance_mps = 0.0;
  EXPECT_FALSE(DetectFloorContacts(p.data(), 10, kFps, 0.0, bad, &found).ok());
  p[3].x() = std::nan("");
  EXPECT_FALSE(DetectFloorContacts(p.data(), 10, kFps, 0.0, {}, &found).ok());
}

TEST(FootContacts, SkateRatioCountsSlidesBelowFiveCentimetres) {
  SoleTracks t;
  const int nf = 121;
  for (int f = 0; f < nf; ++f) {
    t.tracks[0].emplace_back(0.0, 0.0, 0.01);             // planted
    t.tracks[2].emplace_back(f * 1.0 / kFps, 0.0, 0.01);  // slides 1 m/s: 5 cm per 20-fps step
    t.tracks[3].emplace_back(f * 1.0 / kFps, 0.0, 0.30);  // moving but high: not a contact
  }
  FootSkate at20 = FootSkateRatio(t, nf, kFps, 0.0, {});
  EXPECT_DOUBLE_EQ(at20.eval_fps, 20.0);
  EXPECT_EQ(at20.contact_steps, 40);
  EXPECT_EQ(at20.skating_steps, 20);
  EXPECT_DOUBLE_EQ(at20.ratio, 0.5);
  FootSkateOptions clip;
  clip.eval_fps = 0.0;  // at 120 fps the same slide is 8 mm per step: under 2.5 cm
  EXPECT_EQ(FootSkateRatio(t, nf, kFps, 0.0, clip).skating_steps, 0);
}

class WalkTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string error = mapping_fixtures::LoadClipOnChild(
        mapping_fixtures::SharedData("bvh/cmu_131_01_start_walk_stop.bvh"), 9.0, &walk);
    ASSERT_TRUE(error.empty()) << error;
  }
  RetargetRequest Request() const { return mapping_fixtures::BareRequest(walk); }
  mapping_fixtures::ClipOnChild walk;
  const BvhClip& clip = walk.clip;
  const BoneMap& map = walk.map;
  const BoneMap& cmap = walk.child_map;
  const Skeleton& child = walk.child;
};

TEST_F(WalkTest, PlantedFeetMeetTheirGoalsAndReportSkating) {
  RetargetSettings s;
  s.feet.enabled = true;
  RetargetResult r;
  ASSERT_TRUE(Retarget(Request(), s, &r).ok());
  const FootReport& f = r.feet;
  ASSERT_TRUE(f.measured && f.planted);
  std::printf("walk -> child: %d planted goals, plant error %.3g m, root drop %.3f m\n", f.plant_goals, f.plant_error_m,
              f.root_drop_m);
  std::printf("skate ratio @%.0f fps: source %.4f (%d/%d) naive %.4f (%d/%d) result %.4f (%d/%d)\n",
              f.skate_source.eval_fps, f.skate_source.ratio, f.skate_source.skating_steps, f.skate_source.contact_steps,
              f.skate_naive.ratio, f.skate_naive.skating_steps, f.skate_naive.contact_steps, f.skate_result.ratio,
              f.skate_result.skating_steps, f.skate_result.contact_steps);
  std::printf("skate ratio @clip %.0f fps: source %.4f naive %.4f result %.4f\n", f.skate_source_clip.eval_fps,
              f.skate_source_clip.ratio, f.skate_naive_clip.ratio, f.skate_result_clip.ratio);
  std::printf("largest knee jump (rad/frame): source %.4f naive %.4f result %.4f\n", f.knee_jump_source_rad,
              f.knee_jump_naive_rad, f.knee_jump_result_rad);
  for (int k = 0; k < 4; ++k) EXPECT_FALSE(f.contacts[k].empty()) << "sole point " << k;
  EXPECT_GT(f.plant_goals, 0);
  EXPECT_LE(f.plant_error_m, kMetreTol);
  EXPECT_LE(f.root_drop_m, s.feet.max_root_drop_m + 1e-12);
  EXPECT_TRUE(mapping_fixtures::AllFinite(r.motion));
  // Off: the same report, nothing planted, the legs as mapped.
  s.feet.enabled = false;
  RetargetResult off;
  ASSERT_TRUE(Retarget(Request(), s, &off).ok());
  EXPECT_FALSE(off.feet.planted);
  EXPECT_DOUBLE_EQ(off.feet.skate_result.ratio, off.feet.skate_naive.ratio);
}

// The toe tip is the end of the toe chain (CMU: the toe's end site), in the toe's frame, at its
// rest height above the sole; the foot's lean at rest is upright, and a foot pitched toes-down
// by 20 degrees about its crosswise axis leans forward by sin(20 deg) in its own heading.
TEST_F(WalkTest, FootPointsHaveTheToeTipAndTheFootsLean) {
  std::vector<Vector3d> heads;
  std::vector<Eigen::Quaterniond> rest;
  RestPose(clip.skeleton, &heads, &rest);
  for (int side = 0; side < 2; ++side) {
    Result<FootPoints> p = MakeFootPoints(clip.skeleton, map, side == 0);
    ASSERT_TRUE(p.ok());
    const FootPoints& fp = p.value;
    ASSERT_GE(fp.toe, 0);
    ASSERT_TRUE(fp.has_tip);
    ASSERT_TRUE(clip.skeleton.has_end_site[fp.toe]);
    const Vector3d tip = heads[fp.toe] + rest[fp.toe] * clip.skeleton.end_sites_ls[fp.toe];
    EXPECT_LT((heads[fp.toe] + rest[fp.toe] * fp.tip_ls - tip).norm(), 1e-9);
    EXPECT_GE(fp.tip_rest_m, -1e-9);
    const Vector3d sole = heads[fp.foot] + rest[fp.foot] * fp.heel_offset_ls;
    EXPECT_NEAR(fp.tip_rest_m, tip.z() - sole.z(), 1e-9);
    EXPECT_LT((FootTilt(fp, rest[fp.foot]) - Vector3d::UnitZ()).norm(), 1e-9);
    const Vector3d across = Vector3d::UnitZ().cross(fp.forward_rest_ms).normalized();
    const Eigen::Quaterniond down(Eigen::AngleAxisd(20.0 * M_PI / 180.0, across));
    const Vector3d lean = FootTilt(fp, down * rest[fp.foot]);
    EXPECT_NEAR(std::abs(lean.x()), std::sin(20.0 * M_PI / 180.0), 1e-9);
    EXPECT_NEAR(lean.y(), 0.0, 1e-9);
    EXPECT_NEAR(lean.z(), std::cos(20.0 * M_PI / 180.0), 1e-9);
  }
  // Without a toe role the tip is still the end of the chain below the foot (here the unmapped
  // toe's end site), carried rigidly by the foot.
  BoneMap no_toes = map;
  const int toe = no_toes[Role::kLeftToes];
  no_toes[Role::kLeftToes] = -1;
  Result<FootPoints> p = MakeFootPoints(clip.skeleton, no_toes, true);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p.value.toe, -1);
  ASSERT_TRUE(p.value.has_tip);
  const Vector3d tip = heads[toe] + rest[toe] * clip.skeleton.end_sites_ls[toe];
  EXPECT_LT((heads[p.value.foot] + rest[p.value.foot] * p.value.tip_ls - tip).norm(), 1e-9);
}

// Soles and knees in one pass also give the hips (the thighs' heads), the legs' roots that the
// raised-support rule asks; soles alone give none.
TEST_F(WalkTest, LegTracksGiveTheHips) {
  FootPoints feet[2];
  for (int side = 0; side < 2; ++side) feet[side] = MakeFootPoints(clip.skeleton, map, side == 0).value;
  SoleTracks soles;
  KneeAngles knees;
  ASSERT_TRUE(ComputeLegTracks(clip.skeleton, map, clip.motion, feet, &soles, &knees).ok());
  PoseTrack track;
  ASSERT_TRUE(ForwardKinematics(clip.skeleton, clip.motion, &track).ok());
  for (int side = 0; side < 2; ++side) {
    const int thigh = map[side == 0 ? Role::kLeftThigh : Role::kRightThigh];
    ASSERT_EQ(static_cast<int>(soles.hips[side].size()), clip.motion.num_frames);
    for (int f = 0; f < clip.motion.num_frames; f += 37)
      EXPECT_LT((soles.hips[side][f] - track.position(f, thigh)).norm(), 1e-9) << side << " " << f;
  }
  ASSERT_TRUE(ComputeSoleTracks(clip.skeleton, clip.motion, feet, &soles).ok());
  EXPECT_TRUE(soles.hips[0].empty() && soles.hips[1].empty());
}

// The planted result's toe tips (the core's own FK of them, SoleTracks::tips) never go below the
// target's floor (plus their rest height) on a frame with a planted goal; CMU's source toe tips
// go 2.3 cm through its own floor.
TEST_F(WalkTest, PlantedToeTipsStayOnTheFloor) {
  RetargetSettings s;
  s.feet.enabled = true;
  RetargetResult r;
  ASSERT_TRUE(Retarget(Request(), s, &r).ok());
  FootPoints feet[2];
  for (int side = 0; side < 2; ++side) feet[side] = MakeFootPoints(child, cmap, side == 0).value;
  SoleTracks tracks;
  ASSERT_TRUE(ComputeSoleTracks(child, r.motion, feet, &tracks).ok());
  double lowest = 1.0;
  for (int side = 0; side < 2; ++side) {
    ASSERT_EQ(static_cast<int>(tracks.tips[side].size()), r.motion.num_frames);
    for (const Vector3d& tip : tracks.tips[side])
      lowest = std::min(lowest, tip.z() - r.feet.target_floor_m - feet[side].tip_rest_m);
  }
  std::printf("lowest toe tip above the floor: %.4f m\n", lowest);
  EXPECT_GE(lowest, -kMetreTol);
}

// Touchdown and lift-off: over the floor a swing leaves and lands slowly (its way retimed).
// Cross-check against the same retarget without it: no more skating steps, the knee within a
// degree of the source's largest jump, goals still met; bad settings are refused.
TEST_F(WalkTest, TouchdownAndLiftOffAreRetimedOverTheFloor) {
  RetargetSettings s;
  s.feet.enabled = true;
  RetargetResult on, off;
  ASSERT_TRUE(Retarget(Request(), s, &on).ok());
  s.feet.touch_window_s = 0.0;
  ASSERT_TRUE(Retarget(Request(), s, &off).ok());
  std::printf("skating steps @20 fps: retimed %d/%d, not %d/%d; knee jump retimed %.5f not %.5f source %.5f rad\n",
              on.feet.skate_result.skating_steps, on.feet.skate_result.contact_steps,
              off.feet.skate_result.skating_steps, off.feet.skate_result.contact_steps, on.feet.knee_jump_result_rad,
              off.feet.knee_jump_result_rad, on.feet.knee_jump_source_rad);
  EXPECT_LE(on.feet.skate_result.skating_steps, off.feet.skate_result.skating_steps);
  EXPECT_LE(on.feet.skate_result.ratio, 0.02);
  EXPECT_LE(on.feet.skate_result.ratio, on.feet.skate_source.ratio);
  EXPECT_LE(on.feet.knee_jump_result_rad, on.feet.knee_jump_source_rad + M_PI / 180.0);
  EXPECT_LE(on.feet.plant_error_m, kMetreTol);
  for (double bad : {-0.1, 2.0}) {
    s.feet.touch_window_s = bad;
    RetargetResult r;
    EXPECT_FALSE(Retarget(Request(), s, &r).ok()) << "touch window " << bad;
  }
  s.feet.touch_window_s = 0.3;
  s.feet.swing_blend_s = 0.0;
  RetargetResult r;
  EXPECT_FALSE(Retarget(Request(), s, &r).ok());
}

TEST_F(WalkTest, ClearanceKeepsTheHandOutOfABoxOnItsPath) {
  RetargetSettings s;
  RetargetResult plain;
  ASSERT_TRUE(Retarget(Request(), s, &plain).ok());
  PoseTrack t;
  ASSERT_TRUE(ForwardKinematics(child, plain.motion, &t).ok());
  // A 12 cm box centred on the naive right hand's path at frame 500, and a goal that must stay
  // met: the left hand held where it is over [300, 320].
  const int hand = cmap[Role::kRightHand];
  RetargetRequest req = Request();
  Obstacle box;
  box.box_ms.center = t.position(500, hand);
  box.box_ms.half_extents = Vector3d::Constant(0.06);
  req.obstacles.push_back(box);
  EffectorGoal g;
  g.effector = cmap[Role::kLeftHand];
  g.frame = 310;
  g.hold_start = 300;
  g.hold_end = 320;
  g.location_ms = t.position(310, g.effector) + Vector3d(0.0, 0.0, 0.05);
  req.goals.push_back(g);
  s.clearance.enabled = true;
  RetargetResult r;
  ASSERT_TRUE(Retarget(req, s, &r).ok());
  std::printf("clearance: inside %d frames (deepest %.3f m) before, %d after (%.4f m), %d waypoints, %d iterations\n",
              r.clearance.frames_inside_before, r.clearance.depth_before_m, r.clearance.frames_inside_after,
              r.clearance.depth_after_m, r.clearance.waypoints, r.clearance.iterations);
  EXPECT_GT(r.clearance.frames_inside_before, 0);
  EXPECT_EQ(r.clearance.frames_inside_after, 0);
  EXPECT_LE(r.goals[0].error_after_m, kMetreTol);
  ASSERT_TRUE(ForwardKinematics(child, r.motion, &t).ok());
  for (int f = 0; f < clip.motion.num_frames; ++f) {
    const Vector3d q = t.position(f, hand) - box.box_ms.center;
    EXPECT_GT(q.cwiseAbs().maxCoeff(), 0.06 - 1e-9) << "frame " << f;
  }
  EXPECT_TRUE(mapping_fixtures::AllFinite(r.motion));
  // The box the hand touches is no obstacle during that hold.
  req.goals[0].obstacle = 0;
  req.obstacles[0].box_ms.center = g.location_ms;
  ASSERT_TRUE(Retarget(req, s, &r).ok());
  EXPECT_LE(r.goals[0].error_after_m, kMetreTol);
}

}  // namespace
}  // namespace mimic
