#include "mimic/retarget/control_rig.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "mimic/base/enum_names.h"
#include "mimic/rig/kinematics.h"

namespace mimic {
namespace {

RigidFrame Compose(const RigidFrame& a, const RigidFrame& b) {
  return {(a.rotation * b.rotation).normalized(), a.translation + a.rotation * b.translation};
}

RigidFrame Inverse(const RigidFrame& a) {
  const Eigen::Quaterniond q = a.rotation.conjugate();
  return {q, -(q * a.translation)};
}

// The least rotation about the frame's head that points its +Y axis at `target`.
RigidFrame Aimed(const RigidFrame& frame, const Eigen::Vector3d& target) {
  const Eigen::Vector3d y = frame.rotation * Eigen::Vector3d::UnitY();
  const Eigen::Vector3d d = target - frame.translation;
  if (d.norm() < 1e-12) return frame;
  return {(Eigen::Quaterniond::FromTwoVectors(y, d) * frame.rotation).normalized(), frame.translation};
}

Status Check(const ControlTarget& c, int index, int joints, bool rest_above) {
  const std::string name = "control " + std::to_string(index);
  auto joint_ok = [&](int j) { return j >= 0 && j < joints; };
  if (c.above >= index || c.above < -1)
    return Status::Invalid(name + ": 'above' must name an earlier control or be -1");
  if (c.above >= 0 && rest_above) return Status::Invalid(name + ": 'above' names a control keyed at rest");
  if (c.kind == ControlKind::kFollow && (!joint_ok(c.joint) || (c.aim_joint != -1 && !joint_ok(c.aim_joint)))) {
    return Status::Invalid(name + ": joint index out of range");
  }
  if (c.kind == ControlKind::kPole && (!joint_ok(c.upper) || !joint_ok(c.lower) || !joint_ok(c.end) ||
                                       !(c.distance >= 0.0) || !std::isfinite(c.distance))) {
    return Status::Invalid(name + ": a pole needs three joint indices and a distance >= 0");
  }
  return Status::Ok();
}

}  // namespace

constexpr EnumNames<ControlKind, 3> kControlKindNames = {
    {{ControlKind::kFollow, "follow"}, {ControlKind::kPole, "pole"}, {ControlKind::kRest, "rest"}}};
constexpr EnumNames<KeyLocation, 3> kKeyLocationNames = {
    {{KeyLocation::kNever, "never"}, {KeyLocation::kAlways, "always"}, {KeyLocation::kIfMoved, "if-moved"}}};

const char* ControlKindName(ControlKind kind) { return EnumName(kControlKindNames, kind); }
Status ParseControlKind(const std::string& name, ControlKind* out) {
  return ParseEnum(kControlKindNames, name, "control kind", out);
}
const char* KeyLocationName(KeyLocation mode) { return EnumName(kKeyLocationNames, mode); }
Status ParseKeyLocation(const std::string& name, KeyLocation* out) {
  return ParseEnum(kKeyLocationNames, name, "key location", out);
}

Status SolveControls(const Skeleton& skeleton, const Motion& mapped, const Similarity& world_from_armature,
                     const std::vector<ControlTarget>& controls, Motion* bases) {
  if (!(world_from_armature.scale > 0.0) || !std::isfinite(world_from_armature.scale)) {
    return Status::Invalid("the armature's scale must be > 0");
  }
  std::vector<int> joints;
  for (size_t k = 0; k < controls.size(); ++k) {
    const ControlTarget& c = controls[k];
    const bool rest_above =
        c.above >= 0 && c.above < static_cast<int>(k) && controls[c.above].kind == ControlKind::kRest;
    if (Status st = Check(c, static_cast<int>(k), skeleton.num_joints(), rest_above); !st.ok()) return st;
    for (int j : {c.joint, c.aim_joint, c.upper, c.lower, c.end}) {
      if (j >= 0) joints.push_back(j);
    }
  }
  PoseTrack track;
  if (Status st = ForwardKinematicsSubset(skeleton, mapped, joints, &track); !st.ok()) return st;
  const int frames = mapped.num_frames;
  const int count = static_cast<int>(controls.size());
  *bases = Motion::Rest(frames, count, mapped.fps);
  // World (ms) -> armature (as): as = (rotation^-1 * (ms - translation)) / scale.
  const Eigen::Quaterniond to_as = world_from_armature.rotation.conjugate().normalized();
  const double inv_scale = 1.0 / world_from_armature.scale;
  auto joint_as = [&](int f, int j) {
    return RigidFrame{(to_as * track.rotation(f, j)).normalized(),
                      inv_scale * (to_as * (track.position(f, j) - world_from_armature.translation))};
  };
  std::vector<RigidFrame> solved(count);  // this frame's armature-space frame of each control
  std::vector<double> largest_move(count, 0.0);
  for (int f = 0; f < frames; ++f) {
    for (int k = 0; k < count; ++k) {
      const ControlTarget& c = controls[k];
      RigidFrame world;
      if (c.kind == ControlKind::kRest) {
        solved[k] = world;  // unused by others: a resting control moves nothing here
        continue;
      }
      if (c.kind == ControlKind::kFollow) {
        world = Compose(joint_as(f, c.joint), c.offset);
        if (c.aim_joint >= 0) world = Aimed(world, joint_as(f, c.aim_joint).translation);
      } else {
        const RigidFrame upper_frame = joint_as(f, c.upper);
        const Eigen::Vector3d upper = upper_frame.translation;
        const Eigen::Vector3d lower = joint_as(f, c.lower).translation;
        const Eigen::Vector3d end = joint_as(f, c.end).translation;
        Eigen::Vector3d line = end - upper;
        if (line.norm() > 1e-12) line.normalize();
        Eigen::Vector3d side = (lower - upper) - (lower - upper).dot(line) * line;
        if (side.norm() <= 1e-3 * (lower - upper).norm()) {
          side = Compose(upper_frame, c.offset).translation - lower;  // straight: the rest side
        }
        if (side.norm() > 1e-12) side.normalize();
        world = {c.rest_rotation, lower + c.distance * side};
      }
      solved[k] = world;
      // Blender: world = parent * parent_rest^-1 * rest * basis, parent moving with `above`.
      const RigidFrame basis = c.above < 0 ? Compose(Inverse(c.parent_offset), world)
                                           : Compose(Inverse(Compose(solved[c.above], c.parent_offset)), world);
      const size_t at = static_cast<size_t>(f) * count + k;
      bases->rotations[at] = basis.rotation;
      if (c.key_location != KeyLocation::kNever) {
        bases->translations[at] = c.location_axes * basis.translation;
        largest_move[k] = std::max(largest_move[k], bases->translations[at].cwiseAbs().maxCoeff());
      }
    }
  }
  for (int k = 0; k < count; ++k) {
    if (controls[k].key_location == KeyLocation::kIfMoved && largest_move[k] <= 1e-6) {
      for (int f = 0; f < frames; ++f) bases->translations[static_cast<size_t>(f) * count + k].setZero();
    }
  }
  return Status::Ok();
}

}  // namespace mimic
