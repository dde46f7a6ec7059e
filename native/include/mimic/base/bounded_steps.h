// The lowest curve at or above a wanted one whose frame-to-frame steps stay within bounds: a
// chain of difference constraints (the planted feet's swing lift, foot_plant.cc, bounds each
// step of the lift by what keeps the knee within the source's own speed).
#pragma once

#include <vector>

namespace mimic {

// x[i] = 0 where `pinned[i]`, else x[i] >= 0, and lo[i] <= x[i] - x[i - 1] <= hi[i] for i >= 1
// (lo[0], hi[0] unused; a bound may force a step: lo > 0 or hi < 0). Of those curves, the
// lowest at or above `want` wherever some curve reaches it (elsewhere the highest there is).
// Relaxed both ways until it settles (Bellman-Ford on a chain: at most n passes). False, `x`
// untouched, when the bounds cannot all hold (some lo[i] > hi[i], or a forced step leaves no
// room between the pinned frames and zero). All vectors the same length.
bool LowestWithinSteps(const std::vector<double>& want, const std::vector<char>& pinned, const std::vector<double>& lo,
                       const std::vector<double>& hi, std::vector<double>* x);

}  // namespace mimic
