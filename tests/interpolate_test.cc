#include "mimic/retarget/interpolate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "support/mapping_fixtures.h"

namespace mimic {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

// A source whose two joints speed up and slow down unevenly.
Motion Source(int frames) {
  Motion m = Motion::Rest(frames, 2, 120.0);
  for (int f = 0; f < frames; ++f) {
    const double t = static_cast<double>(f) / (frames - 1);
    const double a = 1.2 * (t - std::sin(2 * M_PI * t) / (2 * M_PI)) + 0.2 * t * t;
    m.rotations[f * 2] = Quaterniond(Eigen::AngleAxisd(a, Vector3d::UnitZ()));
    m.rotations[f * 2 + 1] = Quaterniond(Eigen::AngleAxisd(0.5 * a * a, Vector3d(1, 1, 0).normalized()));
  }
  return m;
}

// Independent s_hat: arc length of the joints' angle steps, by angle-axis.
std::vector<double> ReferenceProgress(const Motion& m, int k0, int k1) {
  std::vector<double> s(k1 - k0 + 1, 0.0);
  for (int f = k0; f < k1; ++f) {
    double sum = 0.0;
    for (int j = 0; j < m.num_joints; ++j) {
      const double a = Eigen::AngleAxisd(m.rotation(f, j).conjugate() * m.rotation(f + 1, j)).angle();
      const double w = std::min(a, 2 * M_PI - a);
      sum += w * w;
    }
    s[f - k0 + 1] = s[f - k0] + std::sqrt(sum);
  }
  for (double& v : s) v /= s.back();
  return s;
}

TEST(Progress, MatchesEquationsOneAndTwo) {
  const Motion m = Source(121);
  std::vector<double> s(81);
  ASSERT_TRUE(ComputeProgress(m, {0, 1}, 20, 100, s.data()).ok());
  const std::vector<double> ref = ReferenceProgress(m, 20, 100);
  double worst = 0.0;
  for (size_t i = 0; i < s.size(); ++i) {
    worst = std::max(worst, std::abs(s[i] - ref[i]));
    if (i > 0) {
      EXPECT_GE(s[i], s[i - 1]);
    }
  }
  EXPECT_EQ(s.front(), 0.0);
  EXPECT_EQ(s.back(), 1.0);
  EXPECT_LT(worst, 1e-9);
  // A still source: linear time.
  const Motion still = Motion::Rest(10, 2, 30.0);
  std::vector<double> lin(10);
  ASSERT_TRUE(ComputeProgress(still, {0, 1}, 0, 9, lin.data()).ok());
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(lin[i], i / 9.0, 1e-12);
}

TEST(Interpolate, ProfileProgressEqualsSHat) {
  const Motion source = Source(121);
  Motion target = Source(121);  // "mapped" motion
  ChainKeys keys;
  keys.joints = {0, 1};
  keys.source_joints = {0, 1};
  keys.frames = {10, 60, 110};
  const Quaterniond k0a(Eigen::AngleAxisd(0.1, Vector3d::UnitX())), k0b(Eigen::AngleAxisd(-0.3, Vector3d::UnitY()));
  const Quaterniond k1a(Eigen::AngleAxisd(1.4, Vector3d(0, 1, 1).normalized())),
      k1b(Eigen::AngleAxisd(0.8, Vector3d::UnitZ()));
  const Quaterniond k2a(Eigen::AngleAxisd(0.5, Vector3d::UnitZ())), k2b(Eigen::AngleAxisd(0.2, Vector3d::UnitX()));
  keys.rotations = {k0a, k0b, k1a, k1b, k2a, k2b};
  InterpolateScratch scratch;
  ASSERT_TRUE(InterpolateChain(keys, source, InterpolationMode::kProfile, &target, &scratch).ok());
  double worst = 0.0;
  for (int k = 0; k + 1 < 3; ++k) {
    const int a = keys.frames[k], b = keys.frames[k + 1];
    const std::vector<double> ref = ReferenceProgress(source, a, b);
    for (int i = 0; i < 2; ++i) {
      const Quaterniond& p0 = keys.rotations[k * 2 + i];
      const Quaterniond& p1 = keys.rotations[(k + 1) * 2 + i];
      const double total = p0.angularDistance(p1);
      for (int f = a; f <= b; ++f) {
        const double progress = p0.angularDistance(target.rotation(f, i)) / total;
        worst = std::max(worst, std::abs(progress - ref[f - a]));
      }
    }
  }
  std::printf("profile mode: max |progress - s_hat| = %.2e\n", worst);
  EXPECT_LT(worst, 1e-3);
  for (int k = 0; k < 3; ++k)
    EXPECT_LT(target.rotation(keys.frames[k], 0).angularDistance(keys.rotations[k * 2]), 1e-12);
  EXPECT_TRUE(mapping_fixtures::NoHemisphereFlips(target));
}

TEST(Interpolate, WarpHitsKeysAndKeepsDetail) {
  const Motion source = Source(121);
  Motion mapped = Source(121);
  // Add detail (a wobble) the keys do not have.
  for (int f = 0; f < 121; ++f)
    mapped.rotations[f * 2] =
        mapped.rotations[f * 2] * Quaterniond(Eigen::AngleAxisd(0.05 * std::sin(f * 0.7), Vector3d::UnitX()));
  Motion target = mapped;
  ChainKeys keys;
  keys.joints = {0};
  keys.source_joints = {0, 1};
  keys.frames = {30, 90};
  const Quaterniond c(Eigen::AngleAxisd(0.3, Vector3d::UnitY()));
  keys.rotations = {mapped.rotation(30, 0) * c, mapped.rotation(90, 0) * c};
  InterpolateScratch scratch;
  ASSERT_TRUE(InterpolateChain(keys, source, InterpolationMode::kWarp, &target, &scratch).ok());
  // Same correction at both keys: between them it is applied exactly, detail intact.
  double worst = 0.0;
  for (int f = 30; f <= 90; ++f)
    worst = std::max(worst, target.rotation(f, 0).angularDistance(mapped.rotation(f, 0) * c));
  EXPECT_LT(worst, 1e-9);
  // The clip's ends keep the mapped pose; the correction fades in and out without a jump.
  EXPECT_LT(target.rotation(0, 0).angularDistance(mapped.rotation(0, 0)), 1e-12);
  EXPECT_LT(target.rotation(120, 0).angularDistance(mapped.rotation(120, 0)), 1e-12);
  double step = 0.0, mapped_step = 0.0;
  for (int f = 1; f < 121; ++f) {
    step = std::max(step, target.rotation(f, 0).angularDistance(target.rotation(f - 1, 0)));
    mapped_step = std::max(mapped_step, mapped.rotation(f, 0).angularDistance(mapped.rotation(f - 1, 0)));
  }
  EXPECT_LT(step, mapped_step + 0.3 / 10);  // the 0.3 rad correction is spread over 30 frames
  EXPECT_EQ(target.rotation(50, 1).coeffs(), mapped.rotation(50, 1).coeffs());  // other joints untouched
}

TEST(Interpolate, Refusals) {
  const Motion source = Source(50);
  Motion target = Source(50);
  InterpolateScratch scratch;
  ChainKeys keys;
  keys.joints = {0};
  keys.source_joints = {0};
  keys.frames = {10, 5};
  keys.rotations = {Quaterniond::Identity(), Quaterniond::Identity()};
  EXPECT_FALSE(InterpolateChain(keys, source, InterpolationMode::kProfile, &target, &scratch).ok());
  keys.frames = {10, 60};
  EXPECT_FALSE(InterpolateChain(keys, source, InterpolationMode::kProfile, &target, &scratch).ok());
  keys.frames = {10, 20};
  keys.rotations.pop_back();
  EXPECT_FALSE(InterpolateChain(keys, source, InterpolationMode::kProfile, &target, &scratch).ok());
  keys.rotations.push_back(Quaterniond::Identity());
  keys.joints = {7};
  EXPECT_FALSE(InterpolateChain(keys, source, InterpolationMode::kProfile, &target, &scratch).ok());
  keys.joints = {0};
  keys.source_joints = {9};
  EXPECT_FALSE(InterpolateChain(keys, source, InterpolationMode::kProfile, &target, &scratch).ok());
  Motion shorter = Source(40);
  keys.source_joints = {0};
  EXPECT_FALSE(InterpolateChain(keys, source, InterpolationMode::kProfile, &shorter, &scratch).ok());
  std::vector<double> s(5);
  EXPECT_FALSE(ComputeProgress(source, {0}, 3, 3, s.data()).ok());
  EXPECT_FALSE(ComputeProgress(source, {0}, -1, 3, s.data()).ok());
}

}  // namespace
}  // namespace mimic
