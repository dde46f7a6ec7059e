#include "mimic/abstraction/zero_crossings.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace mimic {
namespace {

// Span of the stop around the minimum at `m` (between the neighbouring kept maxima lo and hi,
// exclusive): the first frame that has stopped decelerating and the last before the speed
// rises for good, both within the still band.
void StopSpan(const double* speed, const double* ta, int n, int lo, int hi, int m, double band_top,
              const ZeroCrossingSettings& z, int* first, int* last) {
  const double off_in = lo >= 0 ? z.offset_fraction * speed[lo] : 0.0;
  const double off_out = hi < n ? z.offset_fraction * speed[hi] : 0.0;
  // Each crossing lies between two samples; taking the nearer one (linear interpolation) keeps
  // the estimate unbiased at low frame rates, where always taking the later sample would lag
  // by half a frame on average.
  auto nearer = [](double before, double after, double level) {
    const double span = after - before;
    return span != 0.0 && (level - before) / span < 0.5;
  };
  *first = m;
  for (int f = lo + 1; f <= m; ++f) {
    const bool offset = speed[f] <= off_in;
    if (offset || (speed[f] <= band_top && (ta[f] >= 0.0 || speed[f] <= z.rest_speed))) {
      *first = f;
      if (f - 1 > lo) {
        if (offset ? nearer(speed[f - 1], speed[f], off_in)
                   : (ta[f] >= 0.0 && ta[f - 1] < 0.0 && nearer(ta[f - 1], ta[f], 0.0))) {
          *first = f - 1;
        }
      }
      break;
    }
  }
  *last = m;
  for (int f = hi - 1; f >= m; --f) {
    const bool onset = speed[f] <= off_out;
    if (onset || (speed[f] <= band_top && (ta[f] <= 0.0 || speed[f] <= z.rest_speed))) {
      *last = f;
      if (f + 1 < hi) {
        if (onset ? nearer(speed[f + 1], speed[f], off_out)
                  : (ta[f] <= 0.0 && ta[f + 1] > 0.0 && nearer(ta[f + 1], ta[f], 0.0))) {
          *last = f + 1;
        }
      }
      break;
    }
  }
}

}  // namespace

Status ValidateZeroCrossingSettings(const ZeroCrossingSettings& s, const char* what) {
  const std::string w = what;
  if (!(std::isfinite(s.min_prominence) && s.min_prominence > 0.0)) {
    return Status::Invalid(w + ": min_prominence must be > 0, got " + std::to_string(s.min_prominence));
  }
  if (!(std::isfinite(s.still_band) && s.still_band >= 0.0)) {
    return Status::Invalid(w + ": still_band must be >= 0, got " + std::to_string(s.still_band));
  }
  if (!(std::isfinite(s.rest_speed) && s.rest_speed >= 0.0)) {
    return Status::Invalid(w + ": rest_speed must be >= 0, got " + std::to_string(s.rest_speed));
  }
  if (!(std::isfinite(s.offset_fraction) && s.offset_fraction >= 0.0 && s.offset_fraction < 1.0)) {
    return Status::Invalid(w + ": offset_fraction must be in [0, 1), got " + std::to_string(s.offset_fraction));
  }
  return Status::Ok();
}

Status FindSpeedExtrema(const double* speed, const double* ta, int n, const ZeroCrossingSettings& settings,
                        std::vector<SpeedExtremum>* out) {
  out->clear();
  if (speed == nullptr || ta == nullptr || n < 2) {
    return Status::Invalid("zero-crossings: need speed and acceleration of at least 2 frames, got " +
                           std::to_string(n));
  }
  if (Status s = ValidateZeroCrossingSettings(settings, "zero-crossings"); !s.ok()) return s;
  for (int f = 0; f < n; ++f) {
    if (!std::isfinite(speed[f]) || !std::isfinite(ta[f]) || speed[f] < 0.0) {
      return Status::Invalid("zero-crossings: speed or acceleration at frame " + std::to_string(f) +
                             " is not a finite (non-negative) number");
    }
  }
  const double delta = settings.min_prominence;

  // Hysteresis peak/valley detection. Until the speed has moved by delta either way, the clip's
  // opening trend is unknown, so both candidates are tracked.
  enum { kUnknown, kSeekMax, kSeekMin } state = kUnknown;
  double mn = speed[0], mx = speed[0];
  int mn_at = 0, mx_at = 0;
  auto push = [&](int frame, ExtremumKind kind) {
    SpeedExtremum e;
    e.frame = frame;
    e.kind = kind;
    e.speed = speed[frame];
    e.first_frame = e.last_frame = frame;
    out->push_back(e);
  };
  for (int f = 1; f < n; ++f) {
    const double s = speed[f];
    if (s > mx) {
      mx = s;
      mx_at = f;
    }
    if (s < mn) {
      mn = s;
      mn_at = f;
    }
    if (state == kUnknown) {
      if (s > mn + delta) {
        push(mn_at, ExtremumKind::kMinimum);
        state = kSeekMax;
        mx = s;
        mx_at = f;
      } else if (s < mx - delta) {
        push(mx_at, ExtremumKind::kMaximum);
        state = kSeekMin;
        mn = s;
        mn_at = f;
      }
    } else if (state == kSeekMax) {
      if (s < mx - delta) {
        push(mx_at, ExtremumKind::kMaximum);
        state = kSeekMin;
        mn = s;
        mn_at = f;
      }
    } else if (s > mn + delta) {
      push(mn_at, ExtremumKind::kMinimum);
      state = kSeekMax;
      mx = s;
      mx_at = f;
    }
  }
  // The pending candidate is real: it already differs by delta from the last kept extremum.
  if (state == kSeekMin)
    push(mn_at, ExtremumKind::kMinimum);
  else if (state == kSeekMax)
    push(mx_at, ExtremumKind::kMaximum);
  else
    push(mn_at, ExtremumKind::kMinimum);  // never moved by delta: one long rest

  for (size_t i = 0; i < out->size(); ++i) {
    SpeedExtremum& e = (*out)[i];
    if (e.kind != ExtremumKind::kMinimum) continue;
    const int lo = i > 0 ? (*out)[i - 1].frame : -1;
    const int hi = i + 1 < out->size() ? (*out)[i + 1].frame : n;
    StopSpan(speed, ta, n, lo, hi, e.frame, e.speed + settings.still_band, settings, &e.first_frame, &e.last_frame);
  }
  return Status::Ok();
}

void RawZeroCrossings(const double* signal, int n, std::vector<int>* frames, std::vector<int>* direction) {
  frames->clear();
  direction->clear();
  for (int i = 1; i < n; ++i) {
    if (signal[i - 1] < 0.0 && signal[i] >= 0.0) {
      frames->push_back(i);
      direction->push_back(1);
    } else if (signal[i - 1] > 0.0 && signal[i] <= 0.0) {
      frames->push_back(i);
      direction->push_back(-1);
    }
  }
}

}  // namespace mimic
