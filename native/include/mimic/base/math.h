// The core's numeric constants and small shared functions: one definition each.
#pragma once

#include <algorithm>

namespace mimic {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;

// The cubic smoothstep 3x^2 - 2x^3 of x clamped to [0, 1]: eases from 0 to 1 with zero slope
// at both ends.
inline double Smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

}  // namespace mimic
