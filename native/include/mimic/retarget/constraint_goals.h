// Constraints -> goals: what the target has to meet, from the reviewed constraints of the
// source (paper §5-6, docs/spec.md §4.3-4.5). The mapping step between abstraction and retarget.h:
//  * the goal's effector is the target joint of the sensor's role (source map -> target map);
//  * FIXED / MOBILE constraints keep their world location; SELF ones hang on the target joint
//    of the site bone's role, the offset carried over by the bone's size ratio
//    (MapOffsetToTarget, transfer.h);
//  * a grasp or a put-down also keeps the hand's orientation: the target hand takes the same
//    world rotation from its rest as the source hand at that frame, so the object sits in the
//    target's hand as the source held it;
//  * carried objects: the grasp offset moves from the source hand's frame to the target's by
//    the rest frames' change (rotation only: the target takes the object where it is).
// Constraints whose sensor or site bone has no target joint are skipped with a warning.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "mimic/abstraction/constraints.h"
#include "mimic/abstraction/tags.h"
#include "mimic/base/status.h"
#include "mimic/retarget/retarget.h"
#include "mimic/rig/bone_map.h"
#include "mimic/rig/motion.h"
#include "mimic/rig/skeleton.h"

namespace mimic {

// A constraint as reviewed (the abstraction's SpatialConstraint, possibly edited): source
// joints, frames and locations as there.
struct ReviewedConstraint {
  int id = 0;       // named in warnings
  std::string tag;  // the tag's name, named in warnings
  int frame = 0;
  int hold_start = -1, hold_end = -1;  // both -1 = [frame, frame]
  int sensor = -1;                     // source joint of the sensor
  TagType type = TagType::kFixed;
  int bone = -1;  // SELF: source joint of the site
  // SELF: the sensor point in the site bone's frame; else the world location (metres).
  Eigen::Vector3d location = Eigen::Vector3d::Zero();
  ConstraintAction action = ConstraintAction::kContact;
  int obstacle = -1;       // index of the tag's figure among the obstacles; -1 = none
  OrientedBox surface_ms;  // a contact with the tag's figure's surface: that box (world); empty = none
};

// A carried object of the source (the abstraction's CarryInterval with a source joint).
struct SourceCarry {
  int sensor = -1;                                            // source joint
  int start = 0, end = 0;                                     // frames; end at the clip's last frame = never put down
  Eigen::Vector3d grasp_offset_ls = Eigen::Vector3d::Zero();  // sensor frame, metres
  Eigen::Quaterniond grasp_rotation_ls = Eigen::Quaterniond::Identity();  // sensor frame
};

struct MappedGoals {
  std::vector<EffectorGoal> goals;
  std::vector<int> constraint_of_goal;  // index into the constraints, per goal
  std::vector<CarriedObject> carried;
  std::vector<int> carry_of;  // index into the carries, per carried object
  std::vector<std::string> warnings;
};

// Both maps valid for their rigs; refuses joints or frames outside the rigs and the clip.
Status MapConstraintsToGoals(const Skeleton& source, const Motion& source_motion, const BoneMap& source_map,
                             const Skeleton& target, const BoneMap& target_map,
                             const std::vector<ReviewedConstraint>& constraints,
                             const std::vector<SourceCarry>& carries, MappedGoals* out);

}  // namespace mimic
