#include "mimic/transfer.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "mimic/anthropometry.h"
#include "mimic/bvh.h"
#include "mimic/kinematics.h"
#include "support/mapping_fixtures.h"

namespace mimic {
namespace {

class TransferTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string path = mapping_fixtures::SharedData("bvh/cmu_14_37_drink_soda.bvh");
    if (!mapping_fixtures::FileExists(path)) FAIL() << "missing test clip " << path;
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
  for (size_t i = 0; i < t.positions_ms.size(); ++i) worst = std::max(worst, (t.positions_ms[i] - source_track.positions_ms[i]).norm());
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
  const double err = mapping_fixtures::MaxBoneDirectionErrorDeg(clip.skeleton, source_track, target, t, Identity(target.num_joints()));
  // The naive copy of local rotations, for contrast.
  Motion naive = out;
  for (int f = 0; f < naive.num_frames; ++f) {
    NaiveCopyFrame(setup, clip.skeleton, clip.motion, target, f, &naive.rotations[static_cast<size_t>(f) * target.num_joints()],
                   &naive.translations[static_cast<size_t>(f) * target.num_joints()]);
  }
  PoseTrack tn;
  ASSERT_TRUE(ForwardKinematics(target, naive, &tn).ok());
  const double naive_err = mapping_fixtures::MaxBoneDirectionErrorDeg(clip.skeleton, source_track, target, tn, Identity(target.num_joints()));
  std::printf("A-pose + rolled bones: max bone direction error %.2e deg (naive local copy: %.1f deg) over %d frames x %d bones\n",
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
  for (int f = 0; f < out.num_frames; f += 50) {
    EXPECT_NEAR(t.position(f, 0).z(), ratio * source_track.position(f, 0).z(), 1e-9);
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
