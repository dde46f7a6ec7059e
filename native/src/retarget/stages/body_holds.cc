#include "stages/body_holds.h"

#include <algorithm>
#include <cmath>

#include "mimic/rig/kinematics.h"

namespace mimic {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

const Role kPointRoles[kBodyPointCount] = {Role::kLeftHand, Role::kRightHand, Role::kLeftShin, Role::kRightShin};

bool IsKnee(int k) { return k >= 2; }

// One hold at one frame, as a set the root shift must land in: the shift x keeps the hold
// when inner <= |x - center| <= radius (a ball: inner < 0; a shell: a knee within its
// tolerance of its thigh's length from the hip).
struct HoldSet {
  Vector3d center;
  double radius = 0.0;
  double inner = -1.0;
};

double Violation(const HoldSet& s, const Vector3d& x) {
  const double n = (x - s.center).norm();
  return std::max({0.0, n - s.radius, s.inner - n});
}

// The smallest shift in every set: Gauss-Newton on the linearised sets, each step the
// minimum-norm point of the active bounds (a ball's outer bound its shift leaves or touches, a
// shell's inner one likewise), a bound dropped again where its multiplier has the wrong sign;
// damped, so nearly dependent bounds (both knees) stay well posed. Returns the largest
// violation left.
double SmallestShift(const std::vector<HoldSet>& sets, Vector3d* x) {
  x->setZero();
  if (sets.empty()) return 0.0;
  const int n = static_cast<int>(sets.size());
  struct Bound {
    int set;
    bool outer;
  };
  std::vector<Bound> active;
  for (int iter = 0; iter < 40; ++iter) {
    active.clear();
    for (int i = 0; i < n; ++i) {
      const double len = (*x - sets[i].center).norm();
      if (len >= sets[i].radius - 1e-9)
        active.push_back({i, true});
      else if (len <= sets[i].inner + 1e-9)
        active.push_back({i, false});
    }
    if (active.empty()) break;
    Vector3d y = Vector3d::Zero();
    while (!active.empty()) {
      const int k = static_cast<int>(active.size());
      Eigen::MatrixXd N(k, 3);
      Eigen::VectorXd b(k);
      for (int r = 0; r < k; ++r) {
        const HoldSet& s = sets[active[r].set];
        const Vector3d d = *x - s.center;
        const double len = d.norm();
        const Vector3d dir = len > 1e-12 ? Vector3d(d / len) : Vector3d::UnitZ();
        N.row(r) = dir.transpose();
        b(r) = (active[r].outer ? s.radius : s.inner) - len + dir.dot(*x);
      }
      const Eigen::MatrixXd gram = N * N.transpose() + 1e-6 * Eigen::MatrixXd::Identity(k, k);
      const Eigen::VectorXd lambda = gram.ldlt().solve(b);
      y = N.transpose() * lambda;
      // An outer bound pulls inwards (lambda <= 0), an inner one outwards (>= 0); else inactive.
      int wrong = -1;
      double most = 1e-12;
      for (int r = 0; r < k; ++r) {
        const double pull = active[r].outer ? lambda(r) : -lambda(r);
        if (pull > most) {
          most = pull;
          wrong = r;
        }
      }
      if (wrong < 0) break;
      active.erase(active.begin() + wrong);
      if (active.empty()) y.setZero();
    }
    const bool done = (y - *x).norm() < 1e-10;
    *x = y;
    if (done) break;
  }
  double worst = 0.0;
  for (const HoldSet& s : sets) worst = std::max(worst, Violation(s, *x));
  return worst;
}

// The trunk's turn: a rotation vector r (model space) spread over the spine joints (parent
// first), joint j turning by share[j] * r about its head, so the hips stay and the legs with
// them. Every share turns about the same axis, so the chest ends turned by r itself.
struct Trunk {
  std::vector<int> joints;
  std::vector<double> share;  // sums to 1
  double cost_m = 0.0;        // what a radian of turn costs against a metre of shift
  double length_m = 0.0;      // the first spine joint's head to the shoulders' midpoint, rest
};

// Where `point` (a joint below the spine's top, or any other) goes when the trunk turns by r
// from the pose whose spine heads are `heads` (Trunk::joints' model-space heads).
Vector3d Turned(const Trunk& trunk, const std::vector<Vector3d>& heads, const std::vector<char>& above,
                const Vector3d& r, Vector3d point) {
  const double angle = r.norm();
  if (angle < 1e-15) return point;
  const Vector3d axis = r / angle;
  Vector3d pivots[8];
  const int n = std::min<int>(static_cast<int>(trunk.joints.size()), 8);
  for (int j = 0; j < n; ++j) pivots[j] = heads[j];
  for (int j = 0; j < n; ++j) {
    if (!above[j]) continue;
    const Eigen::AngleAxisd turn(trunk.share[j] * angle, axis);
    for (int k = j + 1; k < n; ++k) pivots[k] = pivots[j] + turn * (pivots[k] - pivots[j]);
    point = pivots[j] + turn * (point - pivots[j]);
  }
  return point;
}

// One hold of a frame for the joint problem: the limb's top joint `anchor` must end within
// [inner, radius] of `end` (HoldSet's bounds), `above[j]` whether trunk joint j moves it.
struct TrunkHold {
  Vector3d anchor, end;
  double radius = 0.0, inner = -1.0;
  std::vector<char> above;
};

using Vector6d = Eigen::Matrix<double, 6, 1>;

// min q' W q subject to G q <= h (rows of G: 6 wide), W = diag(1 / inv_w): a dual active set:
// from q = 0 the most violated row is added, each time the minimum-norm point of the active rows
// as equalities taken and a row whose multiplier pulls the wrong way dropped, until no row is
// violated. Damped, so nearly dependent rows (both knees) stay well posed.
Vector6d SmallestInHalfSpaces(const std::vector<Vector6d>& g, const std::vector<double>& h, const Vector6d& inv_w) {
  const int m = static_cast<int>(g.size());
  std::vector<int> active;
  Vector6d q = Vector6d::Zero();
  for (int step = 0; step < 4 * m + 8; ++step) {
    int add = -1;
    double most = 1e-12;
    for (int i = 0; i < m; ++i) {
      if (std::find(active.begin(), active.end(), i) != active.end()) continue;
      const double over = g[i].dot(q) - h[i];
      if (over > most) {
        most = over;
        add = i;
      }
    }
    if (add < 0) break;
    active.push_back(add);
    while (!active.empty()) {
      const int k = static_cast<int>(active.size());
      Eigen::MatrixXd a(k, 6);
      Eigen::VectorXd b(k);
      for (int r = 0; r < k; ++r) {
        a.row(r) = g[active[r]].transpose();
        b(r) = h[active[r]];
      }
      const Eigen::MatrixXd gram = a * inv_w.asDiagonal() * a.transpose() + 1e-9 * Eigen::MatrixXd::Identity(k, k);
      const Eigen::VectorXd lambda = gram.ldlt().solve(b);
      q = inv_w.asDiagonal() * (a.transpose() * lambda);
      // A row g q <= h holds the change back (lambda <= 0); one with lambda > 0 is not binding.
      int wrong = -1;
      double pull = 1e-12;
      for (int r = 0; r < k; ++r) {
        if (lambda(r) > pull) {
          pull = lambda(r);
          wrong = r;
        }
      }
      if (wrong < 0) break;
      active.erase(active.begin() + wrong);
      if (active.empty()) q.setZero();
    }
  }
  return q;
}

// The smallest body change q = (shift, turn) that keeps every hold, in the metric
// |shift|^2 + (cost_m |turn|)^2: Gauss-Newton, each step the smallest change in the holds'
// bounds linearised at the last (the turn's columns by finite differences of Turned). Returns
// the largest violation left.
double SmallestChange(const Trunk& trunk, const std::vector<Vector3d>& heads, const std::vector<TrunkHold>& holds,
                      Vector3d* x, Vector3d* r) {
  x->setZero();
  r->setZero();
  const int n = static_cast<int>(holds.size());
  if (n == 0) return 0.0;
  Vector6d inv_w;
  inv_w << 1, 1, 1, Vector3d::Constant(1.0 / (trunk.cost_m * trunk.cost_m));
  auto evaluate = [&](const Vector3d& xs, const Vector3d& rs, int i) {
    return Vector3d(Turned(trunk, heads, holds[i].above, rs, holds[i].anchor) + xs - holds[i].end);
  };
  std::vector<Vector6d> g;
  std::vector<double> h;
  Vector6d q = Vector6d::Zero();
  for (int iter = 0; iter < 40; ++iter) {
    g.clear();
    h.clear();
    for (int i = 0; i < n; ++i) {
      const Vector3d d = evaluate(*x, *r, i);
      const double len = d.norm();
      const Vector3d dir = len > 1e-12 ? Vector3d(d / len) : Vector3d::UnitZ();
      Vector6d row;
      row.head<3>() = dir;
      for (int c = 0; c < 3; ++c) {
        constexpr double kStep = 1e-6;
        Vector3d rs = *r;
        rs(c) += kStep;
        row(3 + c) = dir.dot(evaluate(*x, rs, i) - d) / kStep;
      }
      // |d| ~ len + row (q' - q): at most the radius, at least the inner bound.
      g.push_back(row);
      h.push_back(holds[i].radius - len + row.dot(q));
      if (holds[i].inner > 0.0) {
        g.push_back(-row);
        h.push_back(len - holds[i].inner - row.dot(q));
      }
    }
    const Vector6d y = SmallestInHalfSpaces(g, h, inv_w);
    const bool done = (y - q).norm() < 1e-10;
    q = y;
    *x = q.head<3>();
    *r = q.tail<3>();
    if (done) break;
  }
  double worst = 0.0;
  for (int i = 0; i < n; ++i) {
    const double len = evaluate(*x, *r, i).norm();
    worst = std::max({worst, len - holds[i].radius, holds[i].inner - len});
  }
  return worst;
}

// The chain joints a knee goal turns: the thigh and its ancestors within the leg chain.
std::vector<DlsJoint> KneeDls(const Skeleton& tgt, const ChainDecomposition& chains, int shin) {
  std::vector<DlsJoint> out;
  const int chain = chains.chain_of_joint[shin];
  for (int p = tgt.parents[shin]; p > 0 && out.size() < 2 && chains.chain_of_joint[p] == chain; p = tgt.parents[p]) {
    out.push_back({p, 3.2, 1.0});
  }
  return out;
}

// Smooth per-frame shifts: a normalised Gaussian window of +-w frames (sigma w / 2), the
// clip's ends held. (No max filter first, as the feet's scalar lowering has: neighbouring
// frames' shifts point different ways, and the largest of them overshoots the others.)
void Smooth(const std::vector<Vector3d>& need, int w, std::vector<Vector3d>* out) {
  const int nf = static_cast<int>(need.size());
  if (w <= 0) {
    *out = need;
    return;
  }
  out->assign(nf, Vector3d::Zero());
  const double sigma = 0.5 * w;
  std::vector<double> window(2 * w + 1);
  double weight = 0.0;
  for (int k = -w; k <= w; ++k) weight += window[k + w] = std::exp(-0.5 * k * k / (sigma * sigma));
  for (int f = 0; f < nf; ++f) {
    Vector3d sum = Vector3d::Zero();
    for (int k = -w; k <= w; ++k) sum += window[k + w] * need[std::clamp(f + k, 0, nf - 1)];
    (*out)[f] = sum / weight;
  }
}

// The trunk of `model`'s target: its spine joints, each's share of a turn as much as the
// source's mapped joint bends over the clip (its mean turn from rest; equal shares where the
// source's spine never bends or is not mapped), and the cost of a turn (Trunk::cost_m).
// A turn gives no spine joint more than this (the spine assist's default limit, per joint).
constexpr double kTurnLimitRad = 0.35;

Trunk MakeTrunk(const BodyModel& model, const std::vector<Vector3d>& heads) {
  Trunk trunk;
  const Skeleton& tgt = model.target;
  const BoneMap& tmap = model.target_map;
  const int shoulders[2] = {tmap[Role::kLeftUpperArm], tmap[Role::kRightUpperArm]};
  trunk.joints = model.chains.joints[static_cast<int>(ChainKind::kSpine)];
  if (trunk.joints.empty() || trunk.joints.size() > 8 || shoulders[0] < 0 || shoulders[1] < 0) {
    trunk.joints.clear();
    return trunk;
  }
  const Motion& src = model.source_motion;
  double sum = 0.0;
  for (int j : trunk.joints) {
    double bend = 0.0;
    for (int r = 0; r < kRoleCount; ++r) {
      const Role role = static_cast<Role>(r);
      const int s = model.source_map[role];
      if (tmap[role] != j || s < 0) continue;
      for (int f = 0; f < src.num_frames; ++f) bend += Eigen::AngleAxisd(src.rotation(f, s)).angle();
      bend /= std::max(1, src.num_frames);
      break;
    }
    trunk.share.push_back(bend);
    sum += bend;
  }
  for (double& s : trunk.share) s = sum > 1e-9 ? s / sum : 1.0 / static_cast<double>(trunk.joints.size());
  // The change's cost is the mean squared move of the body's joints (rest pose): a shift moves
  // each by |x|, a turn by r each joint above the trunk's first at its distance d from it, so
  // a radian costs sqrt(sum d^2 / joints) metres of shift.
  double moved = 0.0;
  for (int j = 0; j < tgt.num_joints(); ++j) {
    if (tgt.IsAncestorOrSelf(trunk.joints[0], j)) moved += (heads[j] - heads[trunk.joints[0]]).squaredNorm();
  }
  trunk.cost_m = std::sqrt(moved / tgt.num_joints());
  trunk.length_m = (0.5 * (heads[shoulders[0]] + heads[shoulders[1]]) - heads[trunk.joints[0]]).norm();
  if (!(trunk.cost_m > 1e-6 && trunk.length_m > 1e-6)) trunk.joints.clear();
  return trunk;
}

bool TurnWithin(const Trunk& trunk, const Vector3d& r) {
  double most = 0.0;
  for (double s : trunk.share) most = std::max(most, s);
  return most * r.norm() <= kTurnLimitRad;
}

// Turns frame f's trunk by r (model space; Trunk's spread) in `motion`.
void TurnTrunk(const Skeleton& tgt, const Trunk& trunk, int f, const Vector3d& r, FramePose* pose, Motion* motion) {
  LoadFrameJoints(*motion, f, pose, tgt, JointsWithAncestors(tgt, trunk.joints));
  const double angle = r.norm();
  const Vector3d axis = r / angle;
  for (size_t j = 0; j < trunk.joints.size(); ++j) {
    const int joint = trunk.joints[j];
    RotateJointMs(tgt, joint, Quaterniond(Eigen::AngleAxisd(trunk.share[j] * angle, axis)), pose);
    motion->rotations[static_cast<size_t>(f) * tgt.num_joints() + joint] = pose->rotations[joint];
  }
}

}  // namespace

const char* BodyPointName(int k) {
  static const char* names[kBodyPointCount] = {"left_hand", "right_hand", "left_knee", "right_knee"};
  return k >= 0 && k < kBodyPointCount ? names[k] : "?";
}

Status ValidateBodyHoldSettings(const BodyHoldSettings& s) {
  if (Status st = ValidateFloorContactOptions(s.contact); !st.ok()) return st;
  if (!(s.max_extension > 0.5 && s.max_extension <= 1.0) || !(s.ease_s >= 0.0) || !(s.max_shift_m >= 0.0) ||
      !(s.knee_tolerance_m > 0.0) || !std::isfinite(s.ease_s + s.max_shift_m + s.knee_tolerance_m)) {
    return Status::Invalid(
        "body hold settings out of range (max_extension in (0.5, 1], ease >= 0 s, max shift >= 0 m, "
        "knee tolerance > 0 m)");
  }
  return Status::Ok();
}

Status PrepareBodyContacts(const BodyModel& model, BodyContactInput* in, BodyContactReport* report) {
  const Skeleton& src = model.source;
  const BoneMap& smap = model.source_map;
  const Motion& src_motion = model.source_motion;
  const BoneMap& tmap = model.target_map;
  const double source_floor_m = model.source_floor_m, target_floor_m = model.target_floor_m, scale = model.scale;
  const BodyHoldSettings& settings = model.settings;
  *in = BodyContactInput();
  in->target = &model.target;
  in->source_floor_m = source_floor_m;
  in->target_floor_m = target_floor_m;
  in->scale = scale;
  std::vector<int> joints;
  for (int k = 0; k < kBodyPointCount; ++k) {
    in->source_joint[k] = smap[kPointRoles[k]];
    in->point_joint[k] = tmap[kPointRoles[k]];
    if (in->source_joint[k] < 0 || in->point_joint[k] < 0) return Status::Ok();  // not measured
    joints.push_back(in->source_joint[k]);
  }
  PoseTrack track;
  if (Status st = ForwardKinematicsSubsetUnchecked(src, src_motion, joints, &track); !st.ok()) return st;
  const int nf = src_motion.num_frames;
  for (int k = 0; k < kBodyPointCount; ++k) {
    in->source_tracks[k].resize(nf);
    for (int f = 0; f < nf; ++f) in->source_tracks[k][f] = track.position(f, in->source_joint[k]);
    if (Status st = DetectFloorContacts(in->source_tracks[k].data(), nf, src_motion.fps, source_floor_m,
                                        settings.contact, &report->contacts[k]);
        !st.ok()) {
      return st;
    }
  }
  report->measured = true;
  return Status::Ok();
}

Status MakeBodyContactGoals(const BodyModel& model, const BodyContactInput& in, const Motion& motion, BodyData data) {
  const Skeleton& tgt = model.target;
  const BoneMap& tmap = model.target_map;
  const ChainDecomposition& chains = model.chains;
  const int caller_goals = data.caller_goals;
  FramePose* pose = data.pose;
  std::vector<PlannedGoal>* plan = data.plan;
  BodyContactReport* report = data.report;
  if (!report->measured) return Status::Ok();
  std::vector<PlannedGoal> added;
  for (int k = 0; k < kBodyPointCount; ++k) {
    const int joint = in.point_joint[k];
    const std::vector<int> reads = JointsWithAncestors(tgt, {joint});
    for (const ContactInterval& c : report->contacts[k]) {
      // Where the mapped point first touches, horizontally; the source's height above its floor
      // per frame (its own change followed, scaled).
      LoadFrameJoints(motion, c.start, pose, tgt, reads);
      const Vector3d touch = pose->positions_ms[joint];
      PlannedGoal pg;
      if (IsKnee(k)) {
        pg.chain_dls = KneeDls(tgt, chains, joint);
        if (pg.chain_dls.empty()) continue;
        pg.solver = GoalSolver::kChain;
        pg.limb.chain = static_cast<ChainKind>(chains.chain_of_joint[joint]);
      } else {
        pg.limb = LimbOf(tgt, tmap, joint);
        if (pg.limb.upper < 0) continue;
        pg.solver = GoalSolver::kLimb;
      }
      // A caller's goal on this limb over these frames wins.
      bool taken = false;
      for (int i = 0; i < caller_goals && !taken; ++i) {
        const PlannedGoal& o = (*plan)[i];
        taken = o.limb.chain == pg.limb.chain && o.solver != GoalSolver::kNone && o.goal.first() <= c.end &&
                c.start <= o.goal.last();
      }
      if (taken) continue;
      pg.goal.effector = joint;
      for (int f = c.start; f <= c.end; ++f) {
        pg.goal.frame = pg.goal.hold_start = pg.goal.hold_end = f;
        pg.goal.location_ms = touch;
        pg.goal.location_ms.z() = in.target_floor_m + in.scale * (in.source_tracks[k][f].z() - in.source_floor_m);
        added.push_back(pg);
      }
    }
  }
  // Planted-foot goals on a leg whose knee is held stay: the knee's goal is solved first at a
  // frame (retarget.cc orders it so), the foot's two-bone solve then keeps the knee's swivel.
  report->goals = static_cast<int>(added.size());
  for (PlannedGoal& a : added) plan->push_back(std::move(a));
  return Status::Ok();
}

Status HoldWithBody(const BodyModel& model, const std::vector<PlannedGoal>& plan, Motion* motion, BodyData data) {
  const Skeleton& tgt = model.target;
  const BoneMap& tmap = model.target_map;
  const BodyHoldSettings& settings = model.settings;
  FramePose* pose = data.pose;
  BodyContactReport* report = data.report;
  const int nf = motion->num_frames, nt = tgt.num_joints();
  std::vector<Vector3d> heads;
  std::vector<Quaterniond> rests;
  RestPose(tgt, &heads, &rests);
  const int knees[2] = {tmap[Role::kLeftShin], tmap[Role::kRightShin]};
  // The holds: absolute goals on arms and legs (limb solves) and knee contacts (chain solves).
  std::vector<int> holds;
  std::vector<std::vector<int>> at(nf);
  for (size_t i = 0; i < plan.size(); ++i) {
    const PlannedGoal& pg = plan[i];
    if (pg.goal.kind != GoalLocationKind::kAbsolute) continue;
    const bool knee = pg.solver == GoalSolver::kChain &&
                      (pg.goal.effector == knees[0] || pg.goal.effector == knees[1]) &&
                      tgt.parents[pg.goal.effector] >= 0;
    if (pg.solver != GoalSolver::kLimb && !knee) continue;
    for (int f = pg.goal.first(); f <= pg.goal.last(); ++f) at[f].push_back(static_cast<int>(i));
  }
  if (std::all_of(at.begin(), at.end(), [](const std::vector<int>& a) { return a.empty(); })) return Status::Ok();
  const Trunk trunk = MakeTrunk(model, heads);
  GoalReads reads;
  const Quaterniond to_local = tgt.rest_rotations_ls[0].conjugate();
  const int w = std::max(0, static_cast<int>(std::lround(settings.ease_s * motion->fps)));
  std::vector<Vector3d> total(nf, Vector3d::Zero()), need(nf), spread;
  std::vector<Vector3d> total_turn(nf, Vector3d::Zero()), turn_need(nf), turn_spread;
  std::vector<Quaterniond> turned(nf, Quaterniond::Identity());
  std::vector<HoldSet> sets;
  std::vector<TrunkHold> trunk_holds;
  std::vector<Vector3d> spine_heads(trunk.joints.size());
  std::vector<char> unreachable(nf, 0), turning(nf, 0);
  constexpr int kRounds = 10;
  constexpr double kLastStepM = 0.015;  // at most this per frame, at a hold's ends
  // Rounds: each frame's smallest change on the motion as changed so far (the first round's
  // tells where none keeps every hold), smoothed, applied; the smoothing leaves part of a
  // short need for the next round. A frame's change is the root's shift where a shift alone
  // keeps every hold of it (SmallestShift), else the shift and the trunk's turn together
  // (SmallestChange).
  // Round -1 only tells the frames apart: where a shift keeps every hold, where only a shift
  // and turn do (and, the ease window about those, where the turn eases in and out: there the
  // change is always SmallestChange's), and where nothing does.
  for (int round = -1; round < kRounds; ++round) {
    if (round == 0) {
      std::vector<char> near(nf, 0);
      for (int f = 0; f < nf; ++f) {
        if (!turning[f]) continue;
        for (int k = std::max(0, f - w); k <= std::min(nf - 1, f + w); ++k) near[k] = 1;
      }
      turning = near;
    }
    double worst = 0.0;
    for (int f = 0; f < nf; ++f) {
      need[f].setZero();
      turn_need[f].setZero();
      if (at[f].empty()) continue;
      LoadFrameJoints(*motion, f, pose, tgt, JointsRead(tgt, plan, at[f], &reads));
      sets.clear();
      trunk_holds.clear();
      bool turns = false;  // a hold's limb hangs from the trunk
      for (int gi : at[f]) {
        const PlannedGoal& pg = plan[gi];
        HoldSet s;
        int anchor;
        Vector3d end;
        if (pg.solver == GoalSolver::kLimb) {
          const Limb& l = pg.limb;
          const IkTarget t = LimbTarget(pg, *pose);
          end = t.position_ms - (t.has_orientation ? t.orientation_ms : pose->rotations_ms[l.end]) * t.offset_ls;
          const double full = LimbReach(l, heads);
          const double mapped = (pose->positions_ms[l.end] - pose->positions_ms[l.upper]).norm();
          s.radius = std::min(std::max(settings.max_extension * full, mapped), 0.999 * full);
          anchor = l.upper;
        } else {
          anchor = tgt.parents[pg.goal.effector];
          s.radius = (heads[pg.goal.effector] - heads[anchor]).norm();
          end = pg.goal.location_ms;
          s.inner = s.radius - settings.knee_tolerance_m;
        }
        s.center = end - pose->positions_ms[anchor];
        sets.push_back(s);
        TrunkHold h;
        h.anchor = pose->positions_ms[anchor];
        h.end = end;
        h.radius = s.radius;
        h.inner = s.inner;
        h.above.resize(trunk.joints.size());
        for (size_t j = 0; j < trunk.joints.size(); ++j) {
          h.above[j] = tgt.IsAncestorOrSelf(trunk.joints[j], anchor);
          turns |= h.above[j] != 0;
        }
        trunk_holds.push_back(std::move(h));
      }
      Vector3d x, r = Vector3d::Zero();
      double left = SmallestShift(sets, &x);
      if ((round < 0 ? left > 1e-4 : turning[f] != 0) && turns) {
        // Every trunk joint an anchor hangs from is an ancestor of a loaded joint: its head is read.
        for (size_t j = 0; j < trunk.joints.size(); ++j) spine_heads[j] = pose->positions_ms[trunk.joints[j]];
        Vector3d xt, rt;
        const double left_turned = SmallestChange(trunk, spine_heads, trunk_holds, &xt, &rt);
        if ((turning[f] ? left_turned <= std::max(left, 1e-4) : left_turned < left) &&
            (round >= 0 || TurnWithin(trunk, rt))) {
          left = left_turned;
          x = xt;
          r = rt;
          if (round < 0) turning[f] = 1;
        }
      }
      // Where no change keeps every hold of the moment, none is made: the limbs do what they can.
      if (round < 0) {
        unreachable[f] = left > 1e-4;
        continue;
      }
      need[f] = unreachable[f] ? Vector3d::Zero() : x;
      turn_need[f] = unreachable[f] ? Vector3d::Zero() : r;
      worst = std::max({worst, x.norm(), trunk.cost_m * r.norm()});
    }
    if (round < 0) continue;
    if (worst < 1e-5) break;
    // The last round closes what the smoothing left, frame by frame, where that is little.
    if (round + 1 < kRounds) {
      Smooth(need, w, &spread);
      Smooth(turn_need, w, &turn_spread);
    } else {
      spread = need;
      turn_spread = turn_need;
      for (int f = 0; f < nf; ++f) {
        if (spread[f].norm() + trunk.length_m * turn_spread[f].norm() > kLastStepM) {
          spread[f].setZero();
          turn_spread[f].setZero();
        }
      }
    }
    for (int f = 0; f < nf; ++f) {
      Vector3d next = total[f] + spread[f];
      if (next.norm() > settings.max_shift_m) next *= settings.max_shift_m / next.norm();
      motion->translations[static_cast<size_t>(f) * nt] += to_local * (next - total[f]);
      total[f] = next;
      const Vector3d turn = turn_spread[f];
      if (turn.squaredNorm() < 1e-24 || !TurnWithin(trunk, total_turn[f] + turn)) continue;
      TurnTrunk(tgt, trunk, f, turn, pose, motion);
      total_turn[f] += turn;
      turned[f] = (Quaterniond(Eigen::AngleAxisd(turn.norm(), turn.normalized())) * turned[f]).normalized();
    }
  }
  for (int f = 0; f < nf; ++f) {
    report->root_shift_m = std::max(report->root_shift_m, total[f].norm());
    report->shifted_frames += total[f].norm() > 1e-4;
    const double angle = Eigen::AngleAxisd(turned[f]).angle();
    report->trunk_turn_rad = std::max(report->trunk_turn_rad, angle);
    report->turned_frames += angle > 1e-4;
    report->unreachable_frames += unreachable[f];
  }
  return Status::Ok();
}

Status MeasureBodyContacts(const BodyContactInput& in, const std::vector<PlannedGoal>& plan, const Motion& result,
                           BodyContactReport* report) {
  if (!report->measured) return Status::Ok();
  const Skeleton& tgt = *in.target;
  std::vector<int> joints;
  for (int k = 0; k < kBodyPointCount; ++k) joints.push_back(in.point_joint[k]);
  PoseTrack track;
  if (Status st = ForwardKinematicsSubsetUnchecked(tgt, result, joints, &track); !st.ok()) return st;
  for (int k = 0; k < kBodyPointCount; ++k) {
    report->error_m[k] = report->height_error_m[k] = report->travel_m[k] = report->source_travel_m[k] = 0.0;
    for (const ContactInterval& c : report->contacts[k]) {
      const Vector3d t0 = track.position(c.start, in.point_joint[k]);
      const Vector3d s0 = in.source_tracks[k][c.start];
      for (int f = c.start; f <= c.end; ++f) {
        const Vector3d t = track.position(f, in.point_joint[k]);
        const Vector3d& s = in.source_tracks[k][f];
        report->height_error_m[k] = std::max(
            report->height_error_m[k], std::abs((t.z() - in.target_floor_m) - in.scale * (s.z() - in.source_floor_m)));
        report->travel_m[k] = std::max(report->travel_m[k], (t - t0).head<2>().norm());
        report->source_travel_m[k] = std::max(report->source_travel_m[k], (s - s0).head<2>().norm());
      }
    }
  }
  for (const PlannedGoal& pg : plan) {  // the contact goals (one per frame)
    for (int k = 0; k < kBodyPointCount; ++k) {
      if (pg.goal.effector != in.point_joint[k]) continue;
      const int f = pg.goal.frame;
      report->error_m[k] =
          std::max(report->error_m[k], (track.position(f, in.point_joint[k]) - pg.goal.location_ms).norm());
    }
  }
  return Status::Ok();
}

}  // namespace mimic
