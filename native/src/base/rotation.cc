#include "mimic/base/rotation.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "mimic/base/math.h"

namespace mimic {
namespace {

// Below this cos(middle angle) the first and last axes are treated as aligned (gimbal lock).
constexpr double kGimbalCos = 1e-12;

Eigen::Vector3d Axis(int a) { return Eigen::Vector3d::Unit(a); }

double WrapNear(double angle, double reference) {
  return angle + 2.0 * kPi * std::round((reference - angle) / (2.0 * kPi));
}

}  // namespace

bool EulerOrder::Parse(const std::string& letters, EulerOrder* out) {
  if (letters.empty() || letters.size() > 3) return false;
  EulerOrder o;
  o.count = static_cast<int>(letters.size());
  for (int i = 0; i < o.count; ++i) {
    const char c = static_cast<char>(std::toupper(static_cast<unsigned char>(letters[i])));
    if (c < 'X' || c > 'Z') return false;
    o.axes[i] = c - 'X';
  }
  *out = o;
  return true;
}

std::string EulerOrder::Name() const {
  std::string s;
  for (int i = 0; i < count; ++i) s.push_back(static_cast<char>('X' + axes[i]));
  return s;
}

bool EulerOrder::IsTaitBryan() const {
  return count == 3 && axes[0] != axes[1] && axes[1] != axes[2] && axes[0] != axes[2];
}

Eigen::Quaterniond EulerToQuat(const Eigen::Vector3d& angles_rad, const EulerOrder& order) {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  for (int i = 0; i < order.count; ++i) {
    q = q * Eigen::Quaterniond(Eigen::AngleAxisd(angles_rad[i], Axis(order.axes[i])));
  }
  return q;
}

Eigen::Vector3d QuatToEuler(const Eigen::Quaterniond& q, const EulerOrder& order) {
  const int i = order.axes[0], j = order.axes[1], k = order.axes[2];
  // Cyclic orders (XYZ, YZX, ZXY) and their mirrors differ only in signs.
  const double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
  const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
  // cos(b) from two entries rather than sqrt(1 - sin^2): keeps full precision near +/-90 deg.
  const double cos_b = std::hypot(r(i, i), r(i, j));
  const double b = std::atan2(s * r(i, k), cos_b);
  double a, c;
  if (cos_b > kGimbalCos) {
    a = std::atan2(-s * r(j, k), r(k, k));
    c = std::atan2(-s * r(i, j), r(i, i));
  } else {
    // Only a +/- c is determined; put it all in a.
    a = std::atan2(s * r(k, j), r(j, j));
    c = 0.0;
  }
  return {a, b, c};
}

Eigen::Vector3d QuatToEulerNear(const Eigen::Quaterniond& q, const EulerOrder& order,
                                const Eigen::Vector3d& previous_rad) {
  const Eigen::Vector3d e = QuatToEuler(q, order);
  // The other solution of the same rotation: (a + pi, pi - b, c + pi).
  const Eigen::Vector3d alt(e[0] + kPi, kPi - e[1], e[2] + kPi);
  Eigen::Vector3d best[2] = {e, alt};
  for (auto& cand : best) {
    for (int n = 0; n < 3; ++n) cand[n] = WrapNear(cand[n], previous_rad[n]);
  }
  return (best[0] - previous_rad).squaredNorm() <= (best[1] - previous_rad).squaredNorm() ? best[0] : best[1];
}

Eigen::Matrix3d YUpToZUp() {
  Eigen::Matrix3d c;
  c << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  return c;
}

Eigen::Quaterniond YUpToZUp(const Eigen::Quaterniond& q_yup) {
  // C is the +90 degree rotation about X.
  const Eigen::Quaterniond c(Eigen::AngleAxisd(kPi / 2.0, Eigen::Vector3d::UnitX()));
  return c * q_yup * c.conjugate();
}

Eigen::Quaterniond ZUpToYUp(const Eigen::Quaterniond& q_zup) {
  const Eigen::Quaterniond c(Eigen::AngleAxisd(kPi / 2.0, Eigen::Vector3d::UnitX()));
  return c.conjugate() * q_zup * c;
}

}  // namespace mimic
