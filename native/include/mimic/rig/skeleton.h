// Skeleton: the rig's joints in depth-first order, with rest offsets and rest orientations.
//
// Joint j's model-space transform for a pose (see kinematics.h):
//   model_T_j = model_T_parent * T(rest_offset_ls[j]) * R(rest_rotation_ls[j])
//               * T(pose translation) * R(pose rotation)
// so an identity pose is the rest pose. This is Blender's pose-bone convention (pose values
// relative to the bone's rest frame); a BVH skeleton has identity rest rotations.
//
// One struct serves as both the editable description and the runtime data: it is a handful
// of flat arrays already, so a separate "offline" type would only copy them. Validate()
// before use; every algorithm assumes a valid skeleton.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "mimic/base/status.h"

namespace mimic {

struct Skeleton {
  std::vector<std::string> names;  // unique, non-empty
  std::vector<int> parents;        // parents[j] < j; -1 only for joint 0 (the single root)
  // Head of joint j in its parent's rest frame (metres); for the root, in model space.
  std::vector<Eigen::Vector3d> rest_offsets_ls;
  // Rest frame of joint j relative to its parent's rest frame; unit quaternions.
  std::vector<Eigen::Quaterniond> rest_rotations_ls;
  // Optional end point of a leaf (BVH "End Site") in the joint's rest frame, metres;
  // has_end_site[j] says whether joint j has one.
  std::vector<Eigen::Vector3d> end_sites_ls;
  std::vector<char> has_end_site;

  int num_joints() const { return static_cast<int>(names.size()); }

  // Appends a joint; returns its index. `parent` must be an existing joint or -1 (root).
  int AddJoint(const std::string& name, int parent, const Eigen::Vector3d& offset_ls,
               const Eigen::Quaterniond& rest_rotation_ls = Eigen::Quaterniond::Identity());

  // Checks sizes, parent order (depth-first: parent < child), one root, unique non-empty names,
  // finite values and unit rest rotations. The message names the offending joint.
  Status Validate() const;

  // True when `ancestor` is `joint` or on its parent path (both valid indices).
  bool IsAncestorOrSelf(int ancestor, int joint) const;

  // Index of the joint called `name`, or -1.
  int Find(const std::string& name) const;

  // Children of each joint, in index order.
  std::vector<std::vector<int>> Children() const;
};

}  // namespace mimic
