#include "mimic/curves.h"

#include <gtest/gtest.h>

#include "mimic/kinematics.h"

namespace mimic {
namespace {

Motion TwoJointMotion(int frames) {
  Motion m = Motion::Rest(frames, 2, 30.0);
  for (int f = 0; f < frames; ++f) {
    // Joint 0 turns about Z past 180 degrees (the raw quaternion would flip sign) and moves.
    const double angle = 4.0 * f / frames;
    Eigen::Quaterniond q(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()));
    if (f % 3 == 0) q.coeffs() = -q.coeffs();  // the same rotation, other sign
    m.rotations[static_cast<size_t>(f) * 2] = q;
    m.translations[static_cast<size_t>(f) * 2] = Eigen::Vector3d(0.1 * f, 0.0, 1.0);
  }
  return m;
}

TEST(CurveChannels, SignContinuousConstantFlagsAndTranslatedJoints) {
  const int nf = 50;
  const Motion m = TwoJointMotion(nf);
  CurveChannels c;
  MakeCurveChannels(m, 2.0, &c);
  ASSERT_EQ(c.rotations.size(), 2u * 4 * nf);
  for (int f = 1; f < nf; ++f) {
    double dot = 0.0;
    for (int k = 0; k < 4; ++k) dot += c.rotations[k * nf + f] * c.rotations[k * nf + f - 1];
    EXPECT_GT(dot, 0.0) << "frame " << f;
  }
  // Same rotation as the motion's, up to sign.
  for (int f = 0; f < nf; ++f) {
    const Eigen::Quaterniond& q = m.rotation(f, 0);
    const double dot = c.rotations[0 * nf + f] * q.w() + c.rotations[1 * nf + f] * q.x() +
                       c.rotations[2 * nf + f] * q.y() + c.rotations[3 * nf + f] * q.z();
    EXPECT_NEAR(std::abs(dot), 1.0, 1e-6);
  }
  // Joint 0: w and z move, x and y stay 0. Joint 1 never moves.
  EXPECT_EQ(c.rotation_constant, (std::vector<uint8_t>{0, 1, 1, 0, 1, 1, 1, 1}));
  ASSERT_EQ(c.translated_joints, std::vector<int>{0});
  EXPECT_EQ(c.translation_constant, (std::vector<uint8_t>{0, 1, 1}));
  EXPECT_FLOAT_EQ(c.translations[0 * nf + 10], 2.0f);  // 0.1 * 10 * scale 2
  EXPECT_FLOAT_EQ(c.translations[2 * nf + 10], 2.0f);
}

TEST(ForwardKinematicsFrames, MatchesWholeClipRowsAndRefusesOutside) {
  Skeleton s;
  s.AddJoint("root", -1, Eigen::Vector3d::Zero());
  s.AddJoint("arm", 0, Eigen::Vector3d(0.0, 0.0, 0.5));
  const Motion m = TwoJointMotion(20);
  PoseTrack all, some;
  ASSERT_TRUE(ForwardKinematics(s, m, &all).ok());
  ASSERT_TRUE(ForwardKinematicsFrames(s, m, {7, 3, 7}, &some).ok());
  ASSERT_EQ(some.num_frames, 3);
  const int rows[] = {7, 3, 7};
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT((some.position(i, 1) - all.position(rows[i], 1)).norm(), 1e-12);
  }
  const Status bad = ForwardKinematicsFrames(s, m, {20}, &some);
  EXPECT_FALSE(bad.ok());
  EXPECT_NE(bad.message.find("frame 20 is outside the clip"), std::string::npos) << bad.message;
}

}  // namespace
}  // namespace mimic
