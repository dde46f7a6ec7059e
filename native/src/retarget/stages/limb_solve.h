// Limb solving and interpolation of goals (the retarget stages spine assist and limbs; paper §5, Fig. 3):
//  * SpineAssist (before gaze): at constraint frames where an arm cannot reach its goal even
//    straight, the spine chain bends (DLS, limited, biased to the mapped pose) to bring the
//    shoulder in reach; the spine chain is then interpolated between those frames (s_hat);
//  * SolveLimbs (after gaze): at every constraint frame (every frame of a hold interval) each
//    goal's limb is solved (analytic two-bone, swivel from the mapped pose; clavicle DLS when
//    still out of reach; chain goals, e.g. the head: DLS over their own chain), then each
//    chain is interpolated between its keys by s_hat, earlier stages' keys kept (MergeKeys).
//    Relative goals on joints another chain's goals move (a hand on the other, itself
//    constrained, hand) are solved in a second pass, on that chain's final motion.
// Chains without goals keep the mapped angles.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "mimic/base/status.h"
#include "mimic/retarget/interpolate.h"
#include "mimic/rig/bone_map.h"
#include "mimic/rig/ik.h"
#include "mimic/rig/motion.h"
#include "mimic/rig/skeleton.h"
#include "stages/goal_plan.h"

namespace mimic {

// The rig and clip the chain stages work on (read-only, owned by the caller).
struct LimbRig {
  const Skeleton* target = nullptr;
  const BoneMap* target_map = nullptr;
  const ChainDecomposition* chains = nullptr;
  const std::vector<int>* source_of_target = nullptr;            // TransferSetup's: s_hat's source joints
  const Motion* source = nullptr;                                // the source clip (s_hat)
  Eigen::Vector3d forward_ms = Eigen::Vector3d(0.0, -1.0, 0.0);  // the target's forward (LimbPole)
};

struct LimbSolveSettings {
  InterpolationMode mode = InterpolationMode::kWarp;
  double spine_limit_rad = 0.35;     // per spine joint, from the mapped pose
  double clavicle_limit_rad = 0.35;  // from the mapped pose
  double reach_tolerance_m = 1e-4;   // the two-bone solve stops at a tenth of this
};

// Frames each chain was keyed at by an earlier stage: later stages keep them as keys.
using ChainAnchors = std::array<std::vector<int>, kChainCount>;

// Scratch, caller-owned and reused.
struct LimbScratch {
  FramePose* pose = nullptr;  // sized for the target
  DlsScratch* dls = nullptr;
  InterpolateScratch* interpolate = nullptr;
  GoalReads reads;
};

// A chain's keys with no frames yet: its joints and the source joints paired with them.
ChainKeys KeysOf(const LimbRig& rig, ChainKind chain);

// What the chain stages (spine assist, limbs) change: the plan's reports, the motion, the
// chains' anchors; scratch; warnings (may be null for SpineAssist, which gives none).
struct LimbData {
  std::vector<PlannedGoal>* plan;
  Motion* motion;
  ChainAnchors* anchors;
  LimbScratch* scratch;
  std::vector<std::string>* warnings;
};

// Spine assist over the arm goals of `limb_frames` (IndexGoalFrames); sets report.spine_used
// of the goals it helped and anchors[kSpine].
Status SpineAssist(const LimbRig& rig, const LimbSolveSettings& settings, const GoalFrames& limb_frames, LimbData data);

// Both limb passes (PlannedGoal::pass, AssignPasses); sets report.remaining_m and the anchors
// of every chain keyed. Two goals driving one limb at a frame: the later wins (warned).
Status SolveLimbs(const LimbRig& rig, const LimbSolveSettings& settings, const GoalFrames& limb_frames, LimbData data);

}  // namespace mimic
