#include "mimic/rig/ik.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "mimic/rig/kinematics.h"
#include "support/mapping_fixtures.h"

namespace mimic {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

// chest -> shoulder (upper arm) -> elbow (forearm) -> wrist (hand) -> finger; arm along +x.
Skeleton Arm() {
  Skeleton s;
  s.AddJoint("hips", -1, Vector3d(0, 0, 1.0));
  s.AddJoint("spine", 0, Vector3d(0, 0, 0.2));
  s.AddJoint("chest", 1, Vector3d(0, 0, 0.2));
  s.AddJoint("upper", 2, Vector3d(0.15, 0, 0.1), Quaterniond(Eigen::AngleAxisd(0.4, Vector3d::UnitX())));
  s.AddJoint("lower", 3, Quaterniond(Eigen::AngleAxisd(0.4, Vector3d::UnitX())).conjugate() * Vector3d(0.3, 0, 0));
  s.AddJoint("hand", 4, Quaterniond(Eigen::AngleAxisd(0.4, Vector3d::UnitX())).conjugate() * Vector3d(0.25, 0, 0));
  s.AddJoint("finger", 5, Vector3d(0.08, 0, 0));
  return s;
}

FramePose Bent(const Skeleton& s) {
  FramePose p;
  p.Resize(s.num_joints());
  p.rotations[3] = Quaterniond(Eigen::AngleAxisd(0.3, Vector3d::UnitZ()));
  p.rotations[4] = Quaterniond(Eigen::AngleAxisd(0.9, Vector3d(0, 0.3, 1).normalized()));
  p.Update(s);
  return p;
}

// Independent check: FK from the local values only.
Vector3d Fk(const Skeleton& s, const FramePose& p, int joint, const Vector3d& offset) {
  std::vector<Vector3d> pos(s.num_joints());
  std::vector<Quaterniond> rot(s.num_joints());
  ForwardKinematicsFrame(s, p.rotations.data(), p.translations.data(), pos.data(), rot.data());
  return pos[joint] + rot[joint] * offset;
}

TEST(TwoBoneIk, ReachesAndKeepsSwivel) {
  const Skeleton s = Arm();
  FramePose p = Bent(s);
  const Vector3d a = p.positions_ms[3];
  const Vector3d plane_before = (p.positions_ms[4] - a).cross(p.positions_ms[5] - a).normalized();
  IkTarget t;
  t.effector = 5;
  t.position_ms = a + Vector3d(0.3, -0.2, -0.1);
  IkReport rep;
  ASSERT_TRUE(SolveTwoBone(s, {3, 4, 5}, t, {}, &p, &rep).ok());
  const double err = (Fk(s, p, 5, Vector3d::Zero()) - t.position_ms).norm();
  std::printf("two-bone reachable: FK error %.3g m, solver says %.3g m\n", err, rep.remaining_m);
  EXPECT_LT(err, 1e-9);
  EXPECT_TRUE(rep.reached);
  // Swivel from the mapped pose: the elbow stays in the plane through the shoulder, the
  // target and the old elbow.
  const Vector3d u = (t.position_ms - a).normalized();
  const Vector3d old_elbow = Bent(s).positions_ms[4] - a;
  const Vector3d n = u.cross(old_elbow).normalized();
  const Vector3d elbow = p.positions_ms[4] - a;
  EXPECT_LT(std::abs(elbow.dot(n)), 1e-3 * elbow.norm());
  EXPECT_GT(elbow.dot(old_elbow - old_elbow.dot(u) * u), 0.0);
  (void)plane_before;
}

TEST(TwoBoneIk, OffsetOrientationAndUnreachable) {
  const Skeleton s = Arm();
  FramePose p = Bent(s);
  IkTarget t;
  t.effector = 5;
  t.offset_ls = Vector3d(0.05, 0.02, 0.0);
  t.position_ms = p.positions_ms[3] + Vector3d(0.25, -0.25, 0.1);
  t.has_orientation = true;
  t.orientation_ms = Quaterniond(Eigen::AngleAxisd(0.7, Vector3d(1, 2, 3).normalized()));
  IkReport rep;
  ASSERT_TRUE(SolveTwoBone(s, {3, 4, 5}, t, {}, &p, &rep).ok());
  EXPECT_LT((Fk(s, p, 5, t.offset_ls) - t.position_ms).norm(), 1e-6);
  EXPECT_LT(p.rotations_ms[5].angularDistance(t.orientation_ms), 1e-9);

  // A point offset without orientation: the hand follows the forearm, fixed-point passes.
  FramePose po = Bent(s);
  IkTarget ot;
  ot.effector = 5;
  ot.offset_ls = Vector3d(0.06, -0.03, 0.02);
  ot.position_ms = po.positions_ms[3] + Vector3d(0.2, -0.3, -0.15);
  ASSERT_TRUE(SolveTwoBone(s, {3, 4, 5}, ot, {}, &po, &rep).ok());
  std::printf("two-bone with a point offset: FK error %.3g m after %d passes\n",
              (Fk(s, po, 5, ot.offset_ls) - ot.position_ms).norm(), rep.iterations);
  EXPECT_LT((Fk(s, po, 5, ot.offset_ls) - ot.position_ms).norm(), 1e-6);

  FramePose far = Bent(s);
  IkTarget ft;
  ft.effector = 5;
  ft.position_ms = far.positions_ms[3] + Vector3d(0.0, -2.0, 0.5);
  ASSERT_TRUE(SolveTwoBone(s, {3, 4, 5}, ft, {}, &far, &rep).ok());
  const double expected = (ft.position_ms - far.positions_ms[3]).norm() - 0.55;
  std::printf("two-bone unreachable: remaining %.4f m (expected %.4f)\n", rep.remaining_m, expected);
  EXPECT_FALSE(rep.reached);
  EXPECT_NEAR(rep.remaining_m, expected, 1e-6);
  for (const Quaterniond& q : far.rotations) EXPECT_TRUE(q.coeffs().allFinite());
  // Straight arm pointing at the target.
  const Vector3d d1 = far.positions_ms[4] - far.positions_ms[3], d2 = far.positions_ms[5] - far.positions_ms[4];
  EXPECT_GT(d1.normalized().dot(d2.normalized()), 1.0 - 1e-9);
  // Target on the shoulder or exactly straight: still finite.
  ft.position_ms = far.positions_ms[3];
  ASSERT_TRUE(SolveTwoBone(s, {3, 4, 5}, ft, {}, &far, &rep).ok());
  for (const Quaterniond& q : far.rotations) EXPECT_TRUE(q.coeffs().allFinite());
}

TEST(TwoBoneIk, Refusals) {
  const Skeleton s = Arm();
  FramePose p = Bent(s);
  IkTarget t;
  t.effector = 5;
  IkReport rep;
  EXPECT_FALSE(SolveTwoBone(s, {4, 3, 5}, t, {}, &p, &rep).ok());   // not nested
  EXPECT_FALSE(SolveTwoBone(s, {3, 4, 99}, t, {}, &p, &rep).ok());  // out of range
  EXPECT_FALSE(SolveTwoBone(s, {3, 4, 6}, t, {}, &p, &rep).ok());   // target effector differs
  t.position_ms.x() = std::nan("");
  EXPECT_FALSE(SolveTwoBone(s, {3, 4, 5}, t, {}, &p, &rep).ok());
  t.position_ms = Vector3d::Zero();
  FramePose small;
  small.Resize(2);
  EXPECT_FALSE(SolveTwoBone(s, {3, 4, 5}, t, {}, &small, &rep).ok());
}

TEST(DlsIk, LongChainWithLimitsAndBias) {
  const Skeleton s = Arm();
  FramePose p = Bent(s);
  std::vector<DlsJoint> chain = {{1, 0.3, 2.0}, {2, 0.3, 2.0}, {3, 3.2, 1.0}, {4, 3.2, 1.0}};
  IkTarget t;
  t.effector = 6;
  t.position_ms = p.positions_ms[3] + Vector3d(0.45, -0.3, -0.2);
  IkReport rep;
  DlsScratch scratch;
  const FramePose start = p;
  ASSERT_TRUE(SolveDls(s, chain, t, {}, &p, &rep, &scratch).ok());
  const double err = (Fk(s, p, 6, Vector3d::Zero()) - t.position_ms).norm();
  std::printf("DLS reachable: FK error %.3g m after %d iterations\n", err, rep.iterations);
  EXPECT_LT(err, 1e-4);
  for (const DlsJoint& dj : chain) {
    const double dev = start.rotations[dj.joint].angularDistance(p.rotations[dj.joint]);
    EXPECT_LE(dev, dj.max_deviation_rad + 1e-9) << s.names[dj.joint];
  }
  // Unreachable within limits: finite, closest reach reported.
  FramePose q = start;
  t.position_ms = Vector3d(3.0, 0.0, 0.0);
  ASSERT_TRUE(SolveDls(s, chain, t, {}, &q, &rep, &scratch).ok());
  EXPECT_FALSE(rep.reached);
  EXPECT_GT(rep.remaining_m, 1.0);
  for (const Quaterniond& r : q.rotations) EXPECT_TRUE(r.coeffs().allFinite());
  std::printf("DLS unreachable: remaining %.3f m\n", rep.remaining_m);
}

// The analytic Jacobian against central finite differences of FK: each chain joint turned by
// +-h about each model axis through its head (RotateJointMs), the effector point re-measured.
TEST(DlsIk, JacobianMatchesFiniteDifferences) {
  const Skeleton s = Arm();
  const FramePose bent = Bent(s);
  const std::vector<DlsJoint> chain = {{1}, {2}, {3}, {4}, {5}};
  const Vector3d offset(0.03, 0.01, -0.02);
  Eigen::MatrixXd jacobian;
  PointJacobian(bent, chain, PointOnJoint(bent, 6, offset), &jacobian);
  ASSERT_EQ(jacobian.rows(), 3);
  ASSERT_EQ(jacobian.cols(), 15);
  const double h = 1e-6;
  double worst = 0.0;
  for (size_t i = 0; i < chain.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      FramePose plus = bent, minus = bent;
      RotateJointMs(s, chain[i].joint, Quaterniond(Eigen::AngleAxisd(h, Vector3d::Unit(k))), &plus);
      RotateJointMs(s, chain[i].joint, Quaterniond(Eigen::AngleAxisd(-h, Vector3d::Unit(k))), &minus);
      const Vector3d fd = (Fk(s, plus, 6, offset) - Fk(s, minus, 6, offset)) / (2.0 * h);
      worst = std::max(worst, (fd - jacobian.col(3 * static_cast<int>(i) + k)).norm());
    }
  }
  std::printf("DLS Jacobian vs central differences: largest column error %.2e m/rad\n", worst);
  EXPECT_LT(worst, 1e-7);
  // A wrong Jacobian would fail: the same check against the point's own head (no offset) differs.
  Eigen::MatrixXd at_head;
  PointJacobian(bent, chain, bent.positions_ms[6], &at_head);
  EXPECT_GT((at_head - jacobian).norm(), 1e-3);
}

TEST(DlsIk, Refusals) {
  const Skeleton s = Arm();
  FramePose p = Bent(s);
  IkTarget t;
  t.effector = 5;
  IkReport rep;
  DlsScratch scratch;
  EXPECT_FALSE(SolveDls(s, {}, t, {}, &p, &rep, &scratch).ok());
  EXPECT_FALSE(SolveDls(s, {{6, 1.0, 1.0}}, t, {}, &p, &rep, &scratch).ok());  // does not move the effector
  EXPECT_FALSE(SolveDls(s, {{3, 1.0, 0.0}}, t, {}, &p, &rep, &scratch).ok());  // zero stiffness
  t.effector = 40;
  EXPECT_FALSE(SolveDls(s, {{3, 1.0, 1.0}}, t, {}, &p, &rep, &scratch).ok());
}

}  // namespace
}  // namespace mimic
