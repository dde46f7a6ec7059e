// Motion: per-frame pose values of every joint of one skeleton, at a fixed frame rate.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "mimic/base/status.h"
#include "mimic/rig/skeleton.h"

namespace mimic {

struct Motion {
  double fps = 30.0;  // frames per second, > 0
  int num_frames = 0;
  int num_joints = 0;
  // Indexed [frame * num_joints + joint]. Pose values relative to the joint's rest frame
  // (skeleton.h): translation in metres, rotation a unit quaternion. A joint without animated
  // translation has zero translation.
  std::vector<Eigen::Vector3d> translations;
  std::vector<Eigen::Quaterniond> rotations;

  // Identity poses (the rest pose) for `frames` frames of `joints` joints.
  static Motion Rest(int frames, int joints, double fps);
  // The same in place, in this motion's storage: no fresh memory when it already held at least
  // frames x joints poses (a motion that is no longer needed, filled again).
  void ResetToRest(int frames, int joints, double frames_per_second);

  const Eigen::Quaterniond& rotation(int frame, int joint) const {
    return rotations[static_cast<size_t>(frame) * num_joints + joint];
  }
  const Eigen::Vector3d& translation(int frame, int joint) const {
    return translations[static_cast<size_t>(frame) * num_joints + joint];
  }

  // Sizes agree with `skeleton`, fps > 0, all values finite, rotations of unit length
  // (within 1e-3; they are renormalised by kinematics). The message names frame and joint.
  Status Validate(const Skeleton& skeleton) const;
};

}  // namespace mimic
