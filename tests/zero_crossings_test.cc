// Zero-crossings of the acceleration along the motion: classification of speed minima and
// maxima, one event per rest however noisy, stop spans, input validation.
#include "mimic/abstraction/zero_crossings.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
#include <random>

#include "mimic/base/signal.h"
#include "support/synthetic_motion.h"

namespace mimic {
namespace {

constexpr double kSigmaS = 0.055;  // the constraint stage's default smoothing

struct Analysed {
  FilteredTrajectory f;
  std::vector<SpeedExtremum> ex;
};

Analysed Analyse(const std::vector<Eigen::Vector3d>& pts, double fps, const ZeroCrossingSettings& z = {}) {
  Analysed a;
  GaussianKernels k;
  EXPECT_TRUE(MakeGaussianKernels(kSigmaS, fps, &k).ok());
  SignalScratch scratch;
  EXPECT_TRUE(FilterTrajectory(pts.data(), static_cast<int>(pts.size()), k, &scratch, &a.f).ok());
  EXPECT_TRUE(
      FindSpeedExtrema(a.f.speed.data(), a.f.tangential_acceleration.data(), static_cast<int>(pts.size()), z, &a.ex)
          .ok());
  return a;
}

std::vector<Eigen::Vector3d> Resting(int n, double noise_m, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, noise_m);
  std::vector<Eigen::Vector3d> p(n);
  for (auto& x : p) x = Eigen::Vector3d(0.3, -0.2, 1.0) + Eigen::Vector3d(g(rng), g(rng), g(rng));
  return p;
}

TEST(ZeroCrossings, RestingNoisyHandIsOneStop) {
  for (double noise : {0.001, 0.002, 0.003}) {
    for (uint32_t seed = 1; seed <= 3; ++seed) {
      const std::vector<Eigen::Vector3d> p = Resting(1200, noise, seed);  // 10 s at 120 Hz
      const Analysed a = Analyse(p, 120.0);
      std::vector<int> raw, dir;
      RawZeroCrossings(a.f.tangential_acceleration.data(), 1200, &raw, &dir);
      int minima = 0, maxima = 0;
      for (const auto& e : a.ex) (e.kind == ExtremumKind::kMinimum ? minima : maxima)++;
      std::printf("rest 10 s, %.0f mm noise, seed %u: %zu raw zero-crossings -> %d minima, %d maxima\n", noise * 1000,
                  seed, raw.size(), minima, maxima);
      EXPECT_GT(raw.size(), 20u);  // the noise really is there
      EXPECT_EQ(minima, 1);
      EXPECT_EQ(maxima, 0);
      ASSERT_EQ(a.ex.size(), 1u);
      EXPECT_LE(a.ex[0].first_frame, 60);  // one rest spanning (nearly) the whole clip
      EXPECT_GE(a.ex[0].last_frame, 1199 - 60);
    }
  }
}

TEST(ZeroCrossings, ReachClassifiesStartPeakStop) {
  const double fps = 120.0;
  const double t0 = 0.5, dur = 0.8;
  std::vector<Eigen::Vector3d> p(static_cast<int>(2.0 * fps));
  for (size_t f = 0; f < p.size(); ++f) {
    p[f] = Eigen::Vector3d(0.0, -0.4 * testing::MinimumJerk((f / fps - t0) / dur), 1.0);
  }
  const Analysed a = Analyse(p, fps);
  ASSERT_EQ(a.ex.size(), 3u);
  EXPECT_EQ(a.ex[0].kind, ExtremumKind::kMinimum);
  EXPECT_EQ(a.ex[1].kind, ExtremumKind::kMaximum);
  EXPECT_EQ(a.ex[2].kind, ExtremumKind::kMinimum);
  const int onset = static_cast<int>(t0 * fps), peak = static_cast<int>((t0 + dur / 2) * fps),
            arrival = static_cast<int>((t0 + dur) * fps);
  std::printf("reach: start stop ends %d (truth %d), peak %d (truth %d), arrival %d (truth %d)\n", a.ex[0].last_frame,
              onset, a.ex[1].frame, peak, a.ex[2].first_frame, arrival);
  EXPECT_NEAR(a.ex[1].frame, peak, 1);
  EXPECT_NEAR(a.ex[0].last_frame, onset, 4);
  EXPECT_NEAR(a.ex[2].first_frame, arrival, 4);
  EXPECT_NEAR(a.ex[1].speed, 1.875 * 0.4 / dur, 0.05);  // min-jerk peak, lowered a little by smoothing
  EXPECT_LT(a.ex[2].speed, 0.01);
}

TEST(ZeroCrossings, ReversalWithoutRestIsAMinimum) {
  // Back-and-forth sine: speed minima at the turning points, maxima in between.
  const double fps = 120.0;
  std::vector<Eigen::Vector3d> p(480);
  for (int f = 0; f < 480; ++f) p[f] = Eigen::Vector3d(0.2 * std::sin(2 * 3.14159265358979 * 0.5 * f / fps), 0, 1);
  const Analysed a = Analyse(p, fps);
  // Turning points at t = 0.5 s, 1.5 s, 2.5 s, 3.5 s (frames 60, 180, 300, 420).
  std::vector<int> minima;
  for (const auto& e : a.ex) {
    if (e.kind == ExtremumKind::kMinimum) minima.push_back(e.frame);
  }
  ASSERT_EQ(minima.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(minima[i], 60 + 120 * i, 1);
  for (size_t i = 1; i < a.ex.size(); ++i) EXPECT_NE(a.ex[i].kind, a.ex[i - 1].kind);  // alternate
}

TEST(ZeroCrossings, ProminenceSetting) {
  // A 0.03 m/s wobble on a slow drift is not an event at the default prominence, but is at 0.01.
  const double fps = 120.0;
  std::vector<Eigen::Vector3d> p(600);
  for (int f = 0; f < 600; ++f) {
    const double t = f / fps;
    p[f] = Eigen::Vector3d(0.1 * t + 0.03 / (2 * 3.14159265 * 2) * std::sin(2 * 3.14159265 * 2 * t), 0, 1);
  }
  const Analysed coarse = Analyse(p, fps);
  ZeroCrossingSettings fine;
  fine.min_prominence = 0.01;
  const Analysed detailed = Analyse(p, fps, fine);
  EXPECT_LE(coarse.ex.size(), 1u);
  EXPECT_GE(detailed.ex.size(), 8u);
}

TEST(ZeroCrossings, RefusesBadInput) {
  std::vector<double> s(10, 0.1), a(10, 0.0);
  std::vector<SpeedExtremum> out;
  ZeroCrossingSettings z;
  EXPECT_NE(FindSpeedExtrema(s.data(), a.data(), 1, z, &out).message.find("at least 2 frames"), std::string::npos);
  EXPECT_FALSE(FindSpeedExtrema(nullptr, a.data(), 10, z, &out).ok());
  s[4] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(FindSpeedExtrema(s.data(), a.data(), 10, z, &out).message.find("frame 4"), std::string::npos);
  s[4] = 0.1;
  z.min_prominence = 0.0;
  EXPECT_NE(FindSpeedExtrema(s.data(), a.data(), 10, z, &out).message.find("min_prominence"), std::string::npos);
  z = {};
  z.still_band = -1;
  EXPECT_NE(FindSpeedExtrema(s.data(), a.data(), 10, z, &out).message.find("still_band"), std::string::npos);
  z = {};
  z.rest_speed = -1;
  EXPECT_NE(FindSpeedExtrema(s.data(), a.data(), 10, z, &out).message.find("rest_speed"), std::string::npos);
  z = {};
  z.offset_fraction = 1.0;
  EXPECT_NE(FindSpeedExtrema(s.data(), a.data(), 10, z, &out).message.find("offset_fraction"), std::string::npos);
}

}  // namespace
}  // namespace mimic
