#include "mimic/base/bounded_steps.h"

#include <algorithm>
#include <limits>
#include <utility>

namespace mimic {

bool LowestWithinSteps(const std::vector<double>& want, const std::vector<char>& pinned, const std::vector<double>& lo,
                       const std::vector<double>& hi, std::vector<double>* x) {
  const int n = static_cast<int>(want.size());
  constexpr double kInf = std::numeric_limits<double>::infinity(), kSlack = 1e-12;
  for (int i = 1; i < n; ++i) {
    if (lo[i] > hi[i]) return false;
  }
  // The highest curve the bounds allow, then the lowest at or above the want where it may be.
  std::vector<double> top(n), low(n);
  for (int i = 0; i < n; ++i) top[i] = pinned[i] ? 0.0 : kInf;
  for (int pass = 0, changed = 1; changed && pass <= n; ++pass) {
    changed = 0;
    for (int i = 1; i < n; ++i) {
      if (top[i - 1] + hi[i] < top[i] - kSlack) top[i] = top[i - 1] + hi[i], changed = 1;
    }
    for (int i = n - 1; i > 0; --i) {
      if (top[i] - lo[i] < top[i - 1] - kSlack) top[i - 1] = top[i] - lo[i], changed = 1;
    }
  }
  for (int i = 0; i < n; ++i) {
    if (top[i] < -kSlack) return false;
    low[i] = std::max(0.0, std::min(want[i], top[i]));
  }
  for (int pass = 0, changed = 1; changed && pass <= n; ++pass) {
    changed = 0;
    for (int i = 1; i < n; ++i) {
      if (low[i - 1] + lo[i] > low[i] + kSlack) low[i] = low[i - 1] + lo[i], changed = 1;
    }
    for (int i = n - 1; i > 0; --i) {
      if (low[i] - hi[i] > low[i - 1] + kSlack) low[i - 1] = low[i] - hi[i], changed = 1;
    }
  }
  for (int i = 0; i < n; ++i) {
    if (low[i] > top[i] + 1e-9) return false;
  }
  *x = std::move(low);
  return true;
}

}  // namespace mimic
