// Hands and knees on the floor, and holds kept by the whole body (retarget stage 4b, after the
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
//     goal, a planted foot, a hand or knee contact), the root translates: per frame the
//     smallest shift that puts every active hold within its limb's reach (max_extension of the
//     straight limb, or as straight as the mapped pose holds it; a knee at its thigh's length
//     from the hip, within knee_tolerance_m), the minimum-norm point of those sets (Gauss-Newton
//     over their active bounds), smoothed over ease_s either side and refined on the shifted
//     motion. Frames where no shift
//     keeps every hold of that moment are counted (report.unreachable_frames);
//  4. MeasureBodyContacts: per limb, on the result: the largest miss of the contact's goal,
//     the height error against the source's (scaled) and the horizontal travel within a contact.
//
// Spaces: "ms" = the target's model space (Z up, metres). Frames are 0-based clip indices.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "mimic/bone_map.h"
#include "mimic/foot_contacts.h"
#include "mimic/goal_plan.h"
#include "mimic/ik.h"
#include "mimic/motion.h"
#include "mimic/skeleton.h"
#include "mimic/status.h"

namespace mimic {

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

Status ValidateBodyHoldSettings(const BodyHoldSettings& settings);

struct BodyContactReport {
  bool measured = false;  // both rigs map the hands and shins (floor contacts looked for)
  std::vector<ContactInterval> contacts[kBodyPointCount];  // the source's
  int goals = 0;                                           // contact goals added (one per contact frame)
  int foot_goals_dropped = 0;                      // none since a kneeling leg keeps its planted foot (to remove)
  double error_m[kBodyPointCount] = {0, 0, 0, 0};  // largest miss of a contact goal, result FK
  double height_error_m[kBodyPointCount] = {0, 0, 0, 0};   // |target height - scale * source height|, contact frames
  double travel_m[kBodyPointCount] = {0, 0, 0, 0};         // largest horizontal travel within a contact, result
  double source_travel_m[kBodyPointCount] = {0, 0, 0, 0};  // the same on the source
  double root_shift_m = 0.0;                               // largest root shift of HoldWithBody
  int shifted_frames = 0;                                  // frames it moved the root at (more than 0.1 mm)
  int unreachable_frames = 0;                              // frames where no root shift keeps every hold of that moment
};

// What the stage keeps between its steps.
struct BodyContactInput {
  int point_joint[kBodyPointCount] = {-1, -1, -1, -1};  // target: hand and shin joints
  int source_joint[kBodyPointCount] = {-1, -1, -1, -1};
  std::vector<Eigen::Vector3d> source_tracks[kBodyPointCount];  // source points, model space
  double source_floor_m = 0.0, target_floor_m = 0.0, scale = 1.0;
};

// The source's hand and knee points and their contacts with its floor (report->measured when
// both rigs map the hands and shins). Inputs valid (checked by the caller).
Status PrepareBodyContacts(const Skeleton& source, const BoneMap& source_map, const Motion& source_motion,
                           const Skeleton& target, const BoneMap& target_map, double source_floor_m,
                           double target_floor_m, double scale, const BodyHoldSettings& settings, BodyContactInput* in,
                           BodyContactReport* report);

// Contact goals on `motion` appended to `plan` (a caller's limb goal overlapping one wins).
Status MakeBodyContactGoals(const Skeleton& target, const BoneMap& target_map, const ChainDecomposition& chains,
                            const BodyContactInput& in, const Motion& motion, int caller_goals, FramePose* pose,
                            std::vector<PlannedGoal>* plan, BodyContactReport* report);

// The whole-body step (3. above) over every absolute hold of `plan` on arms and legs.
Status HoldWithBody(const Skeleton& target, const BoneMap& target_map, const std::vector<PlannedGoal>& plan,
                    const BodyHoldSettings& settings, Motion* motion, FramePose* pose, BodyContactReport* report);

// The per-limb measures of the contacts on `result`.
Status MeasureBodyContacts(const Skeleton& target, const BodyContactInput& in, const std::vector<PlannedGoal>& plan,
                           const Motion& result, BodyContactReport* report);

}  // namespace mimic
