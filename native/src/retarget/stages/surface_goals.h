// Surface goals the target cannot reach (the retarget stage after the limbs, which are then
// solved again; beyond the paper; docs/surfaces.md).
//
// A contact with a tagged figure's surface (constraints.h) keeps the source's point of the
// surface where the target reaches it. Where the limb fell short of it (after the spine and
// the clavicle helped), the goal moves to a point of the same surface, at the same distance
// from it (the palm's, the sole's), that the limb reaches on every frame of the hold: from the
// original point, alternating projections onto that offset surface and onto each frame's
// reachable ball (centred on the solved shoulder or hip, radius the limb's reach there) find
// the reachable point of the surface nearest it. The caller then solves the limbs again, and
// the report says how far the goal moved (GoalReport::surface_moved_m) and warns.
#pragma once

#include <string>
#include <vector>

#include "mimic/base/status.h"
#include "mimic/rig/motion.h"
#include "mimic/rig/skeleton.h"
#include "stages/goal_plan.h"

namespace mimic {

// Moves the unreached surface goals of `plan` (report.remaining_m > tolerance_m, absolute, on a
// limb, a surface box given) measured on `solved`; sets their surface_moved_m and warns per
// goal (moved, or no point of the surface within reach). *moved: whether any goal moved.
struct SurfaceData {
  std::vector<PlannedGoal>* plan;
  bool* moved;
  std::vector<std::string>* warnings;
};
Status SlideOnSurfaces(const Skeleton& target, const Motion& solved, double tolerance_m, SurfaceData data);

}  // namespace mimic
