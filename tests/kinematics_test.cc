#include "mimic/rig/kinematics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "mimic/base/math.h"

namespace mimic {
namespace {

constexpr double kMetreTol = 1e-9;  // exact arithmetic cases, metres

// root -> a (1 m up) -> b (0.5 m along +x of a)
Skeleton Chain() {
  Skeleton s;
  s.AddJoint("root", -1, {0, 0, 1});
  s.AddJoint("a", 0, {0, 0, 1});
  s.AddJoint("b", 1, {0.5, 0, 0});
  return s;
}

TEST(Skeleton, ValidateNamesEachProblem) {
  Skeleton s = Chain();
  EXPECT_TRUE(s.Validate().ok());
  Skeleton dup = Chain();
  dup.names[2] = "a";
  EXPECT_NE(dup.Validate().message.find("duplicate joint name 'a'"), std::string::npos);
  Skeleton order = Chain();
  order.parents[1] = 2;
  EXPECT_NE(order.Validate().message.find("'a' has parent index 2"), std::string::npos);
  Skeleton nan = Chain();
  nan.rest_offsets_ls[2].x() = NAN;
  EXPECT_NE(nan.Validate().message.find("'b' has a non-finite offset"), std::string::npos);
  Skeleton rot = Chain();
  rot.rest_rotations_ls[1] = Eigen::Quaterniond(2, 0, 0, 0);
  EXPECT_NE(rot.Validate().message.find("'a' has a rest rotation"), std::string::npos);
  Skeleton empty;
  EXPECT_FALSE(empty.Validate().ok());
  Skeleton two_roots = Chain();
  two_roots.parents[1] = -1;
  EXPECT_FALSE(two_roots.Validate().ok());
}

TEST(ForwardKinematics, MatchesHandComputedPose) {
  const Skeleton s = Chain();
  Motion m = Motion::Rest(2, 3, 30);
  // Frame 1: root moves +x by 2, a rotates 90 deg about z: b goes from +x to +y.
  m.translations[3 + 0] = {2, 0, 0};
  m.rotations[3 + 1] = Eigen::Quaterniond(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()));
  PoseTrack t;
  ASSERT_TRUE(ForwardKinematics(s, m, &t).ok());
  EXPECT_LT((t.position(0, 2) - Eigen::Vector3d(0.5, 0, 2)).norm(), kMetreTol);
  EXPECT_LT((t.position(1, 0) - Eigen::Vector3d(2, 0, 1)).norm(), kMetreTol);
  EXPECT_LT((t.position(1, 1) - Eigen::Vector3d(2, 0, 2)).norm(), kMetreTol);
  EXPECT_LT((t.position(1, 2) - Eigen::Vector3d(2, 0.5, 2)).norm(), kMetreTol);
}

TEST(ForwardKinematics, RestRotationsChangeFramesNotRestPositions) {
  Skeleton s = Chain();
  // Give 'a' a rest frame rotated 90 deg about y; its child's offset is in that frame.
  s.rest_rotations_ls[1] = Eigen::Quaterniond(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitY()));
  std::vector<Eigen::Vector3d> p;
  std::vector<Eigen::Quaterniond> q;
  RestPose(s, &p, &q);
  // a's head stays at (0, 0, 2); b's offset +x in a's frame points along world -z.
  EXPECT_LT((p[1] - Eigen::Vector3d(0, 0, 2)).norm(), kMetreTol);
  EXPECT_LT((p[2] - Eigen::Vector3d(0, 0, 1.5)).norm(), kMetreTol);
  EXPECT_LT(q[2].angularDistance(s.rest_rotations_ls[1]), 1e-12);
}

TEST(ForwardKinematics, RefusesMismatchedMotion) {
  const Skeleton s = Chain();
  Motion m = Motion::Rest(2, 2, 30);
  PoseTrack t;
  const Status st = ForwardKinematics(s, m, &t);
  EXPECT_FALSE(st.ok());
  EXPECT_NE(st.message.find("2 joints, skeleton has 3"), std::string::npos);
  Motion bad = Motion::Rest(2, 3, 30);
  bad.rotations[4] = Eigen::Quaterniond(0, 0, 0, 0);
  EXPECT_NE(ForwardKinematics(s, bad, &t).message.find("frame 1, joint 'a'"), std::string::npos);
}

TEST(ReorientRest, KeepsEveryJointPositionAndFrameDelta) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 1);
  Skeleton s;
  s.AddJoint("root", -1, {0, 0, 1});
  for (int j = 1; j < 8; ++j) s.AddJoint("j" + std::to_string(j), (j - 1) / 2, {n(rng), n(rng), n(rng)});
  Motion m = Motion::Rest(20, s.num_joints(), 60);
  auto random_q = [&] { return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized(); };
  for (auto& q : m.rotations) q = random_q();
  for (auto& t : m.translations) t = {n(rng) * 0.1, n(rng) * 0.1, n(rng) * 0.1};
  std::vector<Eigen::Quaterniond> new_rest(s.num_joints());
  for (auto& q : new_rest) q = random_q();
  Skeleton s2;
  Motion m2;
  ASSERT_TRUE(ReorientRest(s, m, new_rest, &s2, &m2).ok());
  PoseTrack a, b;
  ASSERT_TRUE(ForwardKinematics(s, m, &a).ok());
  ASSERT_TRUE(ForwardKinematics(s2, m2, &b).ok());
  std::vector<Eigen::Vector3d> rp;
  std::vector<Eigen::Quaterniond> rq, rq2;
  RestPose(s, &rp, &rq);
  RestPose(s2, &rp, &rq2);
  for (int j = 0; j < s.num_joints(); ++j) EXPECT_LT(rq2[j].angularDistance(new_rest[j]), 1e-9);
  for (size_t i = 0; i < a.positions_ms.size(); ++i) {
    const int j = static_cast<int>(i % s.num_joints());
    EXPECT_LT((a.positions_ms[i] - b.positions_ms[i]).norm(), 1e-9);
    // Same world-space delta from rest: W A^-1 == W' A'^-1.
    const Eigen::Quaterniond da = a.rotations_ms[i] * rq[j].conjugate();
    const Eigen::Quaterniond db = b.rotations_ms[i] * new_rest[j].conjugate();
    EXPECT_LT(da.angularDistance(db), 1e-9);
  }
  EXPECT_FALSE(ReorientRest(s, m, {}, &s2, &m2).ok());
}

TEST(ForwardKinematicsSubset, MatchesFullFkOnTheChainsAsked) {
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0, 1);
  Skeleton s;
  s.AddJoint("root", -1, {0, 0, 1});
  for (int j = 1; j < 12; ++j) s.AddJoint("j" + std::to_string(j), (j - 1) / 2, {n(rng), n(rng), n(rng)});
  Motion m = Motion::Rest(15, s.num_joints(), 30);
  for (auto& q : m.rotations) q = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
  for (auto& t : m.translations) t = {0.1 * n(rng), 0.1 * n(rng), 0.1 * n(rng)};
  PoseTrack full, part;
  ASSERT_TRUE(ForwardKinematics(s, m, &full).ok());
  ASSERT_TRUE(ForwardKinematicsSubset(s, m, {9, 6, 9}, &part).ok());
  // Only the joints asked for are stored (their ancestors are computed, not kept).
  EXPECT_EQ(part.columns(), 2);
  EXPECT_EQ(part.positions_ms.size(), 15u * 2);
  for (int j = 0; j < 12; ++j) EXPECT_EQ(part.has(j), j == 9 || j == 6) << j;
  for (int f = 0; f < 15; ++f) {
    for (int j : {9, 6}) {
      EXPECT_LT((full.position(f, j) - part.position(f, j)).norm(), 1e-15);
      EXPECT_LT(full.rotation(f, j).angularDistance(part.rotation(f, j)), 1e-12);
    }
  }
  // A full FK into the same track makes it whole again.
  ASSERT_TRUE(ForwardKinematics(s, m, &part).ok());
  EXPECT_EQ(part.columns(), 12);
  EXPECT_TRUE(part.has(4));
  EXPECT_FALSE(ForwardKinematicsSubset(s, m, {12}, &part).ok());
  // What it computes: the joints asked for and their ancestors, parents first (-1 skipped).
  EXPECT_EQ(JointsWithAncestors(s, {9, -1, 6, 9}), (std::vector<int>{0, 1, 2, 4, 6, 9}));
  EXPECT_TRUE(JointsWithAncestors(s, {}).empty());
}

TEST(LocalPoseFromModel, InvertsForwardKinematics) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 1);
  Skeleton s;
  s.AddJoint("root", -1, {0, 0, 1}, Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized());
  for (int j = 1; j < 6; ++j) {
    s.AddJoint("j" + std::to_string(j), j - 1, {n(rng), n(rng), n(rng)},
               Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized());
  }
  Motion m = Motion::Rest(10, s.num_joints(), 30);
  for (auto& q : m.rotations) q = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
  for (size_t i = 0; i < m.translations.size(); i += 2) m.translations[i] = {n(rng), n(rng), n(rng)};
  PoseTrack t;
  ASSERT_TRUE(ForwardKinematics(s, m, &t).ok());
  Motion back;
  ASSERT_TRUE(LocalPoseFromModel(s, t, 30, &back).ok());
  for (size_t i = 0; i < m.rotations.size(); ++i) {
    EXPECT_LT(back.rotations[i].angularDistance(m.rotations[i]), 1e-9);
    EXPECT_LT((back.translations[i] - m.translations[i]).norm(), 1e-9);
  }
  PoseTrack wrong = t;
  wrong.num_joints = 3;
  EXPECT_FALSE(LocalPoseFromModel(s, wrong, 30, &back).ok());
}

}  // namespace
}  // namespace mimic
