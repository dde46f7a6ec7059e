// Forward kinematics and rest-frame changes over whole clips.
//
// Model space ("ms") is the armature's own space; with the armature object at the origin it is
// Blender's world space (Z up, metres).
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "mimic/base/status.h"
#include "mimic/rig/motion.h"
#include "mimic/rig/skeleton.h"

namespace mimic {

// Model-space joint transforms of every frame, indexed [frame * columns() + column of joint].
// A full track stores every joint (column = joint, column_of empty); a subset track
// (ForwardKinematicsSubset) stores only some, which keeps long clips small.
struct PoseTrack {
  int num_frames = 0;
  int num_joints = 0;                            // the skeleton's, stored or not
  std::vector<int> column_of;                    // subset: joint -> column, -1 = not stored
  std::vector<int> stored_joints;                // subset: column -> joint
  std::vector<Eigen::Vector3d> positions_ms;     // joint heads, metres
  std::vector<Eigen::Quaterniond> rotations_ms;  // joint frames (rest frame times pose)

  int columns() const { return column_of.empty() ? num_joints : static_cast<int>(stored_joints.size()); }
  bool has(int joint) const { return joint >= 0 && joint < num_joints && (column_of.empty() || column_of[joint] >= 0); }
  int joint_of_column(int column) const { return column_of.empty() ? column : stored_joints[column]; }
  size_t index(int frame, int joint) const {
    return static_cast<size_t>(frame) * columns() + (column_of.empty() ? joint : column_of[joint]);
  }
  const Eigen::Vector3d& position(int frame, int joint) const { return positions_ms[index(frame, joint)]; }
  const Eigen::Quaterniond& rotation(int frame, int joint) const { return rotations_ms[index(frame, joint)]; }
};

// One joint of one frame: its model-space head and frame from its local pose values and its
// parent's model-space head and frame (already computed). The formula every FK here uses.
inline void ForwardKinematicsJoint(const Skeleton& skeleton, int j, const Eigen::Quaterniond& rotation,
                                   const Eigen::Vector3d& translation, Eigen::Vector3d* positions_ms,
                                   Eigen::Quaterniond* rotations_ms) {
  const int p = skeleton.parents[j];
  const Eigen::Quaterniond& rest = skeleton.rest_rotations_ls[j];
  const Eigen::Vector3d& offset = skeleton.rest_offsets_ls[j];
  const Eigen::Quaterniond rest_ms = p < 0 ? rest : rotations_ms[p] * rest;
  const Eigen::Vector3d head_ms = p < 0 ? offset : Eigen::Vector3d(positions_ms[p] + rotations_ms[p] * offset);
  positions_ms[j] = head_ms + rest_ms * translation;
  rotations_ms[j] = (rest_ms * rotation).normalized();
}

// One frame: local pose values (arrays of skeleton.num_joints()) -> model-space heads/frames.
// No validation: the hot loop of everything else. Rotations are normalised on the way.
void ForwardKinematicsFrame(const Skeleton& skeleton, const Eigen::Quaterniond* rotations,
                            const Eigen::Vector3d* translations, Eigen::Vector3d* positions_ms,
                            Eigen::Quaterniond* rotations_ms);

// All frames. Validates both inputs; `out` is resized (reused storage when already sized).
Status ForwardKinematics(const Skeleton& skeleton, const Motion& motion, PoseTrack* out);

// Only the listed joints and their ancestors, for stages that read a few joints of long clips
// (abstraction reads the sensors, SELF bones and the head): a subset track that stores the
// listed joints only (has() is false for the others). Validates like ForwardKinematics; bad
// indices refused.
Status ForwardKinematicsSubset(const Skeleton& skeleton, const Motion& motion, const std::vector<int>& joints,
                               PoseTrack* out);
// The same without validating skeleton and motion (callers that validated them already and
// run FK repeatedly, e.g. retarget's clearance scans); joint indices are still checked.
Status ForwardKinematicsSubsetUnchecked(const Skeleton& skeleton, const Motion& motion, const std::vector<int>& joints,
                                        PoseTrack* out);
// A subset track (ForwardKinematicsSubset* of this skeleton) brought up to date with `motion`
// at the frames where `changed` (one entry per frame) is non-zero; the other rows are kept.
// Each row is the one a full pass would write. For stages that change a few spans of a long
// clip between scans (retarget's clearance).
void UpdateForwardKinematicsSubset(const Skeleton& skeleton, const Motion& motion, const std::vector<char>& changed,
                                   PoseTrack* track);

// `joints` (valid indices; -1 entries are skipped) with all their ancestors, ascending
// (parents first): the joints FK of those joints has to compute.
std::vector<int> JointsWithAncestors(const Skeleton& skeleton, const std::vector<int>& joints);

// FK of the listed frames only (0-based, any order, repeats allowed): out holds
// frames.size() frames, in that order. Refuses a frame outside the clip, naming it.
Status ForwardKinematicsFrames(const Skeleton& skeleton, const Motion& motion, const std::vector<int>& frames,
                               PoseTrack* out);

// The rest pose in model space: heads and rest frames of every joint.
void RestPose(const Skeleton& skeleton, std::vector<Eigen::Vector3d>* positions_ms,
              std::vector<Eigen::Quaterniond>* rotations_ms);

// Re-expresses skeleton and motion over new model-space rest frames (one per joint) without
// changing any joint's model-space head position or motion: pose rotations become
// A'^-1 A q A^-1 A' (A, A' old and new rest frames), translations A'^-1 A t.
// Used to give BVH joints (world-aligned rest frames) Blender's bone-aligned rest frames.
Status ReorientRest(const Skeleton& skeleton, const Motion& motion,
                    const std::vector<Eigen::Quaterniond>& new_rest_rotations_ms, Skeleton* out_skeleton,
                    Motion* out_motion);
// The per-joint change of rest frame A'^-1 A that ReorientRest applies (pose values become
// change q change^-1 and change t), for callers that transform values on the fly.
Status RestFrameChange(const Skeleton& skeleton, const std::vector<Eigen::Quaterniond>& new_rest_rotations_ms,
                       std::vector<Eigen::Quaterniond>* change);

// The inverse of ForwardKinematics: local pose values (relative to each joint's rest frame)
// that reproduce the given model-space heads and joint frames (e.g. sampled from Blender's
// evaluated pose, or produced by IK). Heads that a joint's rest offset cannot reach without
// translation become pose translations. `track` must hold frames x skeleton.num_joints().
Status LocalPoseFromModel(const Skeleton& skeleton, const PoseTrack& track, double fps, Motion* out);

}  // namespace mimic
