// Root goals (the retarget stage after goal planning): goals whose effector is the root (hips
// on a seat) are met by translating the root so the effector point lands on the location.
// The offsets are blended between the key frames by the source root's travelled distance
// (the translational analogue of s_hat, interpolate.h) and eased out over one second beyond
// the first and last key (a held offset would leave a standing character floating or sunk).
#pragma once

#include <string>
#include <vector>

#include "mimic/rig/ik.h"
#include "mimic/rig/motion.h"
#include "mimic/rig/skeleton.h"
#include "stages/goal_plan.h"

namespace mimic {

// `root_frames`: IndexGoalFrames' root goals of `plan`. Adds the offsets to the root's local
// translations of `motion` (the target's, same frames as `source_motion`); `pose` is scratch
// sized for the target. Several root goals at one frame: the last wins (warned). Inputs are
// valid (Retarget validated them).
struct RootGoalsModel {
  const Skeleton& target;
  const Motion& source_motion;
  const std::vector<PlannedGoal>& plan;
  const GoalFrames& root_frames;  // IndexGoalFrames
};
void ApplyRootGoals(const RootGoalsModel& model, Motion* motion, FramePose* pose, std::vector<std::string>* warnings);

}  // namespace mimic
