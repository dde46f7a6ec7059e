#include "stages/gaze_solve.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "mimic/rig/kinematics.h"

namespace mimic {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

constexpr double kRadToDeg = 57.29577951308232;

// Turns `joint` by `fraction` of the rotation taking the line of sight (origin, dir) onto the
// point.
void TurnToward(const Skeleton& s, int joint, const Vector3d& origin, const Vector3d& dir, const Vector3d& point,
                double fraction, FramePose* pose) {
  const Vector3d want = point - origin;
  if (want.norm() < 1e-9 || dir.norm() < 1e-9) return;
  const Quaterniond full = Quaterniond::FromTwoVectors(dir, want);
  RotateJointMs(s, joint, Quaterniond::Identity().slerp(fraction, full), pose);
}

Vector3d SightOrigin(const GazeRig& rig, const FramePose& pose) {
  return PointOnJoint(pose, rig.line_of_sight.head, rig.line_of_sight.origin_ls);
}

Vector3d SightDirection(const GazeRig& rig, const FramePose& pose) {
  return pose.rotations_ms[rig.line_of_sight.head] * rig.line_of_sight.forward_ls;
}

// Names and roles disagree (or no name says head): the mapped head, forward = left x up, the
// origin at the mapped eyes' midpoint (else the head).
Status LineOfSightFromRoles(const Skeleton& skeleton, const BoneMap& map, const std::vector<Vector3d>& heads,
                            const std::vector<Quaterniond>& rest, GazeRig* rig) {
  const int head = map[Role::kHead];
  if (head < 0) return Status::Invalid("gaze needs the 'head' role mapped on the target (or a line of sight)");
  Vector3d lateral = Vector3d::Zero();
  for (auto pr : {std::make_pair(Role::kLeftUpperArm, Role::kRightUpperArm),
                  std::make_pair(Role::kLeftThigh, Role::kRightThigh)}) {
    if (lateral.norm() < 1e-6 && map[pr.first] >= 0 && map[pr.second] >= 0)
      lateral = heads[map[pr.first]] - heads[map[pr.second]];
  }
  lateral.z() = 0.0;
  if (lateral.norm() < 1e-6)
    return Status::Invalid("gaze: cannot find the target's forward axis; give a line of sight");
  rig->line_of_sight.head = head;
  rig->line_of_sight.eyes.clear();
  Vector3d origin = Vector3d::Zero();
  int n = 0;
  for (int e : rig->eyes) {
    if (e >= 0) {
      origin += heads[e];
      ++n;
    }
  }
  const Vector3d forward_ms = lateral.normalized().cross(Vector3d::UnitZ());
  rig->line_of_sight.origin_ls = n > 0 ? Vector3d(rest[head].conjugate() * (origin / n - heads[head]))
                                       : EstimatedEyeOrigin(skeleton, head, Vector3d::UnitZ(), forward_ms);
  rig->line_of_sight.forward_ls = rest[head].conjugate() * forward_ms;
  return Status::Ok();
}

}  // namespace

Result<GazeRig> MakeGazeRig(const Skeleton& skeleton, const BoneMap& map, const LineOfSight& given) {
  if (Status st = map.Validate(skeleton); !st.ok()) return st;
  GazeRig rig;
  rig.neck = map[Role::kNeck];
  rig.eyes[0] = map[Role::kLeftEye];
  rig.eyes[1] = map[Role::kRightEye];
  std::vector<Vector3d> heads;
  std::vector<Quaterniond> rest;
  RestPose(skeleton, &heads, &rest);
  if (given.head >= 0) {
    if (given.head >= skeleton.num_joints() || !given.origin_ls.allFinite() || !given.forward_ls.allFinite() ||
        given.forward_ls.norm() < 1e-9) {
      return Status::Invalid("line of sight: head joint, origin or forward is not usable");
    }
    rig.line_of_sight = given;
    rig.line_of_sight.forward_ls.normalize();
  } else {
    Result<LineOfSight> los = FindLineOfSight(skeleton);
    const int head = map[Role::kHead];
    if (los.ok() && (head < 0 || los.value.head == head)) {
      rig.line_of_sight = los.value;
    } else if (Status st = LineOfSightFromRoles(skeleton, map, heads, rest, &rig); !st.ok()) {
      return st;
    }
  }
  const int h = rig.line_of_sight.head;
  rig.forward_ms = rest[h] * rig.line_of_sight.forward_ls;
  for (int k = 0; k < 2; ++k) {
    if (rig.eyes[k] >= 0) rig.eye_forward_ls[k] = rest[rig.eyes[k]].conjugate() * rig.forward_ms;
  }
  return rig;
}

double GazeErrorDeg(const GazeRig& rig, const FramePose& pose, const Vector3d& point_ms) {
  auto angle = [](const Vector3d& a, const Vector3d& b) { return std::atan2(a.cross(b).norm(), a.dot(b)) * kRadToDeg; };
  double worst = angle(SightDirection(rig, pose), point_ms - SightOrigin(rig, pose));
  for (int k = 0; k < 2; ++k) {
    const int e = rig.eyes[k];
    if (e >= 0)
      worst = std::max(worst, angle(pose.rotations_ms[e] * rig.eye_forward_ls[k], point_ms - pose.positions_ms[e]));
  }
  return worst;
}

void SolveGaze(const GazeModel& model, const Vector3d& point, FramePose* pose) {
  const Skeleton& s = model.target;
  const GazeRig& rig = model.rig;
  const double neck_share = model.neck_share;
  if (rig.neck >= 0 && neck_share > 0.0) {
    TurnToward(s, rig.neck, SightOrigin(rig, *pose), SightDirection(rig, *pose), point, neck_share, pose);
  }
  // The head takes the rest; repeated because turning the head moves the eye midpoint (each
  // pass shrinks the miss by about origin offset / distance to the point).
  for (int pass = 0; pass < 40; ++pass) {
    const Vector3d dir = SightDirection(rig, *pose), to = point - SightOrigin(rig, *pose);
    if (std::atan2(dir.cross(to).norm(), dir.dot(to)) < 1e-10) break;
    TurnToward(s, rig.line_of_sight.head, SightOrigin(rig, *pose), dir, point, 1.0, pose);
  }
  for (int k = 0; k < 2; ++k) {
    const int e = rig.eyes[k];
    if (e < 0) continue;
    TurnToward(s, e, pose->positions_ms[e], pose->rotations_ms[e] * rig.eye_forward_ls[k], point, 1.0, pose);
  }
}

Status SolveGazeGoals(const GazeModel& model, const std::vector<GazeGoal>& gaze, GazeData data) {
  Motion* motion = data.motion;
  ChainKeys* keys = data.keys;
  FramePose* pose = data.pose;
  std::map<int, Vector3d> gaze_at;
  for (size_t i = 0; i < gaze.size(); ++i) {
    if (gaze_at.count(gaze[i].frame))
      data.warnings->push_back("gaze " + std::to_string(i) + ": a second gaze point at the same frame wins");
    gaze_at[gaze[i].frame] = gaze[i].point_ms;
  }
  for (const auto& [f, point] : gaze_at) {
    LoadFrame(*motion, f, pose, model.target);
    SolveGaze(model, point, pose);
    AddKey(keys, f, pose->rotations.data());
  }
  return InterpolateChain(*keys, model.source, model.mode, motion, data.scratch);
}

}  // namespace mimic
