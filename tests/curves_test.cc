#include "mimic/rig/curves.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "mimic/rig/kinematics.h"

namespace mimic {
namespace {

// Linear interpolation of the kept samples, evaluated at every sample.
std::vector<double> Rebuild(const std::vector<double>& v, const std::vector<int>& kept) {
  std::vector<double> out(v.size());
  for (size_t k = 0; k + 1 < kept.size(); ++k) {
    for (int i = kept[k]; i <= kept[k + 1]; ++i) {
      const double t = static_cast<double>(i - kept[k]) / (kept[k + 1] - kept[k]);
      out[i] = (1.0 - t) * v[kept[k]] + t * v[kept[k + 1]];
    }
  }
  if (kept.size() == 1) std::fill(out.begin(), out.end(), v[0]);
  return out;
}

TEST(ReduceLinearKeys, StaysWithinToleranceOnNoisyMotion) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 2e-5);
  std::vector<double> v(5000);
  for (size_t i = 0; i < v.size(); ++i) v[i] = 0.4 * std::sin(i * 0.01) + 0.05 * std::sin(i * 0.13) + noise(rng);
  for (double tol : {1e-6, 1e-5, 1e-4, 1e-3}) {
    std::vector<int> kept;
    ReduceLinearKeys(v.data(), static_cast<int>(v.size()), tol, &kept);
    ASSERT_EQ(kept.front(), 0);
    ASSERT_EQ(kept.back(), static_cast<int>(v.size()) - 1);
    const std::vector<double> r = Rebuild(v, kept);
    double worst = 0.0;
    for (size_t i = 0; i < v.size(); ++i) worst = std::max(worst, std::abs(r[i] - v[i]));
    EXPECT_LE(worst, tol * (1 + 1e-9)) << "tolerance " << tol;
    std::printf("tolerance %g: %zu of %zu keys kept, worst %.3g\n", tol, kept.size(), v.size(), worst);
  }
}

TEST(ReduceLinearKeysKeeping, KeepsTheExactFramesAndStaysWithinToleranceElsewhere) {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 3e-5);
  std::vector<double> v(3000);
  for (size_t i = 0; i < v.size(); ++i) v[i] = 0.3 * std::sin(i * 0.004) + noise(rng);
  std::vector<int> exact = {0, 17, 400, 401, 402, 403, 1999, 2999};
  std::vector<int> kept, plain;
  const double tol = 1e-4;
  ReduceLinearKeysKeeping(v.data(), static_cast<int>(v.size()), tol, exact, &kept);
  ReduceLinearKeys(v.data(), static_cast<int>(v.size()), tol, &plain);
  for (size_t i = 1; i < kept.size(); ++i) ASSERT_LT(kept[i - 1], kept[i]);
  for (int f : exact) EXPECT_TRUE(std::binary_search(kept.begin(), kept.end(), f)) << "frame " << f;
  const std::vector<double> r = Rebuild(v, kept);
  double worst = 0.0;
  for (size_t i = 0; i < v.size(); ++i) worst = std::max(worst, std::abs(r[i] - v[i]));
  EXPECT_LE(worst, tol * (1 + 1e-9));
  for (int f : exact) EXPECT_EQ(r[f], v[f]);
  // Piecewise reduction costs about one key per exact frame, not a key per frame.
  EXPECT_LE(kept.size(), plain.size() + exact.size() + 2);
  std::printf("%zu keys with %zu exact frames, %zu without\n", kept.size(), exact.size(), plain.size());

  // A still curve keeps its first key and one per exact frame (and the end).
  std::vector<double> still(100, 0.25);
  ReduceLinearKeysKeeping(still.data(), 100, tol, {30, 31}, &kept);
  EXPECT_EQ(kept, (std::vector<int>{0, 30, 31, 99}));
}

TEST(ReduceLinearKeys, ConstantRampAndZeroTolerance) {
  std::vector<int> kept;
  const std::vector<double> flat(100, 0.25);
  ReduceLinearKeys(flat.data(), 100, 0.0, &kept);
  EXPECT_EQ(kept, std::vector<int>{0});
  std::vector<double> ramp(100);
  for (int i = 0; i < 100; ++i) ramp[i] = 0.5 + 0.001 * i;
  ReduceLinearKeys(ramp.data(), 100, 1e-9, &kept);
  EXPECT_EQ(kept, (std::vector<int>{0, 99}));
  std::vector<double> zigzag(50);
  for (int i = 0; i < 50; ++i) zigzag[i] = (i % 2) * 1e-3;
  ReduceLinearKeys(zigzag.data(), 50, 0.0, &kept);
  EXPECT_EQ(kept.size(), 50u);
  ReduceLinearKeys(zigzag.data(), 1, 0.0, &kept);
  EXPECT_EQ(kept, std::vector<int>{0});
}

Motion TwoJointMotion(int frames) {
  Motion m = Motion::Rest(frames, 2, 30.0);
  for (int f = 0; f < frames; ++f) {
    // Joint 0 turns about Z past 180 degrees (the raw quaternion would flip sign) and moves.
    const double angle = 4.0 * f / frames + 0.01 * std::sin(f);
    Eigen::Quaterniond q(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()));
    if (f % 3 == 0) q.coeffs() = -q.coeffs();  // the same rotation, other sign
    m.rotations[static_cast<size_t>(f) * 2] = q;
    m.translations[static_cast<size_t>(f) * 2] = Eigen::Vector3d(0.1 * f, 0.0, 1.0);
  }
  return m;
}

TEST(CurveKeys, SignContinuousOneKeyForStillCurvesAndTranslatedJoints) {
  const int nf = 60;
  const Motion m = TwoJointMotion(nf);
  CurveKeySettings settings;
  settings.rotation_tolerance = 0.0;
  settings.translation_tolerance_m = 1e-9;  // the ramp below is linear up to rounding
  settings.translation_scale = 2.0;
  settings.frame_start = 1.0;
  CurveKeys keys;
  ASSERT_TRUE(MakeCurveKeys(m, settings, &keys).ok());
  ASSERT_EQ(keys.rotation_co.size(), 8u);
  // Joint 0: w and z move (a key per frame), x and y stay 0 (one key). Joint 1 never moves.
  const size_t expected[] = {2 * nf, 2, 2, 2 * nf, 2, 2, 2, 2};
  for (int c = 0; c < 8; ++c) EXPECT_EQ(keys.rotation_co[c].size(), expected[c]) << "curve " << c;
  for (int f = 0; f < nf; ++f) {
    EXPECT_FLOAT_EQ(keys.rotation_co[0][2 * f], f + 1.0f);
    const Eigen::Quaterniond& q = m.rotation(f, 0);
    const double dot = keys.rotation_co[0][2 * f + 1] * q.w() + keys.rotation_co[3][2 * f + 1] * q.z();
    EXPECT_NEAR(std::abs(dot), 1.0, 1e-6);  // the same rotation, up to sign
    if (f > 0) {
      const double step = keys.rotation_co[0][2 * f + 1] * keys.rotation_co[0][2 * f - 1] +
                          keys.rotation_co[3][2 * f + 1] * keys.rotation_co[3][2 * f - 1];
      EXPECT_GT(step, 0.0) << "frame " << f;  // consecutive keys in one hemisphere
    }
  }
  ASSERT_EQ(keys.translated_joints, std::vector<int>{0});
  EXPECT_EQ(keys.translation_co[0].size(), 4u);  // x is a ramp: its two ends
  EXPECT_FLOAT_EQ(keys.translation_co[0][3], 2.0f * 0.1f * (nf - 1));
  EXPECT_EQ(keys.translation_co[1].size(), 2u);
  EXPECT_FLOAT_EQ(keys.translation_co[2][1], 2.0f);
  EXPECT_EQ(keys.total_keys(), 2u * nf + 6 + 2 + 1 + 1);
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

TEST(CurveKeys, RefusesBadSettingsNamingThem) {
  const Motion m = TwoJointMotion(10);
  CurveKeys keys;
  auto message = [&](const CurveKeySettings& settings) { return MakeCurveKeys(m, settings, &keys).message; };
  CurveKeySettings s;
  EXPECT_TRUE(ValidateCurveKeySettings(m, s).ok());
  s.rotation_tolerance = -1e-5;
  EXPECT_EQ(message(s), "key tolerances must be >= 0");
  s = CurveKeySettings();
  s.translation_tolerance_m = std::nan("");
  EXPECT_EQ(message(s), "key tolerances must be >= 0");
  s = CurveKeySettings();
  s.translation_scale = INFINITY;
  EXPECT_EQ(message(s), "key translation_scale and frame_start must be finite");
  s = CurveKeySettings();
  s.frame_change.assign(3, Eigen::Quaterniond::Identity());
  EXPECT_EQ(message(s), "key frame_change needs one rotation per joint (or none)");
  s = CurveKeySettings();
  s.exact_frames = {{1}};
  EXPECT_EQ(message(s), "exact_frames needs one list of frames per joint (or none)");
  s.exact_frames = {{1, 1}, {}};
  EXPECT_EQ(message(s), "exact_frames must be increasing frames inside the clip (0-9)");
  s.exact_frames = {{}, {10}};
  EXPECT_EQ(message(s), "exact_frames must be increasing frames inside the clip (0-9)");
}

}  // namespace
}  // namespace mimic
