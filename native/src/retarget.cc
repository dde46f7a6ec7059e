#include "mimic/retarget.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "mimic/rotation.h"

namespace mimic {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

constexpr double kRadToDeg = 57.29577951308232;

bool Finite(const Quaterniond& q) { return q.coeffs().allFinite() && q.squaredNorm() > 1e-12; }

std::string GoalName(int i) { return "goal " + std::to_string(i); }

bool IsAncestorOrSelf(const Skeleton& s, int a, int j) {
  for (int p = j; p >= 0; p = s.parents[p]) {
    if (p == a) return true;
  }
  return false;
}

// The limb a goal's effector belongs to: the nearest hand / foot role at or above it.
struct Limb {
  ChainKind chain = ChainKind::kRoot;
  int upper = -1, lower = -1, end = -1, clavicle = -1;
  bool arm = false;
};

// How a goal is met: on a limb (two-bone), by moving the root (hips on a seat), or by DLS over
// the effector's own chain (a head or chest goal).
enum class Solver { kNone, kLimb, kRoot, kChain };

Limb LimbOf(const Skeleton& s, const BoneMap& map, int effector) {
  const Role ends[4] = {Role::kLeftHand, Role::kRightHand, Role::kLeftFoot, Role::kRightFoot};
  for (int k = 0; k < 4; ++k) {
    const int e = map[ends[k]];
    if (e < 0 || !IsAncestorOrSelf(s, e, effector)) continue;
    Limb l;
    l.arm = k < 2;
    l.end = e;
    if (k == 0) { l.upper = map[Role::kLeftUpperArm]; l.lower = map[Role::kLeftForearm]; l.clavicle = map[Role::kLeftClavicle]; l.chain = ChainKind::kLeftArm; }
    if (k == 1) { l.upper = map[Role::kRightUpperArm]; l.lower = map[Role::kRightForearm]; l.clavicle = map[Role::kRightClavicle]; l.chain = ChainKind::kRightArm; }
    if (k == 2) { l.upper = map[Role::kLeftThigh]; l.lower = map[Role::kLeftShin]; l.chain = ChainKind::kLeftLeg; }
    if (k == 3) { l.upper = map[Role::kRightThigh]; l.lower = map[Role::kRightShin]; l.chain = ChainKind::kRightLeg; }
    if (l.upper >= 0 && l.lower >= 0) return l;
  }
  return Limb{};
}

Status ValidateRequest(const RetargetRequest& r, const RetargetSettings& settings) {
  if (!r.source || !r.source_motion || !r.target) return Status::Invalid("retarget needs a source skeleton, its motion and a target skeleton");
  if (Status st = r.source->Validate(); !st.ok()) return Status::Invalid("source skeleton: " + st.message);
  if (Status st = r.target->Validate(); !st.ok()) return Status::Invalid("target skeleton: " + st.message);
  if (Status st = r.source_motion->Validate(*r.source); !st.ok()) return Status::Invalid("source motion: " + st.message);
  if (Status st = r.source_map.Validate(*r.source); !st.ok()) return Status::Invalid("source " + st.message);
  if (Status st = r.target_map.Validate(*r.target); !st.ok()) return Status::Invalid("target " + st.message);
  if (!(settings.reach_tolerance_m > 0.0) || !(settings.spine_limit_rad >= 0.0) || !(settings.clavicle_limit_rad >= 0.0) ||
      !(settings.neck_share >= 0.0 && settings.neck_share <= 1.0)) {
    return Status::Invalid("retarget settings out of range (tolerance > 0, limits >= 0, neck_share in [0, 1])");
  }
  if (settings.mode != InterpolationMode::kProfile && settings.mode != InterpolationMode::kWarp) {
    return Status::Invalid("unknown interpolation mode");
  }
  const int nf = r.source_motion->num_frames, nt = r.target->num_joints();
  auto bad_frame = [nf](int f) { return f < 0 || f >= nf; };
  for (size_t i = 0; i < r.goals.size(); ++i) {
    const EffectorGoal& g = r.goals[i];
    const std::string who = GoalName(static_cast<int>(i));
    if (g.effector < 0 || g.effector >= nt) return Status::Invalid(who + ": effector " + std::to_string(g.effector) + " is not a target joint");
    if (bad_frame(g.frame)) return Status::Invalid(who + ": frame " + std::to_string(g.frame) + " is outside the clip of " + std::to_string(nf) + " frames");
    if ((g.hold_start < 0) != (g.hold_end < 0)) return Status::Invalid(who + ": give both hold ends or neither");
    if (g.hold_start >= 0 && (bad_frame(g.hold_start) || bad_frame(g.hold_end) || g.hold_start > g.hold_end ||
                              g.frame < g.hold_start || g.frame > g.hold_end)) {
      return Status::Invalid(who + ": hold [" + std::to_string(g.hold_start) + ", " + std::to_string(g.hold_end) +
                             "] must lie in the clip, be ordered and contain frame " + std::to_string(g.frame));
    }
    if (!g.effector_offset_ls.allFinite() || !g.location_ms.allFinite() || !g.relative_offset_ls.allFinite()) {
      return Status::Invalid(who + ": non-finite offset or location");
    }
    if (g.kind != GoalLocationKind::kAbsolute && g.kind != GoalLocationKind::kRelative) return Status::Invalid(who + ": unknown location kind");
    if (g.kind == GoalLocationKind::kRelative && (g.relative_joint < 0 || g.relative_joint >= nt)) {
      return Status::Invalid(who + ": relative joint " + std::to_string(g.relative_joint) + " is not a target joint");
    }
    if (g.kind == GoalLocationKind::kRelative && IsAncestorOrSelf(*r.target, g.effector, g.relative_joint)) {
      return Status::Invalid(who + ": relative joint '" + r.target->names[g.relative_joint] + "' moves with the effector itself");
    }
    if (g.keep_orientation && !Finite(g.orientation_ms)) return Status::Invalid(who + ": orientation is not a rotation");
  }
  for (size_t i = 0; i < r.gaze.size(); ++i) {
    if (bad_frame(r.gaze[i].frame)) return Status::Invalid("gaze " + std::to_string(i) + ": frame " + std::to_string(r.gaze[i].frame) + " is outside the clip");
    if (!r.gaze[i].point_ms.allFinite()) return Status::Invalid("gaze " + std::to_string(i) + ": non-finite point");
  }
  for (size_t i = 0; i < r.carried.size(); ++i) {
    const CarriedObject& c = r.carried[i];
    const std::string who = "carried object " + std::to_string(i);
    if (c.effector < 0 || c.effector >= nt) return Status::Invalid(who + ": effector is not a target joint");
    if (bad_frame(c.grasp_frame)) return Status::Invalid(who + ": grasp frame outside the clip");
    if (c.release_frame != -1 && (bad_frame(c.release_frame) || c.release_frame < c.grasp_frame)) {
      return Status::Invalid(who + ": release frame must be -1 or in the clip, not before the grasp");
    }
    if (!c.offset_position_ls.allFinite() || !Finite(c.offset_rotation_ls)) return Status::Invalid(who + ": non-finite grasp offset");
  }
  return Status::Ok();
}

void LoadFrame(const Motion& m, int f, FramePose* pose, const Skeleton& s) {
  const size_t base = static_cast<size_t>(f) * m.num_joints;
  std::copy(m.rotations.begin() + base, m.rotations.begin() + base + m.num_joints, pose->rotations.begin());
  std::copy(m.translations.begin() + base, m.translations.begin() + base + m.num_joints, pose->translations.begin());
  pose->Update(s);
}

void AddKey(ChainKeys* keys, int frame, const FramePose& pose) {
  keys->frames.push_back(frame);
  for (int j : keys->joints) keys->rotations.push_back(pose.rotations[j]);
}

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
  const int h = rig.line_of_sight.head;
  return pose.positions_ms[h] + pose.rotations_ms[h] * rig.line_of_sight.origin_ls;
}

Vector3d SightDirection(const GazeRig& rig, const FramePose& pose) {
  return pose.rotations_ms[rig.line_of_sight.head] * rig.line_of_sight.forward_ls;
}

void SolveGaze(const Skeleton& s, const GazeRig& rig, const Vector3d& point, double neck_share, FramePose* pose) {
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

}  // namespace

Vector3d GoalLocation(const EffectorGoal& goal, const Vector3d* positions_ms, const Quaterniond* rotations_ms) {
  if (goal.kind == GoalLocationKind::kAbsolute) return goal.location_ms;
  return positions_ms[goal.relative_joint] + rotations_ms[goal.relative_joint] * goal.relative_offset_ls;
}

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
    } else {
      // Names and roles disagree (or no name says head): the mapped head, forward = left x up.
      if (head < 0) return Status::Invalid("gaze needs the 'head' role mapped on the target (or a line of sight)");
      Vector3d lateral = Vector3d::Zero();
      for (auto pr : {std::make_pair(Role::kLeftUpperArm, Role::kRightUpperArm), std::make_pair(Role::kLeftThigh, Role::kRightThigh)}) {
        if (lateral.norm() < 1e-6 && map[pr.first] >= 0 && map[pr.second] >= 0) lateral = heads[map[pr.first]] - heads[map[pr.second]];
      }
      lateral.z() = 0.0;
      if (lateral.norm() < 1e-6) return Status::Invalid("gaze: cannot find the target's forward axis; give a line of sight");
      rig.line_of_sight.head = head;
      rig.line_of_sight.eyes.clear();
      Vector3d origin = Vector3d::Zero();
      int n = 0;
      for (int e : rig.eyes) {
        if (e >= 0) { origin += heads[e]; ++n; }
      }
      rig.line_of_sight.origin_ls = n > 0 ? Vector3d(rest[head].conjugate() * (origin / n - heads[head])) : Vector3d::Zero();
      rig.line_of_sight.forward_ls = rest[head].conjugate() * lateral.normalized().cross(Vector3d::UnitZ());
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
    if (e >= 0) worst = std::max(worst, angle(pose.rotations_ms[e] * rig.eye_forward_ls[k], point_ms - pose.positions_ms[e]));
  }
  return worst;
}

Status Retarget(const RetargetRequest& request, const RetargetSettings& settings, RetargetResult* result,
                RetargetContext* context) {
  if (Status st = ValidateRequest(request, settings); !st.ok()) return st;
  RetargetContext local;
  RetargetContext& ctx = context ? *context : local;
  const Skeleton& src = *request.source;
  const Skeleton& tgt = *request.target;
  const Motion& src_motion = *request.source_motion;
  const BoneMap& tmap = request.target_map;
  const int nf = src_motion.num_frames, nt = tgt.num_joints();
  RetargetResult& out = *result;
  out.warnings.clear();

  // 1. Transfer.
  if (Status st = PrepareTransfer(src, request.source_map, tgt, tmap, settings.transfer, &ctx.setup); !st.ok()) return st;
  out.warnings = ctx.setup.warnings;
  // Inputs were validated above; the setup was made for these rigs.
  TransferMotionUnchecked(ctx.setup, src, src_motion, tgt, &out.motion, &ctx.transfer);
  if (settings.keep_mapped) {
    out.mapped = out.motion;
  } else {
    out.mapped = Motion();
  }
  Result<ChainDecomposition> chains = DecomposeChains(tgt, tmap);
  if (!chains.ok()) return chains.status;
  out.chains = std::move(chains.value);

  auto chain_keys = [&](ChainKind kind) {
    ChainKeys k;
    k.joints = out.chains.joints[static_cast<int>(kind)];
    for (int j : k.joints) {
      if (ctx.setup.source_of_target[j] >= 0) k.source_joints.push_back(ctx.setup.source_of_target[j]);
    }
    return k;
  };

  ctx.pose.Resize(nt);
  FramePose& pose = ctx.pose;
  const size_t ng = request.goals.size();
  out.goals.assign(ng, GoalReport());

  for (int f = 0; f < nf && out.warnings.size() < 64; ++f) {
    bool moved = false;
    for (int j = 1; j < src.num_joints(); ++j) moved |= src_motion.translation(f, j).squaredNorm() > 1e-12;
    if (moved) {
      out.warnings.push_back("source animates translations of joints other than the root; they are not transferred");
      break;
    }
  }

  // Frames with goals, in order, and which goals are active there (root goals apart: they are
  // met first, by moving the root).
  std::map<int, std::vector<int>> goals_at, root_goals_at;
  std::vector<Limb> limbs(ng);
  std::vector<Solver> solver(ng, Solver::kNone);
  std::vector<std::vector<DlsJoint>> chain_dls(ng);
  for (size_t i = 0; i < ng; ++i) {
    const EffectorGoal& g = request.goals[i];
    limbs[i] = LimbOf(tgt, tmap, g.effector);
    if (limbs[i].upper >= 0) {
      solver[i] = Solver::kLimb;
    } else if (g.effector == 0) {
      solver[i] = Solver::kRoot;
    } else {
      // Up to four ancestors within the effector's own chain, so other chains' keys stand.
      const int chain = out.chains.chain_of_joint[g.effector];
      for (int p = tgt.parents[g.effector]; p > 0 && chain_dls[i].size() < 4 && out.chains.chain_of_joint[p] == chain; p = tgt.parents[p]) {
        chain_dls[i].push_back({p, settings.spine_limit_rad * 2.0, 1.0});
      }
      if (!chain_dls[i].empty()) solver[i] = Solver::kChain;
      limbs[i].chain = static_cast<ChainKind>(chain);
    }
    if (solver[i] == Solver::kNone) {
      out.warnings.push_back(GoalName(static_cast<int>(i)) + ": effector '" + tgt.names[g.effector] +
                             "' has no joint above it to move; left as mapped");
      continue;
    }
    if (g.keep_orientation && solver[i] != Solver::kLimb) {
      out.warnings.push_back(GoalName(static_cast<int>(i)) + ": orientation is kept only for hands and feet");
    }
    for (int f = g.first(); f <= g.last(); ++f) {
      (solver[i] == Solver::kRoot ? root_goals_at : goals_at)[f].push_back(static_cast<int>(i));
    }
  }
  // Absolute goals first: a relative goal may hang on a limb another goal moves (hands meeting).
  for (auto& [f, active] : goals_at) {
    std::stable_sort(active.begin(), active.end(), [&](int a, int b) {
      return request.goals[a].kind < request.goals[b].kind;
    });
  }

  std::vector<Vector3d> heads;
  std::vector<Quaterniond> rests;
  RestPose(tgt, &heads, &rests);
  Vector3d forward(0.0, -1.0, 0.0);
  if (Result<GazeRig> gr = MakeGazeRig(tgt, tmap, request.line_of_sight); gr.ok()) forward = gr.value.forward_ms;

  // The wrist (ankle) point a goal asks for, and the limb's end-effector target.
  auto make_target = [&](int gi, const FramePose& p) {
    const EffectorGoal& g = request.goals[gi];
    const Limb& l = limbs[gi];
    IkTarget t;
    t.effector = l.end;
    // Effector below the hand (a finger, CMU's "lhand"): its point in the hand's frame is
    // fixed while the arm turns.
    const Vector3d point = p.positions_ms[g.effector] + p.rotations_ms[g.effector] * g.effector_offset_ls;
    t.offset_ls = p.rotations_ms[l.end].conjugate() * (point - p.positions_ms[l.end]);
    t.position_ms = GoalLocation(g, p.positions_ms.data(), p.rotations_ms.data());
    if (g.keep_orientation) {
      t.has_orientation = true;
      t.orientation_ms = (g.orientation_ms.normalized() * (p.rotations_ms[g.effector].conjugate() * p.rotations_ms[l.end])).normalized();
    }
    return t;
  };
  auto reach_of = [&](const Limb& l) {
    return (heads[l.lower] - heads[l.upper]).norm() + (heads[l.end] - heads[l.lower]).norm();
  };

  // 1b. Root goals: the root moves (translation only) so the effector point lands on the
  // location; the offsets are blended between key frames by the source root's travelled
  // distance (the translational analogue of s_hat) and eased out beyond the first / last key.
  if (!root_goals_at.empty()) {
    std::vector<int> frames;
    std::vector<Vector3d> deltas;
    for (const auto& [f, active] : root_goals_at) {
      if (active.size() > 1) out.warnings.push_back("several root goals at frame " + std::to_string(f) + "; the last wins");
      LoadFrame(out.motion, f, &pose, tgt);
      const EffectorGoal& g = request.goals[active.back()];
      const Vector3d point = pose.positions_ms[0] + pose.rotations_ms[0] * g.effector_offset_ls;
      frames.push_back(f);
      deltas.push_back(GoalLocation(g, pose.positions_ms.data(), pose.rotations_ms.data()) - point);
    }
    std::vector<double> travel(nf, 0.0);
    for (int f = 1; f < nf; ++f) travel[f] = travel[f - 1] + (src_motion.translation(f, 0) - src_motion.translation(f - 1, 0)).norm();
    const Quaterniond to_local = tgt.rest_rotations_ls[0].conjugate();
    size_t k = 0;
    for (int f = 0; f < nf; ++f) {
      while (k + 1 < frames.size() && frames[k + 1] <= f) ++k;
      Vector3d d;
      // Beyond the keys the offset eases out over one second: a held offset would leave a
      // standing character floating or sunk.
      const double ease = src_motion.fps;
      auto smooth = [](double x) { x = std::clamp(x, 0.0, 1.0); return x * x * (3.0 - 2.0 * x); };
      if (f <= frames.front()) {
        d = deltas.front() * smooth(1.0 - (frames.front() - f) / ease);
      } else if (k + 1 >= frames.size()) {
        d = deltas.back() * smooth(1.0 - (f - frames.back()) / ease);
      } else {
        const double span = travel[frames[k + 1]] - travel[frames[k]];
        const double s_hat = span > 1e-9 ? (travel[f] - travel[frames[k]]) / span
                                         : static_cast<double>(f - frames[k]) / (frames[k + 1] - frames[k]);
        d = (1.0 - s_hat) * deltas[k] + s_hat * deltas[k + 1];
      }
      out.motion.translations[static_cast<size_t>(f) * nt] += to_local * d;
    }
  }

  // Frames each chain was keyed at by an earlier stage: later stages keep them as anchors.
  std::array<std::vector<int>, kChainCount> anchors;

  // 2. Spine pass.
  const std::vector<int>& spine_joints = out.chains.joints[static_cast<int>(ChainKind::kSpine)];
  if (settings.spine_assist && !spine_joints.empty() && !goals_at.empty()) {
    ChainKeys keys = chain_keys(ChainKind::kSpine);
    std::vector<DlsJoint> dls;
    for (int j : spine_joints) dls.push_back({j, settings.spine_limit_rad, 2.0});
    for (const auto& [f, active] : goals_at) {
      LoadFrame(out.motion, f, &pose, tgt);
      bool moved = false;
      for (int gi : active) {
        const Limb& l = limbs[gi];
        if (!l.arm) continue;
        const IkTarget t = make_target(gi, pose);
        const Vector3d wrist = t.position_ms - (t.has_orientation ? t.orientation_ms : pose.rotations_ms[l.end]) * t.offset_ls;
        const Vector3d shoulder = pose.positions_ms[l.upper];
        const double reach = reach_of(l);
        if ((wrist - shoulder).norm() <= 0.995 * reach) continue;
        // Bring the shoulder to where the arm, slightly bent, reaches the wrist target.
        IkTarget st;
        st.effector = l.upper;
        st.position_ms = wrist + (shoulder - wrist).normalized() * 0.97 * reach;
        IkReport rep;
        if (Status s = SolveDls(tgt, dls, st, DlsOptions(), &pose, &rep, &ctx.dls); !s.ok()) return s;
        moved = true;
        out.goals[gi].spine_used = true;
      }
      if (moved) AddKey(&keys, f, pose);
    }
    if (!keys.frames.empty()) {
      if (Status st = InterpolateChain(keys, src_motion, settings.mode, &out.motion, &ctx.interpolate); !st.ok()) return st;
      anchors[static_cast<int>(ChainKind::kSpine)] = keys.frames;
    }
  }

  // 3. Gaze.
  GazeRig gaze_rig;
  if (!request.gaze.empty()) {
    Result<GazeRig> gr = MakeGazeRig(tgt, tmap, request.line_of_sight);
    if (!gr.ok()) return gr.status;
    gaze_rig = gr.value;
    std::map<int, Vector3d> gaze_at;
    for (size_t i = 0; i < request.gaze.size(); ++i) {
      if (gaze_at.count(request.gaze[i].frame)) out.warnings.push_back("gaze " + std::to_string(i) + ": a second gaze point at the same frame wins");
      gaze_at[request.gaze[i].frame] = request.gaze[i].point_ms;
    }
    ChainKeys keys = chain_keys(ChainKind::kNeckHead);
    for (const auto& [f, point] : gaze_at) {
      LoadFrame(out.motion, f, &pose, tgt);
      SolveGaze(tgt, gaze_rig, point, settings.neck_share, &pose);
      AddKey(&keys, f, pose);
    }
    if (Status st = InterpolateChain(keys, src_motion, settings.mode, &out.motion, &ctx.interpolate); !st.ok()) return st;
    anchors[static_cast<int>(ChainKind::kNeckHead)] = keys.frames;
  }

  // 4. Limbs, in up to two passes, each solved and interpolated.
  // A relative goal waits for the second pass only when what it hangs on is moved by another
  // chain's goals here (a hand on the other, constrained, hand); otherwise it is solved with
  // the absolute goals, so its chain is warped once, not twice.
  std::vector<int> pass_of(ng, 0);
  {
    std::array<bool, kChainCount> driven{};
    for (size_t i = 0; i < ng; ++i) {
      if (solver[i] == Solver::kLimb || solver[i] == Solver::kChain) driven[static_cast<int>(limbs[i].chain)] = true;
    }
    for (size_t i = 0; i < ng; ++i) {
      const EffectorGoal& g = request.goals[i];
      if (g.kind != GoalLocationKind::kRelative) continue;
      for (int p = g.relative_joint; p >= 0; p = tgt.parents[p]) {
        const int c = out.chains.chain_of_joint[p];
        if (driven[c] && c != static_cast<int>(limbs[i].chain)) pass_of[i] = 1;
      }
    }
  }
  for (const int pass : {0, 1}) {
    std::array<ChainKeys, kChainCount> keys;
    for (int c = 0; c < kChainCount; ++c) keys[c] = chain_keys(static_cast<ChainKind>(c));
    TwoBoneOptions tb;
    tb.tolerance_m = settings.reach_tolerance_m * 0.1;
    for (const auto& [f, all_active] : goals_at) {
      bool any = false;
      for (int gi : all_active) any |= pass_of[gi] == pass;
      if (!any) continue;
      LoadFrame(out.motion, f, &pose, tgt);
      std::array<bool, kChainCount> touched{};
      for (int gi : all_active) {
        if (pass_of[gi] != pass) continue;
        const Limb& l = limbs[gi];
        if (solver[gi] == Solver::kChain) {
          const EffectorGoal& g = request.goals[gi];
          IkTarget t;
          t.effector = g.effector;
          t.offset_ls = g.effector_offset_ls;
          t.position_ms = GoalLocation(g, pose.positions_ms.data(), pose.rotations_ms.data());
          IkReport rep;
          if (Status s = SolveDls(tgt, chain_dls[gi], t, DlsOptions(), &pose, &rep, &ctx.dls); !s.ok()) return s;
          touched[static_cast<int>(l.chain)] = true;
          out.goals[gi].remaining_m = std::max(out.goals[gi].remaining_m, rep.remaining_m);
          continue;
        }
        if (touched[static_cast<int>(l.chain)]) {
          out.warnings.push_back(GoalName(gi) + ": another goal drives the same limb at frame " + std::to_string(f) + "; the later one wins");
        }
        touched[static_cast<int>(l.chain)] = true;
        // Knees bend forward, elbows down and back, when the mapped limb is straight.
        tb.fallback_pole_ms = l.arm ? Vector3d(-Vector3d::UnitZ() - 0.5 * forward) : forward;
        IkTarget t = make_target(gi, pose);
        IkReport rep;
        if (Status s = SolveTwoBone(tgt, {l.upper, l.lower, l.end}, t, tb, &pose, &rep); !s.ok()) return s;
        if (!rep.reached && l.arm && l.clavicle >= 0) {
          // Out of reach: let the clavicle help (limited), then finish analytically.
          std::vector<DlsJoint> dls = {{l.clavicle, settings.clavicle_limit_rad, 2.0}, {l.upper, 3.2, 1.0}, {l.lower, 3.2, 1.0}};
          IkTarget wt = make_target(gi, pose);
          if (Status s = SolveDls(tgt, dls, wt, DlsOptions(), &pose, &rep, &ctx.dls); !s.ok()) return s;
          wt = make_target(gi, pose);
          if (Status s = SolveTwoBone(tgt, {l.upper, l.lower, l.end}, wt, tb, &pose, &rep); !s.ok()) return s;
        }
        out.goals[gi].remaining_m = std::max(out.goals[gi].remaining_m, rep.remaining_m);
      }
      for (int c = 0; c < kChainCount; ++c) {
        if (touched[c]) AddKey(&keys[c], f, pose);
      }
    }
    for (int c = 0; c < kChainCount; ++c) {
      if (keys[c].frames.empty()) continue;
      if (!anchors[c].empty()) {
        // Earlier keys of this chain (gaze, spine) stay as they are: merge them in as keys.
        ChainKeys merged = chain_keys(static_cast<ChainKind>(c));
        size_t a = 0, b = 0;
        while (a < anchors[c].size() || b < keys[c].frames.size()) {
          const bool take_key = a >= anchors[c].size() || (b < keys[c].frames.size() && keys[c].frames[b] <= anchors[c][a]);
          if (take_key) {
            if (a < anchors[c].size() && anchors[c][a] == keys[c].frames[b]) ++a;
            merged.frames.push_back(keys[c].frames[b]);
            const size_t row = b * keys[c].joints.size();
            merged.rotations.insert(merged.rotations.end(), keys[c].rotations.begin() + row,
                                    keys[c].rotations.begin() + row + keys[c].joints.size());
            ++b;
          } else {
            LoadFrame(out.motion, anchors[c][a], &pose, tgt);
            AddKey(&merged, anchors[c][a], pose);
            ++a;
          }
        }
        keys[c] = std::move(merged);
      }
      if (Status st = InterpolateChain(keys[c], src_motion, settings.mode, &out.motion, &ctx.interpolate); !st.ok()) return st;
      anchors[c] = keys[c].frames;
    }
  }

  // 5. Report, through forward kinematics of the result and of the naive copy.
  ctx.positions.resize(nt);
  ctx.rotations.resize(nt);
  FramePose naive;
  naive.Resize(nt);
  auto naive_frame = [&](int f) {
    NaiveCopyFrame(ctx.setup, src, src_motion, tgt, f, naive.rotations.data(), naive.translations.data());
    naive.Update(tgt);
  };
  for (size_t i = 0; i < ng; ++i) {
    const EffectorGoal& g = request.goals[i];
    GoalReport& rep = out.goals[i];
    for (int f = g.first(); f <= g.last(); ++f) {
      LoadFrame(out.motion, f, &pose, tgt);
      const Vector3d p = pose.positions_ms[g.effector] + pose.rotations_ms[g.effector] * g.effector_offset_ls;
      rep.error_after_m = std::max(rep.error_after_m, (p - GoalLocation(g, pose.positions_ms.data(), pose.rotations_ms.data())).norm());
      naive_frame(f);
      const Vector3d q = naive.positions_ms[g.effector] + naive.rotations_ms[g.effector] * g.effector_offset_ls;
      rep.error_before_m = std::max(rep.error_before_m, (q - GoalLocation(g, naive.positions_ms.data(), naive.rotations_ms.data())).norm());
    }
    rep.reached = rep.error_after_m <= settings.reach_tolerance_m;
    if (!rep.reached && solver[i] != Solver::kNone) {
      out.warnings.push_back(GoalName(static_cast<int>(i)) + " ('" + tgt.names[g.effector] + "' at frame " + std::to_string(g.frame) +
                             "): out of reach, " + std::to_string(rep.error_after_m) + " m short");
    }
  }
  out.gaze.assign(request.gaze.size(), GazeReport());
  for (size_t i = 0; i < request.gaze.size(); ++i) {
    LoadFrame(out.motion, request.gaze[i].frame, &pose, tgt);
    out.gaze[i].error_after_deg = GazeErrorDeg(gaze_rig, pose, request.gaze[i].point_ms);
    naive_frame(request.gaze[i].frame);
    out.gaze[i].error_before_deg = GazeErrorDeg(gaze_rig, naive, request.gaze[i].point_ms);
  }
  out.carried.assign(request.carried.size(), CarriedTrack());
  if (!request.carried.empty()) {
    for (CarriedTrack& c : out.carried) {
      c.positions_ms.resize(nf);
      c.rotations_ms.resize(nf);
    }
    for (int f = 0; f < nf; ++f) {
      const size_t base = static_cast<size_t>(f) * nt;
      ForwardKinematicsFrame(tgt, &out.motion.rotations[base], &out.motion.translations[base], ctx.positions.data(), ctx.rotations.data());
      for (size_t i = 0; i < request.carried.size(); ++i) {
        const CarriedObject& o = request.carried[i];
        const int e = o.effector;
        out.carried[i].positions_ms[f] = ctx.positions[e] + ctx.rotations[e] * o.offset_position_ls;
        out.carried[i].rotations_ms[f] = (ctx.rotations[e] * o.offset_rotation_ls.normalized()).normalized();
      }
    }
    for (size_t i = 0; i < request.carried.size(); ++i) {
      const CarriedObject& o = request.carried[i];
      CarriedTrack& c = out.carried[i];
      // Waits where it will be grasped; stays where it was put down.
      for (int f = 0; f < o.grasp_frame; ++f) {
        c.positions_ms[f] = c.positions_ms[o.grasp_frame];
        c.rotations_ms[f] = c.rotations_ms[o.grasp_frame];
      }
      if (o.release_frame >= 0) {
        for (int f = o.release_frame + 1; f < nf; ++f) {
          c.positions_ms[f] = c.positions_ms[o.release_frame];
          c.rotations_ms[f] = c.rotations_ms[o.release_frame];
        }
      }
    }
  }
  return Status::Ok();
}

}  // namespace mimic
