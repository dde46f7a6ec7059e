// Inverse kinematics on one frame's pose (paper §5: constraints solved at constraint frames).
//
// * SolveTwoBone: analytic shoulder-elbow-wrist (hip-knee-ankle). The swivel (elbow plane) is
//   taken from the pose it starts from — the mapped pose — so the arm keeps the source's
//   elbow direction; joints in between (twist segments) keep their local values.
// * SolveDls: damped least squares for longer chains, 3 rotational DOF per joint, with
//   per-joint limits (maximum deviation from the pose it started from, since rigs carry no
//   anatomical limits), per-joint stiffness and a bias toward the starting (mapped) pose.
// Unreachable targets are met as closely as the chain allows: the limb points straight at
// the target, every angle stays finite, and IkReport says how far it still is.
#pragma once

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <vector>

#include "mimic/base/status.h"
#include "mimic/rig/motion.h"
#include "mimic/rig/skeleton.h"

namespace mimic {

// One frame's pose: local pose values (as in Motion) and their model-space result.
struct FramePose {
  std::vector<Eigen::Quaterniond> rotations;     // local, relative to rest (skeleton.h)
  std::vector<Eigen::Vector3d> translations;     // local, metres
  std::vector<Eigen::Vector3d> positions_ms;     // joint heads, metres (after Update)
  std::vector<Eigen::Quaterniond> rotations_ms;  // joint frames (after Update)

  void Resize(int joints);
  void Update(const Skeleton& skeleton);  // forward kinematics of the local values
  // After only `joint`'s local values changed (the rest up to date): FK of its subtree.
  void UpdateSubtree(const Skeleton& skeleton, int joint);
  // FK of `joints` only (ascending, each joint's parent listed before it or up to date): the
  // other model-space values are left as they were. For callers that read a few chains.
  void UpdateJoints(const Skeleton& skeleton, const std::vector<int>& joints);
  std::vector<char> in_subtree;  // scratch of UpdateSubtree
};

// A point on a joint (the sensor point of a goal, a sole point, the eye origin): the joint's
// model-space head plus its frame times `offset_ls` (metres, the joint's frame). The one
// formula every stage uses; `pose` must have the joint's model-space values up to date.
inline Eigen::Vector3d PointOnJoint(const FramePose& pose, int joint, const Eigen::Vector3d& offset_ls) {
  return pose.positions_ms[joint] + pose.rotations_ms[joint] * offset_ls;
}

// Frame `frame` of `motion` (valid, same joints as the pose): CopyFrame sets the local values
// only (model-space values left stale); LoadFrame also runs FK; LoadFrameJoints runs FK of
// `joints` only (JointsWithAncestors, kinematics.h): the others keep stale values and must not
// be read.
void CopyFrame(const Motion& motion, int frame, FramePose* pose);
void LoadFrame(const Motion& motion, int frame, FramePose* pose, const Skeleton& skeleton);
void LoadFrameJoints(const Motion& motion, int frame, FramePose* pose, const Skeleton& skeleton,
                     const std::vector<int>& joints);

// Turns joint `joint`'s model-space frame by `delta_ms` (pre-multiplied, about its head),
// by changing only its local rotation, and refreshes the pose.
void RotateJointMs(const Skeleton& skeleton, int joint, const Eigen::Quaterniond& delta_ms, FramePose* pose);

struct IkTarget {
  int effector = -1;                                      // joint index
  Eigen::Vector3d offset_ls = Eigen::Vector3d::Zero();    // point on the effector, its frame, metres
  Eigen::Vector3d position_ms = Eigen::Vector3d::Zero();  // where that point must go, metres
  bool has_orientation = false;                           // also set the effector's model-space frame
  Eigen::Quaterniond orientation_ms = Eigen::Quaterniond::Identity();
};

struct IkReport {
  double remaining_m = 0.0;  // distance from the effector point to the target after solving
  bool reached = false;      // remaining_m <= tolerance
  int iterations = 0;
};

// Model-space point of the target's effector in `pose` (effector head + frame * offset).
Eigen::Vector3d EffectorPoint(const FramePose& pose, const IkTarget& target);

struct TwoBoneChain {
  int upper = -1;           // shoulder / hip joint (its head is the pivot)
  int lower = -1;           // elbow / knee, a descendant of upper
  int effector_joint = -1;  // wrist / ankle, a descendant of lower; IkTarget::effector must be it
};

struct TwoBoneOptions {
  double tolerance_m = 1e-5;
  // Bend direction used only when the starting limb is (nearly) straight, model space.
  Eigen::Vector3d fallback_pole_ms = Eigen::Vector3d(0.0, 0.0, -1.0);
  int max_iterations = 12;  // passes (one is exact; more only guard rounding with an orientation)
};

// `pose` must be up to date (Update). Refuses chains whose joints are not nested.
Status SolveTwoBone(const Skeleton& skeleton, const TwoBoneChain& chain, const IkTarget& target,
                    const TwoBoneOptions& options, FramePose* pose, IkReport* report);

struct DlsJoint {
  int joint = -1;
  double max_deviation_rad = 3.2;  // from the starting pose; > pi means unlimited
  double stiffness = 1.0;          // >= 1 moves less (damping and bias scale with it)
};

// The DLS Jacobian: d(point_ms)/d(omega) for a model-space rotation omega (radians, model
// axes) of each chain joint about its head: 3 columns per joint, in chain order, column
// 3 i + k = e_k x (point_ms - head of joint i). `jacobian` is resized to 3 x 3 * chain size.
void PointJacobian(const FramePose& pose, const std::vector<DlsJoint>& chain, const Eigen::Vector3d& point_ms,
                   Eigen::MatrixXd* jacobian);

struct DlsOptions {
  int max_iterations = 60;
  double damping = 0.03;       // metres; larger = slower but steadier near singularities
  double bias_weight = 0.02;   // pull toward the starting pose (metres per radian)
  double max_step_rad = 0.25;  // per joint per iteration
  double tolerance_m = 1e-5;
};

// Caller-owned scratch: no allocation inside the iteration loop once sized.
struct DlsScratch {
  Eigen::MatrixXd jacobian, normal;
  Eigen::VectorXd rhs, step;
  std::vector<Eigen::Quaterniond> start, best;
};

// Chain joints in any order (each must be an ancestor of the effector or the effector).
Status SolveDls(const Skeleton& skeleton, const std::vector<DlsJoint>& chain, const IkTarget& target,
                const DlsOptions& options, FramePose* pose, IkReport* report, DlsScratch* scratch);

}  // namespace mimic
