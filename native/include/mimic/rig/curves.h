// Curves: a Motion as animation keys (one curve per component), ready for bulk writing into a
// DCC's keyframe arrays (Blender: keyframe_points.foreach_set("co", ...)).
//
// Quaternions are made sign-continuous along time (linear interpolation between q and -q
// would pass through zero). Keys are linear. A curve keeps only the keys that linear
// interpolation needs to stay within a tolerance of every frame's value (first and last kept;
// a curve that never moves keeps one key); tolerance 0 keeps a key on every frame of a moving
// curve. Values are float32, the precision Blender keys store.
#pragma once

#include <vector>

#include "mimic/base/status.h"
#include "mimic/rig/motion.h"

namespace mimic {

struct CurveKeySettings {
  // Largest difference between the keyed curve and any frame's value. Rotations in quaternion
  // component units (1e-5 ~ 0.002 degrees per joint), translations in metres (before scale).
  double rotation_tolerance = 1e-5;
  double translation_tolerance_m = 1e-5;
  double translation_scale = 1.0;  // multiplies translations (metres -> armature units)
  double frame_start = 0.0;        // the key time of frame 0
  // Optional per-joint change of rest frame C (kinematics.h RestFrameChange): keys are of
  // C q C^-1 and C t, as if the motion had been re-expressed by ReorientRest (no copy made).
  std::vector<Eigen::Quaterniond> frame_change;
  // Per joint (empty, or one list per joint): frames its curves key exactly, whatever the
  // tolerance (a constrained chain at its constraint frames and holds, where the result must be
  // met as solved). Each list ascending, inside the clip.
  std::vector<std::vector<int>> exact_frames;
};

struct CurveKeys {
  // (time, value) pairs, one vector per curve: rotation curves [j * 4 + c], c = w, x, y, z.
  std::vector<std::vector<float>> rotation_co;
  // Only joints whose translation is non-zero somewhere (usually just the root), in order.
  std::vector<int> translated_joints;
  std::vector<std::vector<float>> translation_co;  // [k * 3 + c] for translated_joints[k]
  size_t total_keys() const;
};

// Refuses negative or non-finite tolerances, a non-finite scale or start, a frame change that
// is not one rotation per joint, and exact frames that are not one increasing list per joint
// inside the clip; the message names the setting.
Status ValidateCurveKeySettings(const Motion& motion, const CurveKeySettings& settings);

// Validates the settings (above), then fills `out`.
Status MakeCurveKeys(const Motion& motion, const CurveKeySettings& settings, CurveKeys* out);

// Indices of the samples to key so that linear interpolation between consecutive kept samples
// is within `tolerance` of every sample (greedy, one pass: each key reaches as far as the
// feasible slope interval allows). Always keeps the first sample and, for n > 1 with any
// change above tolerance, the last; a curve within tolerance of its first value keeps one.
void ReduceLinearKeys(const double* values, int n, double tolerance, std::vector<int>* kept);

// As ReduceLinearKeys, also keeping every frame of `exact` (ascending, in [0, n)): the curve is
// reduced piecewise between them.
void ReduceLinearKeysKeeping(const double* values, int n, double tolerance, const std::vector<int>& exact,
                             std::vector<int>* kept);

}  // namespace mimic
