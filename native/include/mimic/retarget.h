// Retarget: the one call the add-on makes per clip (paper §5-6, docs/spec.md §4).
//
// Retarget() is the list of its stages, in the order it runs them; each stage is a function
// over explicit inputs and outputs in its own file:
//  1. transfer (transfer.h): rest-pose-aware rotation mapping, root scaled by leg length,
//     hips above the source's floor (its sole points, foot_plant.h ComputeLegs); the chain
//     decomposition of the target (bone_map.h);
//  2. goal plan (goal_plan.h): one PlannedGoal per caller's goal: its limb and solver;
//  3. root goals (root_goals.h): effector = the root (hips on a seat): the root translates so
//     the point lands on the location;
//  4. feet (foot_plant.h, beyond the paper): the source's floor contacts become planted-foot
//     goals on the target, appended to the plan; the root lowered where a planted leg would
//     overstretch;
//  4b. body (body_holds.h, beyond the paper): hands and knees the source rests on the floor
//     become held goals (with the feet planted); where a limb alone cannot keep a hold (a
//     caller's hand or foot goal, a planted foot, a hand or knee on the floor) the root shifts;
//  5. spine assist (limb_solve.h): where an arm cannot reach even straight, the spine bends;
//  6. gaze (gaze_solve.h): neck, head and eyes look at the gaze points;
//  7. limbs (limb_solve.h): every goal's limb solved at its frames, each chain interpolated
//     between its keys by s_hat (earlier stages' keys kept), relative goals on another
//     constrained chain in a second pass;
//  8. clearance (clearance.h, beyond the paper): hands kept out of the obstacle boxes by
//     waypoints between the arm's keys;
//  9. report (retarget_report.h, foot_plant.h MeasureFeet): every goal re-measured through
//     forward kinematics of the result (and of the naive copy for error_before), gaze errors,
//     feet measures, carried objects placed per frame.
// Chains without goals keep the mapped angles (paper Fig. 3).
//
// Spaces: "ms" = the target armature's model space = Blender world (Z up, metres) when the
// armature sits at the origin. Frames are 0-based indices into the source clip.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "mimic/body_holds.h"
#include "mimic/bone_map.h"
#include "mimic/clearance.h"
#include "mimic/foot_plant.h"
#include "mimic/gaze.h"
#include "mimic/gaze_solve.h"
#include "mimic/goal_plan.h"
#include "mimic/ik.h"
#include "mimic/interpolate.h"
#include "mimic/kinematics.h"
#include "mimic/limb_solve.h"
#include "mimic/motion.h"
#include "mimic/retarget_report.h"
#include "mimic/root_goals.h"
#include "mimic/skeleton.h"
#include "mimic/status.h"
#include "mimic/transfer.h"

namespace mimic {

struct RetargetSettings {
  // Default warp: measured on CMU 14_37 adult -> 9-year-old (retarget_test ModeQuality), both
  // modes meet every constraint exactly; warp stays closer to the mapped motion (mean arm
  // deviation 8 deg vs 20 deg for profile) and keeps its frame-to-frame detail (RMS lost
  // detail 2.4x smaller), while both stay inside the source's acceleration envelope.
  InterpolationMode mode = InterpolationMode::kWarp;
  TransferOptions transfer;
  bool spine_assist = true;          // let the spine bend when an arm cannot reach
  double spine_limit_rad = 0.35;     // per spine joint, from the mapped pose
  double clavicle_limit_rad = 0.35;  // from the mapped pose
  double reach_tolerance_m = 1e-4;   // a goal within this is "reached"
  double neck_share = 0.25;          // fraction of the gaze turn taken by the neck
  bool keep_mapped = true;           // false: RetargetResult::mapped stays empty (saves a clip-sized copy)
  FootPlantSettings feet;
  BodyHoldSettings body;
  ClearanceSettings clearance;
};

struct RetargetRequest {
  const Skeleton* source = nullptr;
  const Motion* source_motion = nullptr;
  const Skeleton* target = nullptr;
  BoneMap source_map;
  BoneMap target_map;
  std::vector<EffectorGoal> goals;
  std::vector<GazeGoal> gaze;
  std::vector<CarriedObject> carried;
  std::vector<Obstacle> obstacles;  // for clearance
  // The target's line of sight; head < 0 derives it (MakeGazeRig).
  LineOfSight line_of_sight{-1, {}, Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, -1.0, 0.0)};
};

struct RetargetResult {
  Motion motion;                  // the target's motion, same frames and fps as the source
  Motion mapped;                  // stage 1 only (rest-aware transfer), for comparison and plots
  std::vector<GoalReport> goals;  // the caller's goals, in order
  std::vector<GazeReport> gaze;
  std::vector<CarriedTrack> carried;
  std::vector<std::string> warnings;
  ChainDecomposition chains;  // of the target
  FootReport feet;
  BodyContactReport body;  // hands and knees on the floor, the whole-body shift
  ClearanceReport clearance;
};

// Scratch reused across calls (batching without allocation per clip once warm).
struct RetargetContext {
  TransferSetup setup;
  TransferScratch transfer;
  FramePose pose;
  DlsScratch dls;
  InterpolateScratch interpolate;
};

// Validates every input first (names the culprit: "goal 3: frame 900 is outside the clip").
Status Retarget(const RetargetRequest& request, const RetargetSettings& settings, RetargetResult* result,
                RetargetContext* context = nullptr);

}  // namespace mimic
