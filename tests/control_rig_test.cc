#include "mimic/retarget/control_rig.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "mimic/rig/kinematics.h"

namespace mimic {
namespace {

constexpr double kTol = 1e-9;  // armature units: exact up to round-off

RigidFrame Compose(const RigidFrame& a, const RigidFrame& b) {
  return {a.rotation * b.rotation, a.translation + a.rotation * b.translation};
}

RigidFrame Random(std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return {Eigen::Quaterniond(n(*rng), n(*rng), n(*rng), n(*rng)).normalized(),
          Eigen::Vector3d(n(*rng), n(*rng), n(*rng)) * 0.3};
}

double Distance(const RigidFrame& a, const RigidFrame& b) {
  return (a.translation - b.translation).norm() + a.rotation.angularDistance(b.rotation);
}

// An arm: shoulder (root), elbow, wrist, hand tip, 0.3 m bones along +Y, random bends.
struct Arm {
  Skeleton skeleton;
  Motion motion;
  PoseTrack track;
};

Arm MakeArm(int frames) {
  Arm a;
  a.skeleton.AddJoint("shoulder", -1, {0.0, 0.0, 1.4});
  a.skeleton.AddJoint("elbow", 0, {0.0, 0.3, 0.0});
  a.skeleton.AddJoint("wrist", 1, {0.0, 0.3, 0.0});
  a.skeleton.AddJoint("tip", 2, {0.0, 0.1, 0.0});
  a.motion = Motion::Rest(frames, 4, 30.0);
  std::mt19937 rng(7);
  for (int f = 0; f < frames; ++f) {
    for (int j = 0; j < 4; ++j) a.motion.rotations[f * 4 + j] = Random(&rng).rotation;
    a.motion.translations[f * 4] = Eigen::Vector3d(0.01 * f, 0.0, 0.0);
  }
  EXPECT_TRUE(ForwardKinematics(a.skeleton, a.motion, &a.track).ok());
  return a;
}

RigidFrame JointAt(const Arm& a, int f, int j) { return {a.track.rotation(f, j), a.track.position(f, j)}; }

RigidFrame Basis(const Motion& bases, int f, int k) { return {bases.rotation(f, k), bases.translation(f, k)}; }

TEST(ControlRig, FollowersLandOnTheirJointsThroughTheirParents) {
  const Arm arm = MakeArm(20);
  std::mt19937 rng(11);
  // Control 0 follows the shoulder, its parent resting; control 1 follows the wrist, its parent
  // moving with control 0 (as an FK hand under a mechanism bone under the upper arm).
  ControlTarget upper;
  upper.joint = 0;
  upper.offset = Random(&rng);
  upper.parent_offset = Random(&rng);  // its rest frame
  upper.key_location = KeyLocation::kAlways;
  ControlTarget hand;
  hand.joint = 2;
  hand.offset = Random(&rng);
  hand.above = 0;
  hand.parent_offset = Random(&rng);
  hand.key_location = KeyLocation::kAlways;
  Motion bases;
  ASSERT_TRUE(SolveControls(arm.skeleton, arm.motion, {}, {upper, hand}, &bases).ok());
  ASSERT_EQ(bases.num_joints, 2);
  ASSERT_EQ(bases.num_frames, 20);
  for (int f = 0; f < 20; ++f) {
    const RigidFrame upper_frame = Compose(upper.parent_offset, Basis(bases, f, 0));
    EXPECT_LT(Distance(upper_frame, Compose(JointAt(arm, f, 0), upper.offset)), kTol) << f;
    const RigidFrame hand_frame = Compose(Compose(upper_frame, hand.parent_offset), Basis(bases, f, 1));
    EXPECT_LT(Distance(hand_frame, Compose(JointAt(arm, f, 2), hand.offset)), kTol) << f;
  }
}

TEST(ControlRig, ArmatureSpaceTakesTheObjectTransformOut) {
  const Arm arm = MakeArm(5);
  Similarity world;
  world.scale = 0.01;  // an FBX character in centimetres
  world.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()));
  world.translation = {1.0, 2.0, 0.0};
  ControlTarget c;
  c.joint = 2;
  c.key_location = KeyLocation::kAlways;
  Motion bases;
  ASSERT_TRUE(SolveControls(arm.skeleton, arm.motion, world, {c}, &bases).ok());
  for (int f = 0; f < 5; ++f) {
    const Eigen::Vector3d back = world.scale * (world.rotation * bases.translation(f, 0)) + world.translation;
    EXPECT_LT((back - arm.track.position(f, 2)).norm(), 1e-12);
    EXPECT_LT((world.rotation * bases.rotation(f, 0)).angularDistance(arm.track.rotation(f, 2)), 1e-12);
  }
}

TEST(ControlRig, AimedControlPointsAtItsJoint) {
  const Arm arm = MakeArm(10);
  ControlTarget neck;
  neck.joint = 1;
  neck.aim_joint = 3;
  Motion bases;
  ASSERT_TRUE(SolveControls(arm.skeleton, arm.motion, {}, {neck}, &bases).ok());
  for (int f = 0; f < 10; ++f) {
    const Eigen::Vector3d y = bases.rotation(f, 0) * Eigen::Vector3d::UnitY();
    const Eigen::Vector3d to = (arm.track.position(f, 3) - arm.track.position(f, 1)).normalized();
    EXPECT_GT(y.dot(to), 1.0 - 1e-12) << f;
  }
}

TEST(ControlRig, PoleLiesInTheLimbPlaneOnTheBendSide) {
  const Arm arm = MakeArm(30);
  ControlTarget pole;
  pole.kind = ControlKind::kPole;
  pole.upper = 0;
  pole.lower = 1;
  pole.end = 2;
  pole.distance = 0.5;
  pole.key_location = KeyLocation::kAlways;
  Motion bases;
  ASSERT_TRUE(SolveControls(arm.skeleton, arm.motion, {}, {pole}, &bases).ok());
  for (int f = 0; f < 30; ++f) {
    const Eigen::Vector3d s = arm.track.position(f, 0), e = arm.track.position(f, 1), w = arm.track.position(f, 2);
    const Eigen::Vector3d p = bases.translation(f, 0);
    EXPECT_NEAR((p - e).norm(), 0.5, 1e-12);
    const Eigen::Vector3d normal = (e - s).cross(w - s).normalized();
    EXPECT_LT(std::abs((p - s).dot(normal)), 1e-12) << f;  // in the plane
    const Eigen::Vector3d line = (w - s).normalized();
    const Eigen::Vector3d bend = (e - s) - (e - s).dot(line) * line;
    EXPECT_GT((p - e).dot(bend), 0.0) << f;  // on the side the elbow points to
  }
}

TEST(ControlRig, RoundOffLocationsAreNotKeyed) {
  const Arm arm = MakeArm(4);
  ControlTarget upper;  // follows the shoulder, its parent resting at the shoulder's own rest
  upper.joint = 1;
  upper.above = -1;
  upper.key_location = KeyLocation::kIfMoved;
  ControlTarget lower = upper;  // follows the wrist under the upper: a pure rotation
  lower.joint = 2;
  lower.above = 0;
  lower.parent_offset.translation = {0.0, 0.3, 0.0};
  ControlTarget rest;
  rest.kind = ControlKind::kRest;
  Motion bases;
  ASSERT_TRUE(SolveControls(arm.skeleton, arm.motion, {}, {upper, lower, rest}, &bases).ok());
  for (int f = 0; f < 4; ++f) {
    EXPECT_GT(bases.translation(f, 0).norm(), 0.1);               // moved: kept
    EXPECT_EQ(bases.translation(f, 1), Eigen::Vector3d::Zero());  // round-off: dropped
    EXPECT_EQ(bases.rotation(f, 2).coeffs(), Eigen::Quaterniond::Identity().coeffs());
  }
}

TEST(ControlRig, RefusesBadTargetsNamingTheControl) {
  const Arm arm = MakeArm(3);
  Motion bases;
  ControlTarget ok;
  ok.joint = 0;
  ControlTarget bad = ok;
  bad.joint = 9;
  Status st = SolveControls(arm.skeleton, arm.motion, {}, {ok, bad}, &bases);
  EXPECT_FALSE(st.ok());
  EXPECT_EQ(st.message, "control 1: joint index out of range");
  bad = ok;
  bad.above = 1;
  st = SolveControls(arm.skeleton, arm.motion, {}, {ok, bad}, &bases);
  EXPECT_EQ(st.message, "control 1: 'above' must name an earlier control or be -1");
  ControlTarget rest;
  rest.kind = ControlKind::kRest;
  bad = ok;
  bad.above = 0;
  st = SolveControls(arm.skeleton, arm.motion, {}, {rest, bad}, &bases);
  EXPECT_EQ(st.message, "control 1: 'above' names a control keyed at rest");
  ControlTarget pole;
  pole.kind = ControlKind::kPole;
  pole.upper = 0;
  st = SolveControls(arm.skeleton, arm.motion, {}, {pole}, &bases);
  EXPECT_EQ(st.message, "control 0: a pole needs three joint indices and a distance >= 0");
  Similarity flat;
  flat.scale = 0.0;
  EXPECT_EQ(SolveControls(arm.skeleton, arm.motion, flat, {ok}, &bases).message, "the armature's scale must be > 0");
  ControlKind kind;
  EXPECT_EQ(ParseControlKind("bone", &kind).message, "control kind must be 'follow', 'pole' or 'rest', got 'bone'");
  KeyLocation key;
  ASSERT_TRUE(ParseKeyLocation("if-moved", &key).ok());
  EXPECT_EQ(key, KeyLocation::kIfMoved);
}

}  // namespace
}  // namespace mimic
