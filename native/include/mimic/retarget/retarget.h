// Retarget: the one call the add-on makes per clip (paper §5-6, docs/spec.md §4), and the
// one public header of the retarget: its request (settings, goals, gaze goals, carried
// objects, obstacles) and its result (the motion and every report).
//
// Retarget() runs its stages in this order; each stage is a function in its own private file
// (native/src/retarget/stages/) taking a constant model (rigs, maps, chains, limb and gaze
// rigs) and a mutable data struct (motion, plan, scratch, warnings, reports):
//  * transfer (transfer.h): rest-pose-aware rotation mapping, root scaled by leg length,
//    hips above the source's floor (its sole points, foot_plant.h ComputeLegs); the chain
//    decomposition of the target (bone_map.h);
//  * goal plan (goal_plan.h): one PlannedGoal per caller's goal: its limb and solver;
//  * root goals (root_goals.h): effector = the root (hips on a seat): the root translates so
//    the point lands on the location;
//  * feet (foot_plant.h, beyond the paper): the source's floor contacts become planted-foot
//    goals on the target, appended to the plan; the root lowered where a planted leg would
//    overstretch;
//  * body (body_holds.h, beyond the paper): hands and knees the source rests on the floor
//    become held goals (with the feet planted); where a limb alone cannot keep a hold (a
//    caller's hand or foot goal, a planted foot, a hand or knee on the floor) the root shifts;
//  * spine assist (limb_solve.h): where an arm cannot reach even straight, the spine bends;
//  * gaze (gaze_solve.h): neck, head and eyes look at the gaze points;
//  * limbs (limb_solve.h): every goal's limb solved at its frames, each chain interpolated
//    between its keys by s_hat (earlier stages' keys kept), relative goals on another
//    constrained chain in a second pass; then surface goals (surface_goals.h): goals out of
//    reach slide on their figure's surface and the limbs are solved again;
//  * clearance (clearance.h, beyond the paper): hands kept out of the obstacle boxes by
//    waypoints between the arm's keys;
//  * report (retarget_report.h, foot_plant.h MeasureFeet, body_holds.h): every goal
//    re-measured through forward kinematics of the result (and of the naive copy for
//    error_before), gaze errors, feet and body measures, carried objects placed per frame.
// Chains without goals keep the mapped angles (paper Fig. 3).
//
// Spaces: "ms" = the target armature's model space = Blender world (Z up, metres) when the
// armature sits at the origin. Frames are 0-based indices into the source clip.
#pragma once

#include <Eigen/Geometry>
#include <limits>
#include <string>
#include <vector>

#include "mimic/abstraction/foot_contacts.h"
#include "mimic/abstraction/gaze.h"
#include "mimic/abstraction/tags.h"
#include "mimic/base/status.h"
#include "mimic/retarget/interpolate.h"
#include "mimic/retarget/transfer.h"
#include "mimic/rig/bone_map.h"
#include "mimic/rig/ik.h"
#include "mimic/rig/kinematics.h"
#include "mimic/rig/motion.h"
#include "mimic/rig/skeleton.h"

namespace mimic {

enum class GoalLocationKind : int {
  kAbsolute = 0,  // FIXED / MOBILE tags: a model-space point
  kRelative = 1,  // SELF tags: a point on a target joint, evaluated on the target's own pose
};

// An end-effector constraint for the target (filled by the caller from detected constraints).
struct EffectorGoal {
  int effector = -1;                                             // target joint carrying the sensor (e.g. the hand)
  Eigen::Vector3d effector_offset_ls = Eigen::Vector3d::Zero();  // sensor point, effector frame, metres
  int frame = -1;                                                // the constraint frame
  int hold_start = -1;  // hold interval [hold_start, hold_end], inclusive; both -1 = [frame, frame]
  int hold_end = -1;
  GoalLocationKind kind = GoalLocationKind::kAbsolute;
  Eigen::Vector3d location_ms = Eigen::Vector3d::Zero();         // kAbsolute, metres
  int relative_joint = -1;                                       // kRelative: target joint k
  Eigen::Vector3d relative_offset_ls = Eigen::Vector3d::Zero();  // kRelative: k's frame, metres
  bool keep_orientation = false;                                 // also hold the effector's model-space frame (a grasp)
  Eigen::Quaterniond orientation_ms = Eigen::Quaterniond::Identity();
  // Index into RetargetRequest::obstacles of the figure this goal touches (its tag's figure),
  // which is then no obstacle for this limb during the hold; -1 = none.
  int obstacle = -1;
  // A contact with a figure's surface (constraints.h): the figure's box, model space; empty =
  // none. kAbsolute goals only: where the limb cannot reach the location, it moves on this
  // surface (surface_goals.h).
  OrientedBox surface_ms;

  int first() const { return hold_start < 0 ? frame : hold_start; }
  int last() const { return hold_end < 0 ? frame : hold_end; }
};

// What the report says about one goal (filled by limb_solve.h and retarget_report.h).
struct GoalReport {
  double error_before_m = 0.0;  // naive rotation copy + scaled root; max over the hold interval
  double error_after_m = 0.0;   // the result, through FK; max over the hold interval
  double remaining_m = 0.0;     // what the solver could not close (unreachable), max over interval
  bool reached = false;         // error_after_m <= reach_tolerance_m
  bool spine_used = false;
  // Surface goals (surface_goals.h): how far the goal moved on its surface to be reachable
  // (0: kept at its point) and where it went (model space, metres).
  double surface_moved_m = 0.0;
  Eigen::Vector3d surface_location_ms = Eigen::Vector3d::Zero();
};

// A visual-attention constraint: at `frame` the target looks at `point_ms` (metres).
struct GazeGoal {
  int frame = -1;
  Eigen::Vector3d point_ms = Eigen::Vector3d::Zero();
};

struct GazeReport {
  double error_before_deg = 0.0;  // naive copy's line of sight vs the point
  double error_after_deg = 0.0;
};

// A MOBILE object carried by the target: it waits where the target grasps it, follows the
// effector with the grasp offset from grasp_frame to release_frame, then stays put.
struct CarriedObject {
  int effector = -1;  // target joint
  int grasp_frame = -1;
  int release_frame = -1;  // -1: carried to the end of the clip
  // The object's frame in the effector's frame (metres; unit quaternion).
  Eigen::Vector3d offset_position_ls = Eigen::Vector3d::Zero();
  Eigen::Quaterniond offset_rotation_ls = Eigen::Quaterniond::Identity();
};

struct CarriedTrack {
  std::vector<Eigen::Vector3d> positions_ms;     // per frame, metres
  std::vector<Eigen::Quaterniond> rotations_ms;  // per frame
};

// An oriented box the hands keep out of (a tagged figure's bounding box, model space: centre
// and half extents in metres, half extents > 0 on every axis), static over
// [first_frame, last_frame] (last_frame -1 = to the clip's end).
struct Obstacle {
  OrientedBox box_ms;
  int first_frame = 0;
  int last_frame = -1;
};

struct ClearanceSettings {
  bool enabled = false;     // the add-on's default is on (pipeline.Settings.clearance)
  double margin_m = 0.015;  // waypoints sit this far outside the face, >= 0
  int max_iterations = 6;   // >= 0
};

struct ClearanceReport {
  bool checked = false;
  int frames_inside_before = 0, frames_inside_after = 0;  // (hand, obstacle, frame) triples
  double depth_before_m = 0.0, depth_after_m = 0.0;       // deepest inside any box
  int waypoints = 0;
  int iterations = 0;
};

struct FootPlantSettings {
  bool enabled = false;  // the add-on's default is on (pipeline.Settings.plant_feet)
  // Source floor height (model space z, metres); NaN = the source's lowest sole point over the
  // clip. The target's floor is this same plane when given, else the naive copy's lowest sole
  // point (the same definition on the target).
  double floor_height_m = std::numeric_limits<double>::quiet_NaN();
  FloorContactOptions contact;
  // A planted leg uses at most this fraction of its straight length; beyond, the root is
  // lowered by a smooth offset rather than snapping the knee straight. In (0.5, 1].
  double max_extension = 0.97;
  double root_ease_s = 0.2;      // the lowering is spread over about this much either side, seconds, >= 0
  double max_root_drop_m = 0.1;  // >= 0
  double min_segment_s = 0.05;   // heel / both / toe states shorter than this keep the state before
  double release_s = 0.1;  // after a two-point hold the foot's turn eases onto the mapped foot's over this, seconds
  // Touchdown and lift-off: over a swing's first and last touch_window_s (at most half the
  // swing each) the foot's way over the floor is retimed to leave and land at 0.3 of the
  // mapped foot's speed (the same path, the same frames). 0 = off.
  double touch_window_s = 0.3;  // in [0, 1]; a walking swing lasts 0.3-0.5 s: its halves are retimed whole
  // A swing's correction (where the foot left its last stance, where it lands on the next)
  // blends over the whole swing, but over at most this long from either end (seconds, > 0).
  double swing_blend_s = 0.5;
  FootSkateOptions skate;  // the measure reported (at skate.eval_fps and at the clip's rate)
};

// Feet, measured on the source (its own scale and floor), the naive copy and the result (the
// target's floor). Filled whenever both rigs map feet, planting on or off.
struct FootReport {
  bool measured = false;
  bool planted = false;
  double source_floor_m = 0.0, target_floor_m = 0.0;
  std::vector<ContactInterval> contacts[4];  // source contacts: [2 * side + (0 heel | 1 toe)], side 0 left
  int plant_goals = 0;
  double plant_error_m = 0.0;                         // largest miss of a planted sole point over its hold, result FK
  FootSkate skate_source, skate_naive, skate_result;  // at skate.eval_fps
  FootSkate skate_source_clip, skate_naive_clip, skate_result_clip;  // at the clip's rate
  double knee_jump_source_rad = 0.0, knee_jump_naive_rad = 0.0, knee_jump_result_rad = 0.0;
  double root_drop_m = 0.0;  // largest root lowering applied
};

// Limbs of the body contacts, in report order.
constexpr int kBodyPointCount = 4;  // 0 left hand, 1 right hand, 2 left knee, 3 right knee
const char* BodyPointName(int k);   // "left_hand", "right_hand", "left_knee", "right_knee"

// The feet's contact rule with the floor only (no raised supports).
inline FloorContactOptions FloorOnlyContacts() {
  FloorContactOptions o;
  o.raised_supports = false;
  return o;
}

struct BodyHoldSettings {
  // With feet planting on (FootPlantSettings::enabled, whose floor they share): hands and
  // knees the source rests on the floor are kept there.
  bool floor_contacts = true;
  // The root shifts where a limb alone cannot keep a hold.
  bool whole_body = true;
  FloorContactOptions contact = FloorOnlyContacts();
  double max_extension = 0.97;  // a held limb uses at most this of its straight length, (0.5, 1]
  double ease_s = 0.25;         // the shift spreads over about this either side, seconds, >= 0
  double max_shift_m = 0.5;     // the largest root shift, metres, >= 0
  // A held knee may end this much nearer its hip than the thigh's length (the thigh then
  // puts it this much off its goal): both knees held and one root to place make the exact
  // distances ill-posed (metres, > 0).
  double knee_tolerance_m = 0.004;
};

struct BodyContactReport {
  bool measured = false;  // both rigs map the hands and shins (floor contacts looked for)
  std::vector<ContactInterval> contacts[kBodyPointCount];  // the source's
  int goals = 0;                                           // contact goals added (one per contact frame)
  double error_m[kBodyPointCount] = {0, 0, 0, 0};          // largest miss of a contact goal, result FK
  double height_error_m[kBodyPointCount] = {0, 0, 0, 0};   // |target height - scale * source height|, contact frames
  double travel_m[kBodyPointCount] = {0, 0, 0, 0};         // largest horizontal travel within a contact, result
  double source_travel_m[kBodyPointCount] = {0, 0, 0, 0};  // the same on the source
  double root_shift_m = 0.0;                               // largest root shift of HoldWithBody
  int shifted_frames = 0;                                  // frames it moved the root at (more than 0.1 mm)
  double trunk_turn_rad = 0.0;  // largest trunk turn of HoldWithBody (where no shift alone keeps every hold)
  int turned_frames = 0;        // frames it turned the trunk at (more than 0.1 mrad)
  int unreachable_frames = 0;   // frames where no root shift and trunk turn keep every hold of that moment
};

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
  Motion mapped;                  // the transfer stage only (rest-aware transfer), for comparison and plots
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
