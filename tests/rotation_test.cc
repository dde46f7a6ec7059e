#include "mimic/base/rotation.h"

#include <gtest/gtest.h>

#include "mimic/base/math.h"

#include <cmath>
#include <random>

namespace mimic {
namespace {

constexpr double kAngleTol = 1e-9;

double RotationDistance(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) { return a.angularDistance(b); }

TEST(EulerOrder, ParsesAllBvhOrders) {
  for (const char* name : {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"}) {
    EulerOrder o;
    ASSERT_TRUE(EulerOrder::Parse(name, &o)) << name;
    EXPECT_EQ(o.Name(), name);
    EXPECT_TRUE(o.IsTaitBryan());
  }
  EulerOrder o;
  EXPECT_FALSE(EulerOrder::Parse("XYW", &o));
  EXPECT_FALSE(EulerOrder::Parse("", &o));
  ASSERT_TRUE(EulerOrder::Parse("xx", &o));
  EXPECT_FALSE(o.IsTaitBryan());
}

TEST(EulerToQuat, MatchesHandComposedMatrices) {
  // ZXY with (30, 45, 60) degrees: R = Rz(30) Rx(45) Ry(60), composed by hand from matrices.
  const double a = 30 * kPi / 180, b = 45 * kPi / 180, c = 60 * kPi / 180;
  Eigen::Matrix3d rz, rx, ry;
  rz << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  rx << 1, 0, 0, 0, std::cos(b), -std::sin(b), 0, std::sin(b), std::cos(b);
  ry << std::cos(c), 0, std::sin(c), 0, 1, 0, -std::sin(c), 0, std::cos(c);
  EulerOrder zxy;
  ASSERT_TRUE(EulerOrder::Parse("ZXY", &zxy));
  const Eigen::Matrix3d got = EulerToQuat({a, b, c}, zxy).toRotationMatrix();
  EXPECT_LT((got - rz * rx * ry).norm(), 1e-12);
}

TEST(QuatToEuler, RoundTripsEveryOrderIncludingGimbalLock) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-kPi, kPi);
  for (const char* name : {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"}) {
    EulerOrder o;
    ASSERT_TRUE(EulerOrder::Parse(name, &o));
    for (int i = 0; i < 500; ++i) {
      Eigen::Vector3d e(u(rng), u(rng) / 2, u(rng));
      if (i % 50 == 0) e[1] = (i % 100 == 0 ? 1 : -1) * kPi / 2;  // gimbal lock
      const Eigen::Quaterniond q = EulerToQuat(e, o);
      const Eigen::Vector3d back = QuatToEuler(q, o);
      EXPECT_LT(RotationDistance(EulerToQuat(back, o), q), 1e-7) << name << " " << e.transpose();
      EXPECT_LE(std::abs(back[1]), kPi / 2 + kAngleTol);
    }
  }
}

TEST(QuatToEulerNear, StaysContinuousAcrossWraps) {
  EulerOrder o;
  ASSERT_TRUE(EulerOrder::Parse("ZXY", &o));
  Eigen::Vector3d prev(0, 0.1, 0.2);
  // Spin 3 full turns about Z: angles must grow smoothly past 180 degrees.
  for (int i = 1; i <= 1080; ++i) {
    const double z = i * kPi / 180;
    const Eigen::Vector3d e = QuatToEulerNear(EulerToQuat({z, 0.1, 0.2}, o), o, prev);
    EXPECT_NEAR(e[0], z, 1e-7);
    EXPECT_LT((e - prev).cwiseAbs().maxCoeff(), 0.05);
    prev = e;
  }
}

TEST(AxisChange, YUpToZUpMatchesBlenderImporter) {
  const Eigen::Vector3d up_yup(0, 1, 0), fwd_yup(0, 0, 1);
  EXPECT_LT((YUpToZUp() * up_yup - Eigen::Vector3d(0, 0, 1)).norm(), 1e-15);
  EXPECT_LT((YUpToZUp() * fwd_yup - Eigen::Vector3d(0, -1, 0)).norm(), 1e-15);
  // A rotation expressed in both frames acts the same on converted vectors.
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  const Eigen::Vector3d v(0.3, -0.2, 0.9);
  EXPECT_LT((YUpToZUp(q) * (YUpToZUp() * v) - YUpToZUp() * (q * v)).norm(), 1e-12);
  EXPECT_LT(RotationDistance(ZUpToYUp(YUpToZUp(q)), q), 1e-12);
}

}  // namespace
}  // namespace mimic
