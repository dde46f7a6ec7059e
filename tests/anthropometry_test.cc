#include "mimic/rig/anthropometry.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "mimic/io/bvh.h"
#include "mimic/rig/kinematics.h"
#include "support/mapping_fixtures.h"

namespace mimic {
namespace {

struct Adult {
  Skeleton skeleton;
  BoneMap map;
};

bool LoadAdult(Adult* a) {
  const std::string path = mapping_fixtures::SharedData("bvh/cmu_14_37_drink_soda.bvh");
  if (!mapping_fixtures::FileExists(path)) return false;
  Result<BvhClip> clip = ReadBvhFile(path);
  if (!clip.ok()) return false;
  a->skeleton = clip.value.skeleton;
  a->map = DetectBoneMap(a->skeleton).value.map;
  return true;
}

double Dist(const std::vector<Eigen::Vector3d>& h, int a, int b) { return (h[a] - h[b]).norm(); }

TEST(Anthropometry, StatureTable) {
  EXPECT_NEAR(StatureForAge(9.0), 1.33, 1e-9);
  EXPECT_NEAR(StatureForAge(30.0), 1.72, 1e-9);
  EXPECT_NEAR(StatureForAge(0.5), 0.87, 1e-9);
  for (double age = 2.0; age <= 18.0; age += 0.25) EXPECT_NEAR(AgeForStature(StatureForAge(age)), age, 1e-6) << age;
}

TEST(Anthropometry, NineYearOldFromAdult) {
  Adult a;
  MIMIC_SKIP_IF_MISSING(mapping_fixtures::SharedData("bvh/cmu_14_37_drink_soda.bvh"));
  ASSERT_TRUE(LoadAdult(&a));
  Result<BodyScaleResult> r = DeriveScaledSkeleton(a.skeleton, a.map, {9.0, -1.0});
  ASSERT_TRUE(r.ok()) << r.status.message;
  const Skeleton& c = r.value.skeleton;
  ASSERT_TRUE(c.Validate().ok());
  EXPECT_NEAR(r.value.stature_m, 1.33, 1e-3);
  const double adult_stature = EstimateStature(a.skeleton, a.map);
  std::vector<Eigen::Vector3d> ha, hc;
  std::vector<Eigen::Quaterniond> qa, qc;
  RestPose(a.skeleton, &ha, &qa);
  RestPose(c, &hc, &qc);
  const BoneMap& m = a.map;
  auto rel = [&](double child, double adult) { return (child / r.value.stature_m) / (adult / adult_stature); };
  const double head = rel(Dist(hc, m[Role::kHead], m[Role::kLeftEye]), Dist(ha, m[Role::kHead], m[Role::kLeftEye]));
  const double upper_arm = rel(Dist(hc, m[Role::kLeftUpperArm], m[Role::kLeftForearm]),
                               Dist(ha, m[Role::kLeftUpperArm], m[Role::kLeftForearm]));
  const double forearm =
      rel(Dist(hc, m[Role::kLeftForearm], m[Role::kLeftHand]), Dist(ha, m[Role::kLeftForearm], m[Role::kLeftHand]));
  const double shin =
      rel(Dist(hc, m[Role::kLeftShin], m[Role::kLeftFoot]), Dist(ha, m[Role::kLeftShin], m[Role::kLeftFoot]));
  std::printf(
      "adult stature %.3f m -> child %.3f m (age %.1f); relative to stature: head x%.3f, upper arm x%.3f, "
      "forearm x%.3f, shin x%.3f\n",
      adult_stature, r.value.stature_m, r.value.age_years, head, upper_arm, forearm, shin);
  EXPECT_GT(head, 1.1);
  EXPECT_LT(upper_arm, 1.0);
  EXPECT_LT(forearm, 1.0);
  EXPECT_LT(shin, 1.0);
  // Directions and hierarchy kept.
  EXPECT_EQ(c.names, a.skeleton.names);
  EXPECT_EQ(c.parents, a.skeleton.parents);
  for (int j = 1; j < c.num_joints(); ++j) {
    const Eigen::Vector3d da = a.skeleton.rest_offsets_ls[j], dc = c.rest_offsets_ls[j];
    if (da.norm() > 1e-9) {
      EXPECT_GT(da.normalized().dot(dc.normalized()), 1.0 - 1e-12);
    }
  }
}

TEST(Anthropometry, ByStatureAndRefusals) {
  Adult a;
  MIMIC_SKIP_IF_MISSING(mapping_fixtures::SharedData("bvh/cmu_14_37_drink_soda.bvh"));
  ASSERT_TRUE(LoadAdult(&a));
  Result<BodyScaleResult> r = DeriveScaledSkeleton(a.skeleton, a.map, {-1.0, 1.5});
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r.value.stature_m, 1.5, 1e-3);
  EXPECT_NEAR(r.value.age_years, AgeForStature(1.5), 1e-9);
  EXPECT_FALSE(DeriveScaledSkeleton(a.skeleton, a.map, {-1.0, -1.0}).ok());
  EXPECT_FALSE(DeriveScaledSkeleton(a.skeleton, a.map, {-1.0, 7.0}).ok());
  EXPECT_FALSE(DeriveScaledSkeleton(a.skeleton, a.map, {std::nan(""), -1.0}).ok());
  BoneMap no_head = a.map;
  no_head[Role::kHead] = -1;
  Result<BodyScaleResult> nh = DeriveScaledSkeleton(a.skeleton, no_head, {9.0, -1.0});
  EXPECT_FALSE(nh.ok());
  EXPECT_NE(nh.status.message.find("head"), std::string::npos);
  BoneMap bad = a.map;
  bad[Role::kNeck] = 999;
  EXPECT_FALSE(DeriveScaledSkeleton(a.skeleton, bad, {9.0, -1.0}).ok());
  Skeleton broken = a.skeleton;
  broken.rest_offsets_ls[3].x() = std::nan("");
  EXPECT_FALSE(DeriveScaledSkeleton(broken, a.map, {9.0, -1.0}).ok());
}

}  // namespace
}  // namespace mimic
