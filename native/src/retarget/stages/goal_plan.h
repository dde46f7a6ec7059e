// Goal planning: the first step of Retarget (retarget.h) after the transfer. Each effector
// goal becomes one PlannedGoal record: the goal, the limb it belongs to, how it is solved
// (two-bone limb, root translation or DLS over the effector's own chain), its limb pass and
// whether it is a planted-foot goal (foot_plant.h). The later stages (root_goals.h,
// foot_plant.h, limb_solve.h, clearance.h, retarget_report.h) read and extend this plan.
//
// Also the one home of what several stages share about goals: where a goal's location is on
// a pose (GoalLocation), the wrist / ankle target of a limb goal (LimbTarget), a limb's reach
// (LimbReach) and its fallback pole (LimbPole: knees forward, elbows down and back).
//
// Spaces: "ms" = the target armature's model space (Z up, metres); "ls" = a joint's frame.
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

#include "mimic/abstraction/tags.h"
#include "mimic/retarget/retarget.h"
#include "mimic/rig/bone_map.h"
#include "mimic/rig/ik.h"
#include "mimic/rig/skeleton.h"

namespace mimic {

// Model-space location of a goal at `frame`, given that frame's target pose (heads/frames).
Eigen::Vector3d GoalLocation(const EffectorGoal& goal, const Eigen::Vector3d* positions_ms,
                             const Eigen::Quaterniond* rotations_ms);

// The limb a goal's effector belongs to: the nearest hand / foot role at or above it.
struct Limb {
  ChainKind chain = ChainKind::kRoot;
  int upper = -1, lower = -1, end = -1, clavicle = -1;  // target joints; upper < 0 = no limb
  bool arm = false;
};
// No limb (upper = -1) when no mapped hand or foot is at or above `effector`, or its upper and
// lower bones are not mapped.
Limb LimbOf(const Skeleton& skeleton, const BoneMap& map, int effector);

// How a goal is met: on a limb (two-bone), by moving the root (hips on a seat), or by DLS over
// the effector's own chain (a head or chest goal); kNone: left as mapped (warned).
enum class GoalSolver { kNone, kLimb, kRoot, kChain };

struct PlannedGoal {
  EffectorGoal goal;
  Limb limb;  // kChain goals: limb.chain is the effector's chain, the joints stay -1
  GoalSolver solver = GoalSolver::kNone;
  std::vector<DlsJoint> chain_dls;  // kChain: up to four ancestors within the effector's chain
  int pass = 0;                     // limb pass (0, or 1 for relative goals on another driven chain)
  bool planted = false;             // a planted-foot goal (foot_plant.h): reported in FootReport only
  int side = -1;                    // planted goals: the foot, 0 left, 1 right
  GoalReport report;
};

// The caller's goals, in order, as records: limb, solver and chain DLS joints (joints with
// `chain_limit_rad` each). Warnings for goals that cannot be solved or whose orientation is
// not kept. Inputs are valid (Retarget validated them).
struct GoalPlanModel {
  const Skeleton& target;
  const BoneMap& target_map;
  const ChainDecomposition& chains;
  double chain_limit_rad;
};
void PlanGoals(const GoalPlanModel& model, const std::vector<EffectorGoal>& goals, std::vector<PlannedGoal>* plan,
               std::vector<std::string>* warnings);

// Frame -> indices into the plan of the goals active there (every frame of a hold).
using GoalFrames = std::map<int, std::vector<int>>;
// Limb and chain goals into `limb_frames` (absolute goals before relative ones at a frame:
// a relative goal may hang on a limb another goal moves), root goals into `root_frames`.
// Either may be null.
void IndexGoalFrames(const std::vector<PlannedGoal>& plan, GoalFrames* limb_frames, GoalFrames* root_frames);

// Sets each goal's pass: 1 for a relative goal whose joint hangs on another chain that goals
// drive (a hand on the other, constrained, hand), else 0.
void AssignPasses(const Skeleton& target, const ChainDecomposition& chains, std::vector<PlannedGoal>* plan);

// The joints whose model-space values the goals `active` read (effector, relative joint, and
// their ancestors), for FramePose::UpdateJoints. The result lives in `scratch`.
struct GoalReads {
  std::vector<int> listed, joints;
};
const std::vector<int>& JointsRead(const Skeleton& target, const std::vector<PlannedGoal>& plan,
                                   const std::vector<int>& active, GoalReads* scratch);

// The limb end's IK target for a limb goal on `pose`: the goal's point carried to the limb end
// (an effector below the hand, e.g. a finger, keeps its point in the hand's frame) and, for a
// grasp, the limb end's orientation.
IkTarget LimbTarget(const PlannedGoal& goal, const FramePose& pose);

// Straight length of the limb at rest (metres): upper -> lower -> end heads.
double LimbReach(const Limb& limb, const std::vector<Eigen::Vector3d>& rest_heads_ms);

// The pole a straight limb bends towards: knees forward, elbows down and a little back.
// `forward_ms`: the character's forward (gaze_solve.h GazeRig::forward_ms).
Eigen::Vector3d LimbPole(bool arm, const Eigen::Vector3d& forward_ms);

}  // namespace mimic
