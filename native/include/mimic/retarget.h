// Retarget: the one call the add-on makes per clip (paper §5-6, SPEC §4).
//
// Stages, each on the previous one's output:
//  1. transfer (transfer.h): rest-pose-aware rotation mapping, root scaled by leg length;
//  0. floor contacts (foot_contacts.h, beyond the paper, §1 leaves it open): the source's heel
//     and toe points are tracked against the floor; each contact becomes planted-foot goals on
//     the target, one per frame (the heel while the heel is down, else the toe), held where
//     the mapped point first touches (never below the target's floor; only the source's own
//     height change is followed), easing back onto the mapped foot over the stance's end;
//     where a planted leg would need more than `max_extension` of its reach (and more than the
//     mapped pose uses), the root is lowered by a smooth offset (no knee snapping straight);
//     these goals are then solved with the limbs (stage 4) and measured in RetargetResult::feet;
//  1b. root goals (effector = the root, e.g. hips on a seat): the root translates so the point
//     lands on the location; offsets blend between keys by the source root's travel and ease
//     out over one second beyond the first and last key;
//  2. spine pass: at constraint frames where an arm cannot reach its goal even straight, the
//     spine chain bends (DLS, limited, biased to the mapped pose) to bring the shoulder in
//     reach; the spine chain is then interpolated between those frames (s_hat);
//  3. gaze: at gaze frames the neck takes a share of the turn (neck_share), the head the rest
//     so its line of sight passes through the point, and mapped eyes aim at it (vergence);
//     the neck-head chain is interpolated by s_hat;
//  4. limbs: at every constraint frame (every frame of a hold interval) each goal's limb is
//     solved (analytic two-bone, swivel from the mapped pose; clavicle DLS when still out of
//     reach; other effectors, e.g. the head: DLS over up to four joints of their own chain),
//     then each chain is interpolated between its keys by s_hat (earlier stages' keys kept).
//     Relative goals on joints another chain's goals move (a hand on the other, itself
//     constrained, hand) are solved in a second pass, on that chain's final motion;
//  4b. clearance (beyond the paper, §8 leaves it open): FK of the result; a run of frames where a
//     hand's point is inside an obstacle box (a tagged figure; not the one the hand is
//     constrained to during that goal's hold) gets a waypoint at its deepest frame, pushed out
//     along the nearest face's normal plus a margin; the arm is solved there and re-interpolated
//     between its existing keys and the waypoints (constraint keys are kept exactly); repeated
//     a few times;
//  5. report: every goal is re-measured through forward kinematics of the result (and of the
//     naive copy for error_before), carried objects are placed per frame.
// Chains without goals keep the mapped angles (paper Fig. 3).
//
// Spaces: "ms" = the target armature's model space = Blender world (Z up, metres) when the
// armature sits at the origin. Frames are 0-based indices into the source clip.
#pragma once

#include <Eigen/Geometry>
#include <limits>
#include <string>
#include <vector>

#include "mimic/bone_map.h"
#include "mimic/foot_contacts.h"
#include "mimic/gaze.h"
#include "mimic/ik.h"
#include "mimic/interpolate.h"
#include "mimic/kinematics.h"
#include "mimic/motion.h"
#include "mimic/skeleton.h"
#include "mimic/status.h"
#include "mimic/transfer.h"

namespace mimic {

enum class GoalLocationKind : int {
  kAbsolute = 0,  // FIXED / MOBILE tags: a model-space point
  kRelative = 1,  // SELF tags: a point on a target joint, evaluated on the target's own pose
};

// An end-effector constraint for the target (filled by the caller from detected constraints).
struct EffectorGoal {
  int effector = -1;  // target joint carrying the sensor (e.g. the hand)
  Eigen::Vector3d effector_offset_ls = Eigen::Vector3d::Zero();  // sensor point, effector frame, metres
  int frame = -1;      // the constraint frame
  int hold_start = -1;  // hold interval [hold_start, hold_end], inclusive; both -1 = [frame, frame]
  int hold_end = -1;
  GoalLocationKind kind = GoalLocationKind::kAbsolute;
  Eigen::Vector3d location_ms = Eigen::Vector3d::Zero();   // kAbsolute, metres
  int relative_joint = -1;                                 // kRelative: target joint k
  Eigen::Vector3d relative_offset_ls = Eigen::Vector3d::Zero();  // kRelative: k's frame, metres
  bool keep_orientation = false;  // also hold the effector's model-space frame (a grasp)
  Eigen::Quaterniond orientation_ms = Eigen::Quaterniond::Identity();
  // Index into RetargetRequest::obstacles of the figure this goal touches (its tag's figure),
  // which is then no obstacle for this limb during the hold; -1 = none.
  int obstacle = -1;

  int first() const { return hold_start < 0 ? frame : hold_start; }
  int last() const { return hold_end < 0 ? frame : hold_end; }
};

// A visual-attention constraint: at `frame` the target looks at `point_ms` (metres).
struct GazeGoal {
  int frame = -1;
  Eigen::Vector3d point_ms = Eigen::Vector3d::Zero();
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

// An oriented box the hands keep out of (a tagged figure's bounding box), static over
// [first_frame, last_frame] (last_frame -1 = to the clip's end).
struct Obstacle {
  Eigen::Vector3d center_ms = Eigen::Vector3d::Zero();         // metres
  Eigen::Quaterniond rotation_ms = Eigen::Quaterniond::Identity();  // box axes in model space
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Zero();    // > 0 on every axis
  int first_frame = 0;
  int last_frame = -1;
};

struct FootPlantSettings {
  bool enabled = false;  // the add-on's default is on (pipeline.Settings.plant_feet)
  // Source floor height (model space z, metres); NaN = the source's lowest sole point over the
  // clip. The target's floor is this same plane when given, else the naive copy's lowest sole
  // point (the same definition on the target).
  double floor_height_m = std::numeric_limits<double>::quiet_NaN();
  FloorContactOptions contact;
  // A planted leg uses at most this fraction of its straight length; beyond, the root is
  // lowered by a smooth offset rather than snapping the knee straight.
  double max_extension = 0.97;
  double root_ease_s = 0.2;    // the lowering is spread over about this much either side, seconds
  double max_root_drop_m = 0.1;
  double min_segment_s = 0.05;  // heel / both / toe states shorter than this keep the state before
  double release_s = 0.1;       // over a stance's last this-many seconds (at least) the foot eases onto the mapped one
  double release_speed_mps = 0.2;  // ... and longer when the gap to close is larger, at about this mean speed
  // Touchdown and lift-off: over at most touch_window_s before and after each stance, while
  // the mapped sole point (the one that lands / leaves last) is below skate.height_m, it moves
  // horizontally at most slide_speed_mps (a foot that low touches or grazes the floor; the
  // speed is the contact detector's still-foot tolerance). The stance then holds where the
  // slowed point lands; after lift-off the lag closes in the air like a release. 0 = off.
  double touch_window_s = 0.15;
  double slide_speed_mps = 0.3;
  FootSkateOptions skate;      // the measure reported (at skate.eval_fps and at the clip's rate)
};

struct ClearanceSettings {
  bool enabled = false;  // the add-on's default is on (pipeline.Settings.clearance)
  double margin_m = 0.015;  // waypoints sit this far outside the face
  int max_iterations = 6;
};

struct RetargetSettings {
  // Default warp: measured on CMU 14_37 adult -> 9-year-old (retarget_test ModeQuality), both
  // modes meet every constraint exactly; warp stays closer to the mapped motion (mean arm
  // deviation 8 deg vs 20 deg for profile) and keeps its frame-to-frame detail (RMS lost
  // detail 2.4x smaller), while both stay inside the source's acceleration envelope.
  InterpolationMode mode = InterpolationMode::kWarp;
  TransferOptions transfer;
  bool spine_assist = true;           // let the spine bend when an arm cannot reach
  double spine_limit_rad = 0.35;      // per spine joint, from the mapped pose
  double clavicle_limit_rad = 0.35;   // from the mapped pose
  double reach_tolerance_m = 1e-4;    // a goal within this is "reached"
  double neck_share = 0.25;           // fraction of the gaze turn taken by the neck
  bool keep_mapped = true;            // false: RetargetResult::mapped stays empty (saves a clip-sized copy)
  FootPlantSettings feet;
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

struct GoalReport {
  double error_before_m = 0.0;  // naive rotation copy + scaled root; max over the hold interval
  double error_after_m = 0.0;   // the result, through FK; max over the hold interval
  double remaining_m = 0.0;     // what the solver could not close (unreachable), max over interval
  bool reached = false;         // error_after_m <= reach_tolerance_m
  bool spine_used = false;
};

struct GazeReport {
  double error_before_deg = 0.0;  // naive copy's line of sight vs the point
  double error_after_deg = 0.0;
};

struct CarriedTrack {
  std::vector<Eigen::Vector3d> positions_ms;     // per frame, metres
  std::vector<Eigen::Quaterniond> rotations_ms;  // per frame
};

// Feet, measured on the source (its own scale and floor), the naive copy and the result (the
// target's floor). Filled whenever both rigs map feet, planting on or off.
struct FootReport {
  bool measured = false;
  bool planted = false;
  double source_floor_m = 0.0, target_floor_m = 0.0;
  std::vector<ContactInterval> contacts[4];  // source contacts: [2 * side + (0 heel | 1 toe)], side 0 left
  int plant_goals = 0;
  double plant_error_m = 0.0;  // largest miss of a planted sole point over its hold, result FK
  FootSkate skate_source, skate_naive, skate_result;                 // at skate.eval_fps
  FootSkate skate_source_clip, skate_naive_clip, skate_result_clip;  // at the clip's rate
  double knee_jump_source_rad = 0.0, knee_jump_naive_rad = 0.0, knee_jump_result_rad = 0.0;
  double root_drop_m = 0.0;  // largest root lowering applied
};

struct ClearanceReport {
  bool checked = false;
  int frames_inside_before = 0, frames_inside_after = 0;  // (hand, obstacle, frame) triples
  double depth_before_m = 0.0, depth_after_m = 0.0;       // deepest inside any box
  int waypoints = 0;
  int iterations = 0;
};

struct RetargetResult {
  Motion motion;  // the target's motion, same frames and fps as the source
  Motion mapped;  // stage 1 only (rest-aware transfer), for comparison and plots
  std::vector<GoalReport> goals;
  std::vector<GazeReport> gaze;
  std::vector<CarriedTrack> carried;
  std::vector<std::string> warnings;
  ChainDecomposition chains;  // of the target
  FootReport feet;
  ClearanceReport clearance;
};

// The target rig's line of sight, the same definition the abstraction uses (gaze.h): a ray in
// the head's frame from the eye midpoint along the head's rest forward. Eyes, when mapped,
// carry that forward direction in their own frames.
struct GazeRig {
  int neck = -1;
  int eyes[2] = {-1, -1};
  LineOfSight line_of_sight;                 // head, origin_ls (m), forward_ls (unit)
  Eigen::Vector3d eye_forward_ls[2] = {Eigen::Vector3d(0.0, -1.0, 0.0), Eigen::Vector3d(0.0, -1.0, 0.0)};
  Eigen::Vector3d forward_ms = Eigen::Vector3d(0.0, -1.0, 0.0);  // at rest, model space
};
// `given` with head >= 0 is used as is (validated); otherwise FindLineOfSight on the target,
// with the head role taken from the map when the names disagree.
Result<GazeRig> MakeGazeRig(const Skeleton& skeleton, const BoneMap& map, const LineOfSight& given = LineOfSight{});
// Angle (degrees) between the line of sight in `pose` and the direction to `point_ms`: the
// largest over the head's line and each mapped eye's.
double GazeErrorDeg(const GazeRig& rig, const FramePose& pose, const Eigen::Vector3d& point_ms);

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

// Model-space location of a goal at `frame`, given that frame's target pose (heads/frames).
Eigen::Vector3d GoalLocation(const EffectorGoal& goal, const Eigen::Vector3d* positions_ms,
                             const Eigen::Quaterniond* rotations_ms);

}  // namespace mimic
