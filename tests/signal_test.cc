// Gaussian smoothing and derivative-of-Gaussian filters: exactness on polynomials, correct
// clip ends, width in seconds, frequency response, no reallocation, input validation.
#include "mimic/base/signal.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numeric>

#include "mimic/base/math.h"
#include "support/synthetic_motion.h"

namespace mimic {
namespace {

constexpr double kExactTol = 1e-9;  // metres (or m/s): exact-by-construction results
constexpr double kRelTol = 0.01;    // 1 % for sampled-vs-analytic comparisons

GaussianKernels Kernels(double sigma_s, double fps) {
  GaussianKernels k;
  EXPECT_TRUE(MakeGaussianKernels(sigma_s, fps, &k).ok());
  return k;
}

TEST(Signal, KernelMoments) {
  const GaussianKernels k = Kernels(0.05, 120.0);
  EXPECT_EQ(k.radius, static_cast<int>(std::ceil(kKernelRadiusSigmas * 6.0)));
  double s0 = 0, s1 = 0, s2 = 0, m1 = 0, m2 = 0;
  for (int i = -k.radius; i <= k.radius; ++i) {
    s0 += k.g0[i + k.radius];
    s1 += k.g1[i + k.radius] * i;
    s2 += k.g2[i + k.radius];
    m1 += k.g1[i + k.radius];
    m2 += k.g2[i + k.radius] * i * i / 2.0;
  }
  EXPECT_NEAR(s0, 1.0, kExactTol);
  EXPECT_NEAR(s1, 1.0, kExactTol);  // exact on a linear ramp
  EXPECT_NEAR(m1, 0.0, kExactTol);
  EXPECT_NEAR(s2, 0.0, kExactTol);  // no response to a constant
  EXPECT_NEAR(m2, 1.0, kExactTol);  // exact on a parabola
}

TEST(Signal, LinearMotionExactEverywhereIncludingClipEnds) {
  // Point reflection continues a constant velocity, so even the first and last frames are exact.
  const double fps = 120.0;
  const Eigen::Vector3d p0(0.1, -0.2, 1.0), v(0.5, -0.25, 0.1);  // m, m/s
  std::vector<Eigen::Vector3d> pts(50);
  for (int f = 0; f < 50; ++f) pts[f] = p0 + v * (f / fps);
  const GaussianKernels k = Kernels(0.05, fps);
  SignalScratch scratch;
  FilteredTrajectory out;
  ASSERT_TRUE(FilterTrajectory(pts.data(), 50, k, &scratch, &out).ok());
  for (int f = 0; f < 50; ++f) {
    EXPECT_NEAR((out.position[f] - pts[f]).norm(), 0.0, kExactTol) << f;
    EXPECT_NEAR((out.velocity[f] - v).norm(), 0.0, kExactTol) << f;
    EXPECT_NEAR(out.acceleration[f].norm(), 0.0, kExactTol) << f;
    EXPECT_NEAR(out.speed[f], v.norm(), kExactTol);
  }
}

TEST(Signal, ClipShorterThanKernelStillExactOnLinear) {
  const double fps = 120.0;
  std::vector<Eigen::Vector3d> pts = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.01, 0, 0),
                                      Eigen::Vector3d(0.02, 0, 0)};
  const GaussianKernels k = Kernels(0.1, fps);  // radius 48 frames >> 3 frames
  SignalScratch scratch;
  FilteredTrajectory out;
  ASSERT_TRUE(FilterTrajectory(pts.data(), 3, k, &scratch, &out).ok());
  for (int f = 0; f < 3; ++f) EXPECT_NEAR(out.velocity[f].x(), 0.01 * fps, 1e-6);
}

TEST(Signal, ParabolaInteriorAccelerationExact) {
  const double fps = 60.0;
  const Eigen::Vector3d a(0.0, 2.0, -9.81);  // m/s^2
  std::vector<Eigen::Vector3d> pts(200);
  for (int f = 0; f < 200; ++f) {
    const double t = f / fps;
    pts[f] = 0.5 * a * t * t + Eigen::Vector3d(1, 0, 0) * t;
  }
  const GaussianKernels k = Kernels(0.05, fps);
  SignalScratch scratch;
  FilteredTrajectory out;
  ASSERT_TRUE(FilterTrajectory(pts.data(), 200, k, &scratch, &out).ok());
  for (int f = k.radius; f < 200 - k.radius; ++f) {
    EXPECT_NEAR((out.acceleration[f] - a).norm(), 0.0, 1e-6) << f;
    const double t = f / fps;
    EXPECT_NEAR((out.velocity[f] - (a * t + Eigen::Vector3d(1, 0, 0))).norm(), 0.0, 1e-6) << f;
  }
}

TEST(Signal, SineAttenuatedByGaussianResponse) {
  // A Gaussian of width sigma scales a sinusoid of angular frequency w by exp(-w^2 sigma^2 / 2).
  const double fps = 120.0, sigma = 0.05, hz = 2.0, w = 2 * kPi * hz, amp = 0.1;
  std::vector<Eigen::Vector3d> pts(600);
  for (int f = 0; f < 600; ++f) pts[f] = Eigen::Vector3d(amp * std::sin(w * f / fps), 0, 0);
  const GaussianKernels k = Kernels(sigma, fps);
  SignalScratch scratch;
  FilteredTrajectory out;
  ASSERT_TRUE(FilterTrajectory(pts.data(), 600, k, &scratch, &out).ok());
  const double gain = std::exp(-0.5 * w * w * sigma * sigma);
  double max_v = 0.0;
  for (int f = 100; f < 500; ++f) max_v = std::max(max_v, std::abs(out.velocity[f].x()));
  EXPECT_NEAR(max_v, amp * w * gain, kRelTol * amp * w);
}

TEST(Signal, WidthIsInSecondsSoRatesAgree) {
  // One minimum-jerk reach sampled at 30, 60 and 120 Hz: same peak speed and timing.
  double peak[3], t_peak[3];
  const double rates[3] = {30.0, 60.0, 120.0};
  for (int r = 0; r < 3; ++r) {
    const double fps = rates[r];
    const int n = static_cast<int>(2.0 * fps);
    std::vector<Eigen::Vector3d> pts(n);
    for (int f = 0; f < n; ++f) pts[f] = Eigen::Vector3d(0.4 * testing::MinimumJerk((f / fps - 0.5) / 0.8), 0, 0);
    const GaussianKernels k = Kernels(0.05, fps);
    SignalScratch scratch;
    FilteredTrajectory out;
    ASSERT_TRUE(FilterTrajectory(pts.data(), n, k, &scratch, &out).ok());
    const auto it = std::max_element(out.speed.begin(), out.speed.end());
    peak[r] = *it;
    t_peak[r] = (it - out.speed.begin()) / fps;
  }
  for (int r = 0; r < 2; ++r) {
    EXPECT_NEAR(peak[r], peak[2], 0.02 * peak[2]);
    EXPECT_NEAR(t_peak[r], t_peak[2], 1.0 / 30.0);
  }
  EXPECT_NEAR(peak[2], 1.875 * 0.4 / 0.8, 0.03);  // min-jerk peak speed 1.875 D/T, slightly smoothed
}

TEST(Signal, TangentialAccelerationIsSpeedDerivative) {
  const double fps = 120.0;
  std::vector<Eigen::Vector3d> pts(240);
  for (int f = 0; f < 240; ++f) {
    const double t = f / fps;
    pts[f] = Eigen::Vector3d(std::cos(3 * t), std::sin(3 * t), 0.2 * t * t);  // helix, speeding up
  }
  const GaussianKernels k = Kernels(0.03, fps);
  SignalScratch scratch;
  FilteredTrajectory out;
  ASSERT_TRUE(FilterTrajectory(pts.data(), 240, k, &scratch, &out).ok());
  for (int f = 40; f < 200; ++f) {
    const double dsdt = (out.speed[f + 1] - out.speed[f - 1]) * fps / 2.0;
    EXPECT_NEAR(out.tangential_acceleration[f], dsdt, 0.01) << f;
  }
}

TEST(Signal, ReusesStorage) {
  const GaussianKernels k = Kernels(0.05, 120.0);
  std::vector<Eigen::Vector3d> pts(500, Eigen::Vector3d::Zero());
  SignalScratch scratch;
  FilteredTrajectory out;
  ASSERT_TRUE(FilterTrajectory(pts.data(), 500, k, &scratch, &out).ok());
  const void* p0 = scratch.padded.data();
  const void* p1 = out.velocity.data();
  ASSERT_TRUE(FilterTrajectory(pts.data(), 400, k, &scratch, &out).ok());
  EXPECT_EQ(p0, scratch.padded.data());
  EXPECT_EQ(p1, out.velocity.data());
}

TEST(Signal, RefusesBadInput) {
  GaussianKernels k;
  Status s = MakeGaussianKernels(0.05, 0.0, &k);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message.find("fps"), std::string::npos) << s.message;
  s = MakeGaussianKernels(-1.0, 120.0, &k);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message.find("sigma"), std::string::npos) << s.message;
  s = MakeGaussianKernels(std::numeric_limits<double>::quiet_NaN(), 120.0, &k);
  EXPECT_FALSE(s.ok());

  k = Kernels(0.05, 120.0);
  SignalScratch scratch;
  FilteredTrajectory out;
  std::vector<Eigen::Vector3d> pts(10, Eigen::Vector3d::Zero());
  s = FilterTrajectory(pts.data(), 1, k, &scratch, &out);
  EXPECT_NE(s.message.find("at least 2 frames"), std::string::npos) << s.message;
  pts[7].y() = std::numeric_limits<double>::infinity();
  s = FilterTrajectory(pts.data(), 10, k, &scratch, &out);
  EXPECT_NE(s.message.find("frame 7"), std::string::npos) << s.message;
  GaussianKernels empty;
  s = FilterTrajectory(pts.data(), 5, empty, &scratch, &out);
  EXPECT_NE(s.message.find("kernels"), std::string::npos) << s.message;
}

}  // namespace
}  // namespace mimic
