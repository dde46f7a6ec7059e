#include "mimic/rig/ik.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "mimic/base/math.h"
#include "mimic/base/rotation.h"
#include "mimic/rig/kinematics.h"

namespace mimic {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

// Rotation vector (axis * angle, radians) of a unit quaternion, shortest way.
Vector3d Log(const Quaterniond& q_in) {
  Quaterniond q = q_in.w() < 0.0 ? Quaterniond(-q_in.w(), -q_in.x(), -q_in.y(), -q_in.z()) : q_in;
  const Vector3d v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;
  return v * (2.0 * std::atan2(s, q.w()) / s);
}

Quaterniond Exp(const Vector3d& r) {
  const double a = r.norm();
  if (a < 1e-12) return Quaterniond(1.0, 0.5 * r.x(), 0.5 * r.y(), 0.5 * r.z()).normalized();
  return Quaterniond(Eigen::AngleAxisd(a, r / a));
}

// The rotation taking direction a onto b; when they are opposite, about `fallback_axis`
// (Eigen's choice there is arbitrary, which would flip limbs).
Quaterniond Arc(const Vector3d& a, const Vector3d& b, const Vector3d& fallback_axis) {
  const Vector3d an = a.normalized(), bn = b.normalized();
  if (an.dot(bn) < -0.999999) {
    Vector3d axis = fallback_axis - fallback_axis.dot(an) * an;
    if (axis.norm() < 1e-9) axis = an.unitOrthogonal();
    return Quaterniond(Eigen::AngleAxisd(kPi, axis.normalized()));
  }
  return Quaterniond::FromTwoVectors(an, bn);
}

}  // namespace

void FramePose::Resize(int joints) {
  rotations.resize(joints, Quaterniond::Identity());
  translations.resize(joints, Vector3d::Zero());
  positions_ms.resize(joints);
  rotations_ms.resize(joints);
}

void FramePose::Update(const Skeleton& skeleton) {
  ForwardKinematicsFrame(skeleton, rotations.data(), translations.data(), positions_ms.data(), rotations_ms.data());
}

void FramePose::UpdateSubtree(const Skeleton& skeleton, int joint) {
  const int n = skeleton.num_joints();
  in_subtree.assign(n, 0);
  const int* parents = skeleton.parents.data();
  for (int j = joint; j < n; ++j) {  // parents come before children (Skeleton::Validate)
    if (j != joint && (parents[j] < 0 || !in_subtree[parents[j]])) continue;
    in_subtree[j] = 1;
    ForwardKinematicsJoint(skeleton, j, rotations[j], translations[j], positions_ms.data(), rotations_ms.data());
  }
}

void FramePose::UpdateJoints(const Skeleton& skeleton, const std::vector<int>& joints) {
  for (int j : joints) {
    ForwardKinematicsJoint(skeleton, j, rotations[j], translations[j], positions_ms.data(), rotations_ms.data());
  }
}

void RotateJointMs(const Skeleton& skeleton, int joint, const Quaterniond& delta_ms, FramePose* pose) {
  const int p = skeleton.parents[joint];
  const Quaterniond frame =
      p < 0 ? skeleton.rest_rotations_ls[joint] : pose->rotations_ms[p] * skeleton.rest_rotations_ls[joint];
  // new world = delta * world = frame * q'  =>  q' = frame^-1 * delta * frame * q
  const Quaterniond q = (frame.conjugate() * delta_ms * pose->rotations_ms[joint]).normalized();
  pose->rotations[joint] = SameHemisphere(q, pose->rotations[joint]);
  pose->UpdateSubtree(skeleton, joint);
}

Vector3d EffectorPoint(const FramePose& pose, const IkTarget& target) {
  return PointOnJoint(pose, target.effector, target.offset_ls);
}

void CopyFrame(const Motion& m, int f, FramePose* pose) {
  const size_t base = static_cast<size_t>(f) * m.num_joints;
  std::copy(m.rotations.begin() + base, m.rotations.begin() + base + m.num_joints, pose->rotations.begin());
  std::copy(m.translations.begin() + base, m.translations.begin() + base + m.num_joints, pose->translations.begin());
}

void LoadFrame(const Motion& m, int f, FramePose* pose, const Skeleton& s) {
  CopyFrame(m, f, pose);
  pose->Update(s);
}

void LoadFrameJoints(const Motion& m, int f, FramePose* pose, const Skeleton& s, const std::vector<int>& joints) {
  CopyFrame(m, f, pose);
  pose->UpdateJoints(s, joints);
}

Status SolveTwoBone(const Skeleton& skeleton, const TwoBoneChain& chain, const IkTarget& target,
                    const TwoBoneOptions& options, FramePose* pose, IkReport* report) {
  const int n = skeleton.num_joints();
  for (int j : {chain.upper, chain.lower, chain.effector_joint}) {
    if (j < 0 || j >= n)
      return Status::Invalid("two-bone chain joint " + std::to_string(j) + " is not in the skeleton");
  }
  if (target.effector != chain.effector_joint)
    return Status::Invalid("two-bone target effector is not the chain's end joint");
  if (chain.upper == chain.lower || chain.lower == chain.effector_joint ||
      !skeleton.IsAncestorOrSelf(chain.upper, chain.lower) ||
      !skeleton.IsAncestorOrSelf(chain.lower, chain.effector_joint)) {
    return Status::Invalid("two-bone chain '" + skeleton.names[chain.upper] + "' > '" + skeleton.names[chain.lower] +
                           "' > '" + skeleton.names[chain.effector_joint] + "' is not nested");
  }
  if (!target.position_ms.allFinite() || !target.offset_ls.allFinite() ||
      (target.has_orientation && !target.orientation_ms.coeffs().allFinite())) {
    return Status::Invalid("two-bone target has non-finite values");
  }
  if (static_cast<int>(pose->rotations.size()) != n) return Status::Invalid("pose does not match the skeleton");
  const Quaterniond orientation = target.orientation_ms.normalized();
  int it = 0;
  for (; it < options.max_iterations; ++it) {
    const Vector3d a = pose->positions_ms[chain.upper];
    const Vector3d b = pose->positions_ms[chain.lower];
    // Without an orientation the sensor point rides rigidly on the forearm (the hand keeps its
    // local rotation), so the "lower bone" ends at the point itself and one pass is exact.
    // With one, the wrist must go where the held hand puts the point.
    const Vector3d c = target.has_orientation ? pose->positions_ms[chain.effector_joint] : EffectorPoint(*pose, target);
    const Vector3d wrist =
        target.has_orientation ? Vector3d(target.position_ms - orientation * target.offset_ls) : target.position_ms;
    const double l1 = (b - a).norm(), l2 = (c - b).norm();
    if (l1 < 1e-9 || l2 < 1e-9) return Status::Invalid("two-bone chain has a zero-length bone");
    Vector3d to = wrist - a;
    double d = to.norm();
    if (d < 1e-9) {
      to = c - a;  // target on the shoulder: fold along the current direction
      d = std::max(to.norm(), 1e-9);
    }
    const Vector3d u = to / d;
    const double dc = std::clamp(d, std::abs(l1 - l2) + 1e-9, l1 + l2);
    // Swivel from the pose we start from; the fallback only tips a (nearly) straight limb.
    Vector3d fb = options.fallback_pole_ms - options.fallback_pole_ms.dot(u) * u;
    if (fb.norm() < 1e-9) fb = u.unitOrthogonal();
    Vector3d pole = (b - a) - (b - a).dot(u) * u + 1e-3 * l1 * fb.normalized();
    const Vector3d v = pole.normalized();
    const double cos_a = std::clamp((l1 * l1 + dc * dc - l2 * l2) / (2.0 * l1 * dc), -1.0, 1.0);
    const double sin_a = std::sqrt(std::max(0.0, 1.0 - cos_a * cos_a));
    const Vector3d elbow = a + l1 * (cos_a * u + sin_a * v);
    RotateJointMs(skeleton, chain.upper, Arc(b - a, elbow - a, v.cross(u)), pose);
    const Vector3d b2 = pose->positions_ms[chain.lower];
    const Vector3d c2 =
        target.has_orientation ? pose->positions_ms[chain.effector_joint] : EffectorPoint(*pose, target);
    RotateJointMs(skeleton, chain.lower, Arc(c2 - b2, (a + dc * u) - b2, v.cross(u)), pose);
    if (target.has_orientation) {
      RotateJointMs(skeleton, chain.effector_joint, orientation * pose->rotations_ms[chain.effector_joint].conjugate(),
                    pose);
    }
    const double err = (EffectorPoint(*pose, target) - target.position_ms).norm();
    if (err <= options.tolerance_m * 0.01 || !target.has_orientation) {
      ++it;
      break;
    }
  }
  report->iterations = it;
  report->remaining_m = (EffectorPoint(*pose, target) - target.position_ms).norm();
  report->reached = report->remaining_m <= options.tolerance_m;
  return Status::Ok();
}

void PointJacobian(const FramePose& pose, const std::vector<DlsJoint>& chain, const Vector3d& point_ms,
                   Eigen::MatrixXd* jacobian) {
  const int m = static_cast<int>(chain.size());
  jacobian->resize(3, 3 * m);
  for (int i = 0; i < m; ++i) {
    const Vector3d r = point_ms - pose.positions_ms[chain[i].joint];
    for (int k = 0; k < 3; ++k) jacobian->col(3 * i + k) = Vector3d::Unit(k).cross(r);
  }
}

Status SolveDls(const Skeleton& skeleton, const std::vector<DlsJoint>& chain, const IkTarget& target,
                const DlsOptions& options, FramePose* pose, IkReport* report, DlsScratch* scratch) {
  const int n = skeleton.num_joints();
  if (target.effector < 0 || target.effector >= n) return Status::Invalid("DLS effector is not in the skeleton");
  if (chain.empty()) return Status::Invalid("DLS chain is empty");
  for (const DlsJoint& dj : chain) {
    if (dj.joint < 0 || dj.joint >= n)
      return Status::Invalid("DLS chain joint " + std::to_string(dj.joint) + " is not in the skeleton");
    if (!skeleton.IsAncestorOrSelf(dj.joint, target.effector)) {
      return Status::Invalid("DLS chain joint '" + skeleton.names[dj.joint] + "' does not move effector '" +
                             skeleton.names[target.effector] + "'");
    }
    if (!(dj.stiffness > 0.0) || !(dj.max_deviation_rad >= 0.0))
      return Status::Invalid("DLS joint limits must be >= 0 and stiffness > 0");
  }
  if (!target.position_ms.allFinite() || !target.offset_ls.allFinite())
    return Status::Invalid("DLS target has non-finite values");
  if (static_cast<int>(pose->rotations.size()) != n) return Status::Invalid("pose does not match the skeleton");
  const int m = static_cast<int>(chain.size());
  DlsScratch& s = *scratch;
  s.jacobian.resize(3, 3 * m);
  s.normal.resize(3 * m, 3 * m);
  s.rhs.resize(3 * m);
  s.step.resize(3 * m);
  s.start.resize(m);
  s.best.resize(m);
  for (int i = 0; i < m; ++i) s.start[i] = pose->rotations[chain[i].joint];
  s.best = s.start;
  double best_err = (EffectorPoint(*pose, target) - target.position_ms).norm();
  const double lambda2 = options.damping * options.damping;
  const double mu2 = options.bias_weight * options.bias_weight;
  int it = 0, stalled = 0;
  for (; it < options.max_iterations && best_err > options.tolerance_m; ++it) {
    const Vector3d e = EffectorPoint(*pose, target);
    const Vector3d err = target.position_ms - e;
    s.normal.setZero();
    PointJacobian(*pose, chain, e, &s.jacobian);
    s.normal.noalias() = s.jacobian.transpose() * s.jacobian;
    s.rhs.noalias() = s.jacobian.transpose() * err;
    // The pull toward the starting pose fades as the target is approached, so it shapes the
    // solution without leaving a residual error at it.
    const double bias2 = mu2 * std::min(1.0, err.norm() / 0.01);
    for (int i = 0; i < m; ++i) {
      const int j = chain[i].joint;
      const int p = skeleton.parents[j];
      const Quaterniond frame =
          p < 0 ? skeleton.rest_rotations_ls[j] : pose->rotations_ms[p] * skeleton.rest_rotations_ls[j];
      // Bias in model-space axes: the turn that would bring joint j back to its start.
      const Vector3d back = frame * Log(s.start[i] * pose->rotations[j].conjugate());
      const double k = chain[i].stiffness;
      for (int a = 0; a < 3; ++a) {
        s.normal(3 * i + a, 3 * i + a) += (lambda2 + bias2) * k * k;
        s.rhs(3 * i + a) += bias2 * k * k * back[a];
      }
    }
    s.step = s.normal.ldlt().solve(s.rhs);
    if (!s.step.allFinite()) break;
    // Convert all increments with the frames they were linearised at, then apply.
    for (int i = 0; i < m; ++i) {
      const int j = chain[i].joint;
      Vector3d w = s.step.segment<3>(3 * i);
      const double a = w.norm();
      if (a > options.max_step_rad) w *= options.max_step_rad / a;
      const int p = skeleton.parents[j];
      const Quaterniond frame =
          p < 0 ? skeleton.rest_rotations_ls[j] : pose->rotations_ms[p] * skeleton.rest_rotations_ls[j];
      Quaterniond q = (frame.conjugate() * Exp(w) * frame * pose->rotations[j]).normalized();
      // Limit: deviation from the starting pose.
      Vector3d dev = Log(s.start[i].conjugate() * q);
      if (dev.norm() > chain[i].max_deviation_rad) {
        dev *= chain[i].max_deviation_rad / dev.norm();
        q = (s.start[i] * Exp(dev)).normalized();
      }
      pose->rotations[j] = SameHemisphere(q, s.start[i]);
    }
    pose->Update(skeleton);
    const double e2 = (EffectorPoint(*pose, target) - target.position_ms).norm();
    // Stalled (limits reached, target out of reach): a few iterations without a micron of
    // progress end the solve.
    stalled = e2 > best_err - 1e-6 ? stalled + 1 : 0;
    if (e2 < best_err - 1e-9) {
      best_err = e2;
      for (int i = 0; i < m; ++i) s.best[i] = pose->rotations[chain[i].joint];
    } else if (e2 > best_err * 1.5 + 1e-6) {
      break;  // diverging (limits fighting the target): keep the best pose seen
    }
    if (stalled >= 3) break;
  }
  for (int i = 0; i < m; ++i) pose->rotations[chain[i].joint] = s.best[i];
  pose->Update(skeleton);
  report->iterations = it;
  report->remaining_m = (EffectorPoint(*pose, target) - target.position_ms).norm();
  report->reached = report->remaining_m <= options.tolerance_m;
  return Status::Ok();
}

}  // namespace mimic
