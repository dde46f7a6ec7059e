// Gaze on the target (the retarget stage after spine assist; paper §6, docs/spec.md §4.4): at each gaze
// frame the neck takes a share of the turn (neck_share), the head the rest so its line of
// sight passes through the point, and mapped eyes aim at it (vergence); the neck-head chain
// is then interpolated by s_hat (interpolate.h). gaze.h finds gaze constraints on the source;
// this file meets them on the target.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "mimic/abstraction/gaze.h"
#include "mimic/base/status.h"
#include "mimic/retarget/interpolate.h"
#include "mimic/retarget/retarget.h"
#include "mimic/rig/bone_map.h"
#include "mimic/rig/ik.h"
#include "mimic/rig/motion.h"
#include "mimic/rig/skeleton.h"

namespace mimic {

// The target rig's line of sight, the same definition the abstraction uses (gaze.h): a ray in
// the head's frame from the eye midpoint along the head's rest forward. Eyes, when mapped,
// carry that forward direction in their own frames.
struct GazeRig {
  int neck = -1;
  int eyes[2] = {-1, -1};
  LineOfSight line_of_sight;  // head, origin_ls (m), forward_ls (unit)
  Eigen::Vector3d eye_forward_ls[2] = {Eigen::Vector3d(0.0, -1.0, 0.0), Eigen::Vector3d(0.0, -1.0, 0.0)};
  Eigen::Vector3d forward_ms = Eigen::Vector3d(0.0, -1.0, 0.0);  // at rest, model space
};
// `given` with head >= 0 is used as is (validated); otherwise FindLineOfSight on the target,
// with the head role taken from the map when the names disagree.
Result<GazeRig> MakeGazeRig(const Skeleton& skeleton, const BoneMap& map, const LineOfSight& given = LineOfSight{});
// Angle (degrees) between the line of sight in `pose` and the direction to `point_ms`: the
// largest over the head's line and each mapped eye's.
double GazeErrorDeg(const GazeRig& rig, const FramePose& pose, const Eigen::Vector3d& point_ms);

// What the gaze stage reads: the target and its gaze rig, the neck's share of each turn
// (RetargetSettings::neck_share), and the source and mode the neck-head chain is
// interpolated by.
struct GazeModel {
  const Skeleton& target;
  const GazeRig& rig;
  double neck_share;
  const Motion& source;
  InterpolationMode mode;
};

// One frame: turns neck (by neck_share of the turn), head and eyes of `pose` (model-space
// values up to date) so the line of sight passes through `point_ms`.
void SolveGaze(const GazeModel& model, const Eigen::Vector3d& point_ms, FramePose* pose);

// The stage: solves every gaze frame of `motion` (a second point at the same frame wins,
// warned) into `keys` (ChainKeysFor the neck-head chain, no frames yet) and interpolates the
// chain by s_hat of `source`. `keys` keeps the key frames (later stages' anchors). Inputs are
// valid (Retarget validated them).
// `keys` and `motion` are written; `pose` and `scratch` are scratch.
struct GazeData {
  Motion* motion;
  ChainKeys* keys;
  FramePose* pose;
  InterpolateScratch* scratch;
  std::vector<std::string>* warnings;
};
Status SolveGazeGoals(const GazeModel& model, const std::vector<GazeGoal>& gaze, GazeData data);

}  // namespace mimic
