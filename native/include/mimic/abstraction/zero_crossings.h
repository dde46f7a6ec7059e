// Zero-crossings of the acceleration along the motion (paper §3.1, docs/spec.md §3.2): the frames where
// d|v|/dt changes sign, i.e. the speed extrema (starting from rest, coming to a stop,
// reversing, fastest point of a reach).
//
// Raw sign changes of a measured signal come by the dozen while a hand rests (1-3 mm of marker
// jitter is ~0.01-0.03 m/s of speed wobble after smoothing). Noise is rejected with hysteresis:
// a minimum and the next maximum are kept only when the speed rises by at least
// `min_prominence` between them (and likewise falls between a maximum and the next minimum),
// so each stop yields ONE minimum however long it lasts. A kept minimum carries the span of
// the stop: from its first raw zero-crossing (arrival) to its last (departure).
#pragma once

#include <vector>

#include "mimic/base/status.h"

namespace mimic {

enum class ExtremumKind : int { kMinimum = 0, kMaximum = 1 };

struct SpeedExtremum {
  int frame = 0;  // lowest (minimum) or highest (maximum) smoothed speed of the extremum
  ExtremumKind kind = ExtremumKind::kMinimum;
  double speed = 0.0;  // at `frame`, trajectory units per second (m/s, or rad/s for gaze)
  // Minimum: first and last frames of the stop, i.e. the first and last raw zero-crossings of
  // the tangential acceleration whose speed lies within `still_band` of `speed` (or below
  // `rest_speed`), widened to the offset/onset frames of `offset_fraction`;
  // first_frame <= frame <= last_frame. Maximum: both equal `frame`.
  int first_frame = 0;
  int last_frame = 0;
};

struct ZeroCrossingSettings {
  // Speed change (units/s) a rise or fall must reach to separate two extrema. Default 0.05 m/s:
  // above the wobble of a resting, noisy sensor, well below any deliberate reach (0.3-2 m/s).
  double min_prominence = 0.05;
  // How far above a stop's lowest speed (units/s) still counts as the same stop, for its span.
  double still_band = 0.03;
  // Below this speed (units/s) a sensor is at rest whatever its acceleration says: noise-free
  // data decelerates asymptotically and may show no sign change at all on arrival.
  double rest_speed = 0.01;
  // Movement offset/onset as a fraction of the neighbouring peak speed (the motor-control
  // convention): a stop starts no later than the speed has fallen to this fraction of the
  // preceding maximum, and ends no earlier than it rises past this fraction of the next one.
  // Smoothing delays the first zero-crossing of a soft (minimum-jerk) landing; this bounds
  // that lag. 0 disables it. In [0, 1).
  double offset_fraction = 0.03;
};

// Validates settings: finite, min_prominence > 0, still_band >= 0, rest_speed >= 0,
// offset_fraction in [0, 1). `what` prefixes the message ("gaze zero-crossings: ...").
Status ValidateZeroCrossingSettings(const ZeroCrossingSettings& settings, const char* what);

// `speed` and `tangential_acceleration` of `num_frames` frames (FilterTrajectory's outputs).
// Writes the kept extrema in frame order, alternating minimum/maximum; a clip that starts or
// ends at rest starts or ends with a minimum. `out` is cleared first (capacity reused).
// Refuses num_frames < 2, null arrays, non-finite values and bad settings.
Status FindSpeedExtrema(const double* speed, const double* tangential_acceleration, int num_frames,
                        const ZeroCrossingSettings& settings, std::vector<SpeedExtremum>* out);

// Raw sign changes of `signal` (no noise rejection), for plots and tests: frame i is written
// when signal[i-1] < 0 <= signal[i] (+1 in `direction`) or signal[i-1] > 0 >= signal[i] (-1).
void RawZeroCrossings(const double* signal, int num_frames, std::vector<int>* frames, std::vector<int>* direction);

}  // namespace mimic
