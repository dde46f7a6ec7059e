// Control rigs: the pose of the controls that move a rig's deforming bones (Rigify's generated
// rig, or bones that copy a control), from the motion mapped onto those bones.
//
// The bpy layer reads the rig (which control follows which mapped joint, which keyed control
// moves each control's parent) and the bones' rest frames; this solves every frame.
// Spaces: "ms" the mapped skeleton's model space (world, metres); "as" the armature's own space
// (the armature object's transform taken out; its units). A control's pose is Blender's: its
// armature-space frame is parent_as * parent_rest^-1 * control_rest * basis.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "mimic/base/status.h"
#include "mimic/rig/motion.h"
#include "mimic/rig/skeleton.h"

namespace mimic {

// A rigid frame: a head (translation) and axes (rotation).
struct RigidFrame {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

// The armature object's transform: world = scale * (rotation * armature) + translation.
struct Similarity {
  double scale = 1.0;  // > 0
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

enum class ControlKind {
  kFollow,  // moves rigidly with mapped joint `joint`: frame_as = joint_as * offset
  kPole,    // an IK pole target in the plane of upper-lower-end, in front of `lower`
  kRest,    // keyed at its rest pose (identity basis)
};

enum class KeyLocation {
  kNever,    // basis location left zero (rotation-only controls; connected bones)
  kAlways,   // free controls (the torso, IK controls, poles)
  kIfMoved,  // kept only where the solve moves it beyond round-off (1e-6 armature units)
};

struct ControlTarget {
  ControlKind kind = ControlKind::kFollow;
  // kFollow: offset = joint rest^-1 * control rest (armature space). aim_joint >= 0: the frame
  // is then turned about its head by the least rotation that points its +Y axis (the bone's
  // direction) at that joint's head (one control spanning two mapped bones, e.g. a neck).
  int joint = -1;
  int aim_joint = -1;
  // kPole: `distance` (armature units) from lower's head, on the side `lower` bends to, with
  // the pole's rest axes `rest_rotation`; where the chain is straight, toward the pole's rest
  // head carried by `upper` (offset = upper rest^-1 * pole rest).
  int upper = -1, lower = -1, end = -1;
  double distance = 0.0;
  Eigen::Quaterniond rest_rotation = Eigen::Quaterniond::Identity();
  RigidFrame offset;
  // What moves the control's parent: control `above` (an index earlier in the list) with
  // parent_offset = above rest^-1 * control rest; above = -1: the parent rests, parent_offset =
  // control rest.
  int above = -1;
  RigidFrame parent_offset;
  // The basis location is keyed in these axes: the bone's rest frame in its parent's when its
  // location is not local to it (Blender's "Local Location" off), identity otherwise.
  Eigen::Quaterniond location_axes = Eigen::Quaterniond::Identity();
  KeyLocation key_location = KeyLocation::kNever;
};

// Names "follow", "pole", "rest" and "never", "always", "if-moved"; the parsers refuse anything
// else, naming it.
const char* ControlKindName(ControlKind kind);
Status ParseControlKind(const std::string& name, ControlKind* out);
const char* KeyLocationName(KeyLocation mode);
Status ParseKeyLocation(const std::string& name, KeyLocation* out);

// Pose-basis values of every control on every frame of `mapped` (a motion of `skeleton`, which
// the joints index), as a Motion of controls.size() joints (rotation; translation in the
// control's location axes, armature units). Refuses bad indices, an `above` that is not earlier
// in the list or that rests, a non-positive scale, naming the control by its index.
Status SolveControls(const Skeleton& skeleton, const Motion& mapped, const Similarity& world_from_armature,
                     const std::vector<ControlTarget>& controls, Motion* bases);

}  // namespace mimic
