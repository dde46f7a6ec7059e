#include "mimic/retarget/transfer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "mimic/io/bvh.h"
#include "mimic/rig/anthropometry.h"
#include "mimic/rig/kinematics.h"
#include "support/mapping_fixtures.h"

namespace mimic {
namespace {

// The source motion mapped onto `target` and posed (FK of the transfer's result); the mapped
// motion goes to `mapped` when given.
PoseTrack MapAndPose(const Skeleton& source, const BoneMap& source_map, const Motion& motion, const Skeleton& target,
                     const BoneMap& target_map, const TransferOptions& options = {}, Motion* mapped = nullptr) {
  TransferSetup setup;
  Motion out;
  TransferScratch scratch;
  PoseTrack track;
  EXPECT_TRUE(PrepareTransfer(source, source_map, target, target_map, options, &setup).ok());
  EXPECT_TRUE(TransferMotion(setup, source, motion, target, &out, &scratch).ok());
  EXPECT_TRUE(ForwardKinematics(target, out, &track).ok());
  if (mapped) *mapped = std::move(out);
  return track;
}

class TransferTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string path = mapping_fixtures::SharedData("bvh/cmu_14_37_drink_soda.bvh");
    MIMIC_SKIP_IF_MISSING(path);
    Result<BvhClip> c = ReadBvhFile(path);
    ASSERT_TRUE(c.ok());
    clip = c.value;
    map = DetectBoneMap(clip.skeleton).value.map;
    ASSERT_TRUE(ForwardKinematics(clip.skeleton, clip.motion, &source_track).ok());
  }
  BvhClip clip;
  BoneMap map;
  PoseTrack source_track;
};

std::vector<int> Identity(int n) {
  std::vector<int> v(n);
  for (int i = 0; i < n; ++i) v[i] = i;
  return v;
}

TEST_F(TransferTest, SameRigIsExact) {
  TransferSetup setup;
  ASSERT_TRUE(PrepareTransfer(clip.skeleton, map, clip.skeleton, map, {}, &setup).ok());
  EXPECT_NEAR(setup.root_scale, 1.0, 1e-12);
  Motion out;
  TransferScratch scratch;
  ASSERT_TRUE(TransferMotion(setup, clip.skeleton, clip.motion, clip.skeleton, &out, &scratch).ok());
  PoseTrack t;
  ASSERT_TRUE(ForwardKinematics(clip.skeleton, out, &t).ok());
  double worst = 0.0;
  for (size_t i = 0; i < t.positions_ms.size(); ++i)
    worst = std::max(worst, (t.positions_ms[i] - source_track.positions_ms[i]).norm());
  std::printf("same rig: max joint position difference %.3g m\n", worst);
  EXPECT_LT(worst, 1e-9);
  EXPECT_TRUE(mapping_fixtures::NoHemisphereFlips(out));
}

TEST_F(TransferTest, APoseRolledRigKeepsWorldBoneDirections) {
  const Skeleton target = mapping_fixtures::APoseRolled(clip.skeleton, map);
  ASSERT_TRUE(target.Validate().ok());
  const BoneMap tmap = DetectBoneMap(target).value.map;
  TransferSetup setup;
  ASSERT_TRUE(PrepareTransfer(clip.skeleton, map, target, tmap, {}, &setup).ok());
  Motion out;
  TransferScratch scratch;
  ASSERT_TRUE(TransferMotion(setup, clip.skeleton, clip.motion, target, &out, &scratch).ok());
  PoseTrack t;
  ASSERT_TRUE(ForwardKinematics(target, out, &t).ok());
  const double err =
      mapping_fixtures::MaxBoneDirectionErrorDeg(clip.skeleton, source_track, target, t, Identity(target.num_joints()));
  // The naive copy of local rotations, for contrast.
  Motion naive = out;
  for (int f = 0; f < naive.num_frames; ++f) {
    NaiveCopyFrame(setup, clip.motion, target, &scratch, f,
                   &naive.rotations[static_cast<size_t>(f) * target.num_joints()],
                   &naive.translations[static_cast<size_t>(f) * target.num_joints()]);
  }
  PoseTrack tn;
  ASSERT_TRUE(ForwardKinematics(target, naive, &tn).ok());
  const double naive_err = mapping_fixtures::MaxBoneDirectionErrorDeg(clip.skeleton, source_track, target, tn,
                                                                      Identity(target.num_joints()));
  std::printf(
      "A-pose + rolled bones: max bone direction error %.2e deg (naive local copy: %.1f deg) over %d frames x %d "
      "bones\n",
      err, naive_err, t.num_frames, target.num_joints() - 1);
  EXPECT_LT(err, mapping_fixtures::kDegTol);
  EXPECT_GT(naive_err, 10.0);
  EXPECT_TRUE(mapping_fixtures::NoHemisphereFlips(out));
  EXPECT_TRUE(mapping_fixtures::AllFinite(out));
}

// A point on a source bone (a SELF site: mouth on the head, a sensor on the hand) lands on the
// same world point on a same-proportioned rig with other rest frames, and scales with the bone.
TEST_F(TransferTest, MapOffsetFollowsTheBone) {
  const Skeleton target = mapping_fixtures::APoseRolled(clip.skeleton, map);
  const BoneMap tmap = DetectBoneMap(target).value.map;
  TransferSetup setup;
  ASSERT_TRUE(PrepareTransfer(clip.skeleton, map, target, tmap, {}, &setup).ok());
  Motion out;
  TransferScratch scratch;
  ASSERT_TRUE(TransferMotion(setup, clip.skeleton, clip.motion, target, &out, &scratch).ok());
  PoseTrack t;
  ASSERT_TRUE(ForwardKinematics(target, out, &t).ok());
  const Eigen::Vector3d off(0.02, -0.1, 0.05);
  double worst = 0.0;
  for (Role r : {Role::kHead, Role::kLeftHand, Role::kRightForearm}) {
    Result<Eigen::Vector3d> mapped = MapOffsetToTarget(setup, tmap[r], off);
    ASSERT_TRUE(mapped.ok());
    for (int f = 0; f < out.num_frames; f += 25) {
      const Eigen::Vector3d ps = source_track.position(f, map[r]) + source_track.rotation(f, map[r]) * off;
      const Eigen::Vector3d pt = t.position(f, tmap[r]) + t.rotation(f, tmap[r]) * mapped.value;
      worst = std::max(worst, (ps - pt).norm());
    }
  }
  std::printf("offsets carried to the A-pose rolled rig: max world difference %.2e m\n", worst);
  EXPECT_LT(worst, 1e-9);
  Result<BodyScaleResult> child = DeriveScaledSkeleton(clip.skeleton, map, {9.0, -1.0});
  ASSERT_TRUE(PrepareTransfer(clip.skeleton, map, child.value.skeleton, map, {}, &setup).ok());
  const int fore = map[Role::kLeftForearm];
  Result<Eigen::Vector3d> scaled = MapOffsetToTarget(setup, fore, off);
  ASSERT_TRUE(scaled.ok());
  std::vector<Eigen::Vector3d> ha, hc;
  std::vector<Eigen::Quaterniond> qa, qc;
  RestPose(clip.skeleton, &ha, &qa);
  RestPose(child.value.skeleton, &hc, &qc);
  const double ratio = (hc[map[Role::kLeftHand]] - hc[fore]).norm() / (ha[map[Role::kLeftHand]] - ha[fore]).norm();
  EXPECT_NEAR(scaled.value.norm(), ratio * off.norm(), 1e-12);
  EXPECT_FALSE(MapOffsetToTarget(setup, -1, off).ok());
  EXPECT_FALSE(MapOffsetToTarget(setup, fore, Eigen::Vector3d(std::nan(""), 0, 0)).ok());
}

TEST_F(TransferTest, ChildRootScaledByLegLength) {
  Result<BodyScaleResult> child = DeriveScaledSkeleton(clip.skeleton, map, {9.0, -1.0});
  ASSERT_TRUE(child.ok());
  const Skeleton& target = child.value.skeleton;
  TransferSetup setup;
  ASSERT_TRUE(PrepareTransfer(clip.skeleton, map, target, map, {}, &setup).ok());
  const double ratio = LegLength(target, map) / LegLength(clip.skeleton, map);
  EXPECT_NEAR(setup.root_scale, ratio, 1e-12);
  Motion out;
  TransferScratch scratch;
  ASSERT_TRUE(TransferMotion(setup, clip.skeleton, clip.motion, target, &out, &scratch).ok());
  PoseTrack t;
  ASSERT_TRUE(ForwardKinematics(target, out, &t).ok());
  // Over the source's floor (its lowest sole point) the hips stand at the target's standing
  // height, plus the source's rise or drop from its own, scaled.
  const double floor = scratch.floor_m;
  EXPECT_LT(floor, source_track.position(0, map[Role::kLeftFoot]).z());
  const double hs = StandingHipHeight(clip.skeleton, map), ht = StandingHipHeight(target, map);
  EXPECT_GT(hs, ht);
  for (int f = 0; f < out.num_frames; f += 50) {
    EXPECT_NEAR(t.position(f, 0).z() - floor - ht, ratio * (source_track.position(f, 0).z() - floor - hs), 1e-9);
    const Eigen::Vector3d ds = source_track.position(f, 0) - source_track.position(0, 0);
    const Eigen::Vector3d dt = t.position(f, 0) - t.position(0, 0);
    EXPECT_NEAR(dt.x(), ratio * ds.x(), 1e-9);
    EXPECT_NEAR(dt.y(), ratio * ds.y(), 1e-9);
  }
  std::printf("child root scale (leg-length ratio) %.4f\n", ratio);
  TransferOptions fixed;
  fixed.root_scale = 0.5;
  ASSERT_TRUE(PrepareTransfer(clip.skeleton, map, target, map, fixed, &setup).ok());
  EXPECT_EQ(setup.root_scale, 0.5);
}

// The target with its root's rest head moved (Mixamo's Hips 1 m up where the BVH has them at
// 0) and with every rest frame turned (an object rotation folded into the root, FBX bone
// orientations): the mapped motion is the same in model space.
TEST_F(TransferTest, RootRestPlacementAndRestFramesDoNotMoveTheResult) {
  Result<BodyScaleResult> child = DeriveScaledSkeleton(clip.skeleton, map, {9.0, -1.0});
  ASSERT_TRUE(child.ok());
  const Skeleton& target = child.value.skeleton;
  const PoseTrack expected = MapAndPose(clip.skeleton, map, clip.motion, target, map);

  Skeleton raised = target;
  raised.rest_offsets_ls[0] += Eigen::Vector3d(0.3, -0.2, 1.0);
  std::vector<Eigen::Quaterniond> turned(target.num_joints());
  for (int j = 0; j < target.num_joints(); ++j) {
    turned[j] = (Eigen::AngleAxisd(0.3 + 0.1 * j, Eigen::Vector3d(1, 2, 3).normalized()) *
                 Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()))
                    .normalized();
  }
  Skeleton reoriented;
  Motion unused;
  ASSERT_TRUE(ReorientRest(raised, Motion::Rest(1, raised.num_joints(), 30.0), turned, &reoriented, &unused).ok());
  const PoseTrack got = MapAndPose(clip.skeleton, map, clip.motion, reoriented, map);
  double worst = 0.0;
  for (size_t i = 0; i < got.positions_ms.size(); ++i)
    worst = std::max(worst, (got.positions_ms[i] - expected.positions_ms[i]).norm());
  std::printf("root rest head moved 1 m and rest frames turned: joints move %.2e m\n", worst);
  EXPECT_LT(worst, 1e-9);
}

// A separate root bone at the origin with the hips under it (Rigify's root + torso, Unreal's
// root + pelvis): the root bone carries the motion and the hips go where they go without it.
TEST_F(TransferTest, RootBoneAboveTheHipsCarriesTheHipsMotion) {
  Result<BodyScaleResult> child = DeriveScaledSkeleton(clip.skeleton, map, {9.0, -1.0});
  ASSERT_TRUE(child.ok());
  const Skeleton& target = child.value.skeleton;
  Skeleton rooted;
  rooted.AddJoint("root", -1, Eigen::Vector3d::Zero());
  for (int j = 0; j < target.num_joints(); ++j) {
    rooted.AddJoint(target.names[j], target.parents[j] + 1, target.rest_offsets_ls[j], target.rest_rotations_ls[j]);
    rooted.end_sites_ls[j + 1] = target.end_sites_ls[j];
    rooted.has_end_site[j + 1] = target.has_end_site[j];
  }
  ASSERT_TRUE(rooted.Validate().ok());
  const BoneMap rooted_map = DetectBoneMap(rooted).value.map;
  ASSERT_EQ(rooted_map[Role::kHips], 1);
  const PoseTrack expected = MapAndPose(clip.skeleton, map, clip.motion, target, map);
  Motion out;
  const PoseTrack got = MapAndPose(clip.skeleton, map, clip.motion, rooted, rooted_map, {}, &out);
  double worst = 0.0;
  for (int f = 0; f < got.num_frames; ++f) {
    for (int j = 0; j < target.num_joints(); ++j)
      worst = std::max(worst, (got.position(f, j + 1) - expected.position(f, j)).norm());
    EXPECT_TRUE(out.rotation(f, 0).isApprox(Eigen::Quaterniond::Identity(), 1e-12));
  }
  std::printf("root bone above the hips: joints differ by %.2e m\n", worst);
  EXPECT_LT(worst, 1e-9);
}

// On a walk (CMU 131_01: starts, walks about 4 m, stops).
TEST(TransferWalkTest, RootMotionModes) {
  const std::string path = mapping_fixtures::SharedData("bvh/cmu_131_01_start_walk_stop.bvh");
  MIMIC_SKIP_IF_MISSING(path);
  Result<BvhClip> c = ReadBvhFile(path);
  ASSERT_TRUE(c.ok());
  const BvhClip& clip = c.value;
  const BoneMap map = DetectBoneMap(clip.skeleton).value.map;
  PoseTrack source_track;
  ASSERT_TRUE(ForwardKinematics(clip.skeleton, clip.motion, &source_track).ok());
  Result<BodyScaleResult> child = DeriveScaledSkeleton(clip.skeleton, map, {9.0, -1.0});
  ASSERT_TRUE(child.ok());
  const Skeleton& target = child.value.skeleton;
  auto hips_track = [&](RootMotion mode) {
    TransferOptions o;
    o.root_motion = mode;
    const PoseTrack t = MapAndPose(clip.skeleton, map, clip.motion, target, map, o);
    std::vector<Eigen::Vector3d> hips;
    for (int f = 0; f < t.num_frames; ++f) hips.push_back(t.position(f, 0));
    return hips;
  };
  const auto scaled = hips_track(RootMotion::kScaled);
  const auto source = hips_track(RootMotion::kSource);
  const auto in_place = hips_track(RootMotion::kInPlace);
  const int last = static_cast<int>(scaled.size()) - 1;
  double travel_source = 0.0, travel_in_place = 0.0;
  for (int f = 0; f <= last; ++f) {
    const Eigen::Vector3d s = source_track.position(f, 0);
    EXPECT_NEAR(source[f].x(), s.x(), 1e-9);  // the source's own travel, unscaled
    EXPECT_NEAR(source[f].y(), s.y(), 1e-9);
    EXPECT_NEAR(scaled[f].z(), source[f].z(), 1e-9);  // the height is scaled in every mode
    EXPECT_NEAR(in_place[f].z(), source[f].z(), 1e-9);
    travel_source = std::max(travel_source, (s - source_track.position(0, 0)).head<2>().norm());
    travel_in_place = std::max(travel_in_place, (in_place[f] - in_place[0]).head<2>().norm());
  }
  std::printf("hips travel: source %.3f m, in place %.3f m\n", travel_source, travel_in_place);
  EXPECT_GT(travel_source, 2.0);
  EXPECT_LT(travel_in_place, 0.1 * travel_source);
  RootMotion parsed;
  EXPECT_TRUE(ParseRootMotion("in-place", &parsed).ok());
  EXPECT_EQ(parsed, RootMotion::kInPlace);
  const Status bad = ParseRootMotion("inplace", &parsed);
  EXPECT_FALSE(bad.ok());
  EXPECT_NE(bad.message.find("'inplace'"), std::string::npos);
}

TEST_F(TransferTest, Refusals) {
  TransferSetup setup;
  BoneMap bad = map;
  bad[Role::kNeck] = 500;
  EXPECT_FALSE(PrepareTransfer(clip.skeleton, bad, clip.skeleton, map, {}, &setup).ok());
  EXPECT_FALSE(PrepareTransfer(clip.skeleton, map, clip.skeleton, bad, {}, &setup).ok());
  TransferOptions nan_scale;
  nan_scale.root_scale = std::nan("");
  EXPECT_FALSE(PrepareTransfer(clip.skeleton, map, clip.skeleton, map, nan_scale, &setup).ok());
  Skeleton broken = clip.skeleton;
  broken.names[2] = "";
  EXPECT_FALSE(PrepareTransfer(broken, map, clip.skeleton, map, {}, &setup).ok());
  ASSERT_TRUE(PrepareTransfer(clip.skeleton, map, clip.skeleton, map, {}, &setup).ok());
  Motion out;
  TransferScratch scratch;
  Motion short_motion = clip.motion;
  short_motion.rotations.pop_back();
  EXPECT_FALSE(TransferMotion(setup, clip.skeleton, short_motion, clip.skeleton, &out, &scratch).ok());
  Skeleton other = clip.skeleton;
  other.AddJoint("extra", 0, Eigen::Vector3d::UnitX());
  EXPECT_FALSE(TransferMotion(setup, clip.skeleton, clip.motion, other, &out, &scratch).ok());
}

}  // namespace
}  // namespace mimic
