// Gaze on the target (retarget stage 6, after the spine; paper §6, docs/spec.md §4.4): at each gaze
// frame the neck takes a share of the turn (neck_share), the head the rest so its line of
// sight passes through the point, and mapped eyes aim at it (vergence); the neck-head chain
// is then interpolated by s_hat (interpolate.h). gaze.h finds gaze constraints on the source;
// this file meets them on the target.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "mimic/bone_map.h"
#include "mimic/gaze.h"
#include "mimic/ik.h"
#include "mimic/interpolate.h"
#include "mimic/motion.h"
#include "mimic/skeleton.h"
#include "mimic/status.h"

namespace mimic {

// A visual-attention constraint: at `frame` the target looks at `point_ms` (metres).
struct GazeGoal {
  int frame = -1;
  Eigen::Vector3d point_ms = Eigen::Vector3d::Zero();
};

struct GazeReport {
  double error_before_deg = 0.0;  // naive copy's line of sight vs the point
  double error_after_deg = 0.0;
};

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

// One frame: turns neck (by neck_share of the turn), head and eyes of `pose` (model-space
// values up to date) so the line of sight passes through `point_ms`.
void SolveGaze(const Skeleton& skeleton, const GazeRig& rig, const Eigen::Vector3d& point_ms, double neck_share,
               FramePose* pose);

// The stage: solves every gaze frame of `motion` (a second point at the same frame wins,
// warned) into `keys` (ChainKeysFor the neck-head chain, no frames yet) and interpolates the
// chain by s_hat of `source`. `keys` keeps the key frames (later stages' anchors). Inputs are
// valid (Retarget validated them).
Status SolveGazeGoals(const Skeleton& target, const GazeRig& rig, const std::vector<GazeGoal>& gaze, double neck_share,
                      const Motion& source, InterpolationMode mode, Motion* motion, ChainKeys* keys, FramePose* pose,
                      InterpolateScratch* scratch, std::vector<std::string>* warnings);

}  // namespace mimic
