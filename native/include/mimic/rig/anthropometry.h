// Anthropometry: derive a differently sized (e.g. child) target skeleton from an adult one.
//
// Segments are scaled per body part: a uniform stature ratio times a relative factor that
// grows with youth (a child's head is relatively larger, its limbs relatively shorter). The
// relative factors are linear in t = clamp((18 - age) / 16, 0, 1) and, for a nine-year-old
// (t = 0.5625), give head x1.20, neck x0.94, trunk x1.02, arms x0.97, hands x0.98, legs x0.96,
// feet x0.99 relative to the stature ratio — in line with growth tables (head height ~1/6.3
// of stature at 9 years vs ~1/7.5 for adults; leg and arm length slightly under-proportional).
// The uniform ratio is then solved so the derived rig's stature is exactly the requested one.
// Bone directions, rest rotations, names and hierarchy are kept, so motion maps 1:1.
#pragma once

#include "mimic/base/status.h"
#include "mimic/rig/bone_map.h"
#include "mimic/rig/skeleton.h"

namespace mimic {

// Median stature (metres, average of girls and boys; CDC growth tables) for an age in years,
// interpolated; ages >= 18 give the adult 1.72 m, ages below 2 are clamped to 2.
double StatureForAge(double age_years);
// Inverse of StatureForAge over 2..18 years (clamped).
double AgeForStature(double stature_m);

// Rest-pose stature estimate (metres): vertical extent of joints and end sites, plus an
// allowance for the skull above the eyes when the highest point is the head or an eye
// (BVH heads end at the eyes or the head joint, ~7% of stature under the vertex).
double EstimateStature(const Skeleton& skeleton, const BoneMap& map);

struct BodyScaleOptions {
  double age_years = -1.0;  // < 0: derived from stature_m
  double stature_m = -1.0;  // < 0: StatureForAge(age_years). One of the two must be given.
};

struct BodyScaleResult {
  Skeleton skeleton;
  double stature_m = 0.0;      // EstimateStature of the result
  double age_years = 0.0;      // the age the proportions were taken for
  double uniform_ratio = 0.0;  // uniform factor applied on top of the relative ones (~ stature ratio)
};

// The map must be valid for `adult` (hips, head and limbs found); a rig without roles cannot be
// scaled per segment and is refused.
Result<BodyScaleResult> DeriveScaledSkeleton(const Skeleton& adult, const BoneMap& map,
                                             const BodyScaleOptions& options);

}  // namespace mimic
