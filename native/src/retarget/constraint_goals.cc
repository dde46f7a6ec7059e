#include "mimic/retarget/constraint_goals.h"

#include "mimic/retarget/transfer.h"
#include "mimic/rig/kinematics.h"

namespace mimic {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

// The target joint of the role the source joint has; -1 when it has none on either rig.
int TargetOf(const BoneMap& source_map, const BoneMap& target_map, int source_joint) {
  for (int r = 0; r < kRoleCount; ++r) {
    if (source_map.joints[r] == source_joint) return target_map.joints[r];
  }
  return -1;
}

Status Check(const Skeleton& source, const Motion& motion, const std::vector<ReviewedConstraint>& constraints,
             const std::vector<SourceCarry>& carries) {
  const int ns = source.num_joints(), nf = motion.num_frames;
  auto joint = [ns](int j) { return j >= 0 && j < ns; };
  auto frame = [nf](int f) { return f >= 0 && f < nf; };
  for (const ReviewedConstraint& c : constraints) {
    const std::string who = "constraint " + std::to_string(c.id);
    if (!joint(c.sensor)) return Status::Invalid(who + ": sensor is not a source joint");
    if (c.type == TagType::kSelf && !joint(c.bone))
      return Status::Invalid(who + ": the SELF site's bone is not a source joint");
    if (!frame(c.frame)) return Status::Invalid(who + ": frame " + std::to_string(c.frame) + " is outside the clip");
    if (!c.location.allFinite()) return Status::Invalid(who + ": non-finite location");
  }
  for (size_t i = 0; i < carries.size(); ++i) {
    if (!joint(carries[i].sensor))
      return Status::Invalid("carry " + std::to_string(i) + ": sensor is not a source joint");
  }
  return Status::Ok();
}

}  // namespace

Status MapConstraintsToGoals(const Skeleton& source, const Motion& source_motion, const BoneMap& source_map,
                             const Skeleton& target, const BoneMap& target_map,
                             const std::vector<ReviewedConstraint>& constraints,
                             const std::vector<SourceCarry>& carries, MappedGoals* out) {
  if (Status st = source_map.Validate(source); !st.ok()) return Status::Invalid("source " + st.message);
  if (Status st = target_map.Validate(target); !st.ok()) return Status::Invalid("target " + st.message);
  if (Status st = source_motion.Validate(source); !st.ok()) return Status::Invalid("source motion: " + st.message);
  if (Status st = Check(source, source_motion, constraints, carries); !st.ok()) return st;
  *out = MappedGoals();
  TransferSetup setup;  // for the SELF offsets: the default transfer's bone size ratios
  if (Status st = PrepareTransfer(source, source_map, target, target_map, {}, &setup); !st.ok()) return st;
  std::vector<Vector3d> src_heads, tgt_heads;
  std::vector<Quaterniond> src_rest, tgt_rest;
  RestPose(source, &src_heads, &src_rest);
  RestPose(target, &tgt_heads, &tgt_rest);
  PoseTrack frames;  // the source's joint frames at the grasps and put-downs only
  std::vector<int> grasp_frames;
  for (const ReviewedConstraint& c : constraints) {
    if (c.action != ConstraintAction::kContact) grasp_frames.push_back(c.frame);
  }
  if (!grasp_frames.empty()) {
    if (Status st = ForwardKinematicsFrames(source, source_motion, grasp_frames, &frames); !st.ok()) return st;
  }
  int grasp_row = 0;
  for (size_t i = 0; i < constraints.size(); ++i) {
    const ReviewedConstraint& c = constraints[i];
    const int row = c.action != ConstraintAction::kContact ? grasp_row++ : -1;
    const std::string who = "constraint " + std::to_string(c.id);
    EffectorGoal g;
    g.effector = TargetOf(source_map, target_map, c.sensor);
    if (g.effector < 0) {
      out->warnings.push_back(who + ": sensor '" + source.names[c.sensor] + "' has no target bone; skipped");
      continue;
    }
    g.frame = c.frame;
    g.hold_start = c.hold_start;
    g.hold_end = c.hold_end;
    g.obstacle = c.obstacle;
    if (c.type == TagType::kSelf) {
      g.kind = GoalLocationKind::kRelative;
      g.relative_joint = TargetOf(source_map, target_map, c.bone);
      if (g.relative_joint < 0) {
        out->warnings.push_back(who + ": bone '" + source.names[c.bone] + "' of tag '" + c.tag +
                                "' has no target bone; skipped");
        continue;
      }
      Result<Vector3d> offset = MapOffsetToTarget(setup, g.relative_joint, c.location);
      if (!offset.ok()) return Status::Invalid(who + ": " + offset.status.message);
      g.relative_offset_ls = offset.value;
    } else {
      g.location_ms = c.location;
      g.surface_ms = c.surface_ms;
    }
    if (row >= 0) {
      // The same world rotation from rest as the source hand's: W A_s^-1 A_t.
      const Quaterniond w = frames.rotation(row, c.sensor);
      g.keep_orientation = true;
      g.orientation_ms = w * src_rest[c.sensor].conjugate() * tgt_rest[g.effector];
    }
    out->goals.push_back(g);
    out->constraint_of_goal.push_back(static_cast<int>(i));
  }
  const int last = source_motion.num_frames - 1;
  for (size_t i = 0; i < carries.size(); ++i) {
    const SourceCarry& k = carries[i];
    const int tj = TargetOf(source_map, target_map, k.sensor);
    if (tj < 0) continue;
    const Quaterniond change = tgt_rest[tj].conjugate() * src_rest[k.sensor];
    CarriedObject o;
    o.effector = tj;
    o.grasp_frame = k.start;
    o.release_frame = k.end >= last ? -1 : k.end;
    o.offset_position_ls = change * k.grasp_offset_ls;
    o.offset_rotation_ls = change * k.grasp_rotation_ls;
    out->carried.push_back(o);
    out->carry_of.push_back(static_cast<int>(i));
  }
  return Status::Ok();
}

}  // namespace mimic
