// Hands and knees on the floor, and holds kept by the whole body (the retarget stage after the
// feet; beyond the paper).
//  1. PrepareBodyContacts: the source's hand and knee points (the hand and shin roles' heads)
//     and their floor contacts, found as the feet's are (foot_contacts.h DetectFloorContacts:
//     near the source's floor and still; a raised support is no floor here: hands on a rung
//     are a tag's constraint);
//  2. MakeBodyContactGoals: each contact becomes goals on the target, one per frame: the point
//     stays where the mapped point first touches (horizontally) at the source's height above
//     its floor times the transfer's scale (its own change followed). A hand's goal is solved by its
//     arm (two-bone), a knee's by the thigh (DLS over the leg chain above the knee), before its
//     leg's planted foot at a frame (retarget.cc orders them; the foot's two-bone solve keeps
//     the knee's swivel). A caller's goal on the limb wins over a contact there;
//  3. HoldWithBody: where a limb alone cannot keep a hold (a caller's absolute hand or foot
//     goal, a planted foot, a hand or knee contact), the body moves: per frame the smallest
//     change that puts every active hold within its limb's reach (max_extension of the
//     straight limb, or as straight as the mapped pose holds it; a knee at its thigh's length
//     from the hip, within knee_tolerance_m). First the root's shift alone (the minimum-norm
//     point of those sets, Gauss-Newton over their active bounds); where no shift serves, the
//     shift and a turn of the trunk about the hips together (the spine joints turn, each by its
//     share as the source's spine bends; the smallest change in the body's joints' mean squared
//     move, Gauss-Newton over the linearised bounds), and about those frames (ease_s either
//     side) the same joint change so the turn eases in and out. Smoothed over ease_s either
//     side and refined on the changed motion. Frames where no shift and turn keep every hold
//     of that moment are counted (report.unreachable_frames);
//  4. MeasureBodyContacts: per limb, on the result: the largest miss of the contact's goal,
//     the height error against the source's (scaled) and the horizontal travel within a contact.
//
// Spaces: "ms" = the target's model space (Z up, metres). Frames are 0-based clip indices.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "mimic/abstraction/foot_contacts.h"
#include "mimic/base/status.h"
#include "mimic/retarget/retarget.h"
#include "mimic/rig/bone_map.h"
#include "mimic/rig/ik.h"
#include "mimic/rig/motion.h"
#include "mimic/rig/skeleton.h"
#include "stages/goal_plan.h"

namespace mimic {

Status ValidateBodyHoldSettings(const BodyHoldSettings& settings);

// What the body stage reads: both rigs, the source, the target's chains, the floors (the
// feet's: FootReport) and the transfer's scale.
struct BodyModel {
  const Skeleton& source;
  const BoneMap& source_map;
  const Motion& source_motion;
  const Skeleton& target;
  const BoneMap& target_map;
  const ChainDecomposition& chains;
  double source_floor_m, target_floor_m, scale;
  const BodyHoldSettings& settings;
};

// What the stage keeps between its steps.
struct BodyContactInput {
  const Skeleton* target = nullptr;
  int point_joint[kBodyPointCount] = {-1, -1, -1, -1};  // target: hand and shin joints
  int source_joint[kBodyPointCount] = {-1, -1, -1, -1};
  std::vector<Eigen::Vector3d> source_tracks[kBodyPointCount];  // source points, model space
  double source_floor_m = 0.0, target_floor_m = 0.0, scale = 1.0;
};

// The source's hand and knee points and their contacts with its floor (report->measured when
// both rigs map the hands and shins). Inputs valid (checked by the caller).
Status PrepareBodyContacts(const BodyModel& model, BodyContactInput* in, BodyContactReport* report);

// What the contact goals and the whole-body shift change. `caller_goals`: how many goals at
// the front of the plan are the caller's.
struct BodyData {
  int caller_goals;
  FramePose* pose;
  std::vector<PlannedGoal>* plan;
  BodyContactReport* report;
};

// Contact goals on `motion` appended to `plan` (a caller's limb goal overlapping one wins).
Status MakeBodyContactGoals(const BodyModel& model, const BodyContactInput& in, const Motion& motion, BodyData data);

// The whole-body step (HoldWithBody above) over every absolute hold of `plan` on arms and legs.
Status HoldWithBody(const BodyModel& model, const std::vector<PlannedGoal>& plan, Motion* motion, BodyData data);

// The per-limb measures of the contacts on `result` (in.target's).
Status MeasureBodyContacts(const BodyContactInput& in, const std::vector<PlannedGoal>& plan, const Motion& result,
                           BodyContactReport* report);

}  // namespace mimic
