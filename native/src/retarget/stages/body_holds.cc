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
  GoalReads reads;
  const Quaterniond to_local = tgt.rest_rotations_ls[0].conjugate();
  const int w = std::max(0, static_cast<int>(std::lround(settings.ease_s * motion->fps)));
  std::vector<Vector3d> total(nf, Vector3d::Zero()), need(nf), spread;
  std::vector<HoldSet> sets;
  std::vector<char> unreachable(nf, 0);
  constexpr int kRounds = 10;
  constexpr double kLastStepM = 0.015;  // at most this per frame, at a hold's ends
  // Rounds: each frame's smallest shift on the motion as shifted so far (the first round's
  // tells where no shift keeps every hold), smoothed, applied; the smoothing leaves part of a
  // short need for the next round.
  for (int round = 0; round < kRounds; ++round) {
    double worst = 0.0;
    for (int f = 0; f < nf; ++f) {
      need[f].setZero();
      if (at[f].empty()) continue;
      LoadFrameJoints(*motion, f, pose, tgt, JointsRead(tgt, plan, at[f], &reads));
      sets.clear();
      for (int gi : at[f]) {
        const PlannedGoal& pg = plan[gi];
        HoldSet s;
        if (pg.solver == GoalSolver::kLimb) {
          const Limb& l = pg.limb;
          const IkTarget t = LimbTarget(pg, *pose);
          const Vector3d end =
              t.position_ms - (t.has_orientation ? t.orientation_ms : pose->rotations_ms[l.end]) * t.offset_ls;
          const double full = LimbReach(l, heads);
          const double mapped = (pose->positions_ms[l.end] - pose->positions_ms[l.upper]).norm();
          s.radius = std::min(std::max(settings.max_extension * full, mapped), 0.999 * full);
          s.center = end - pose->positions_ms[l.upper];
        } else {
          const int thigh = tgt.parents[pg.goal.effector];
          s.radius = (heads[pg.goal.effector] - heads[thigh]).norm();
          s.center = pg.goal.location_ms - pose->positions_ms[thigh];
          s.inner = s.radius - settings.knee_tolerance_m;
        }
        sets.push_back(s);
      }
      Vector3d x;
      const double left = SmallestShift(sets, &x);
      // Where no shift keeps every hold of the moment, none is made: the limbs do what they can.
      if (round == 0) unreachable[f] = left > 1e-4;
      need[f] = unreachable[f] ? Vector3d::Zero() : x;
      worst = std::max(worst, x.norm());
    }
    if (worst < 1e-5) break;
    // The last round closes what the smoothing left, frame by frame, where that is little.
    if (round + 1 < kRounds) {
      Smooth(need, w, &spread);
    } else {
      spread = need;
      for (Vector3d& v : spread) {
        if (v.norm() > kLastStepM) v.setZero();
      }
    }
    for (int f = 0; f < nf; ++f) {
      Vector3d next = total[f] + spread[f];
      if (next.norm() > settings.max_shift_m) next *= settings.max_shift_m / next.norm();
      motion->translations[static_cast<size_t>(f) * nt] += to_local * (next - total[f]);
      total[f] = next;
    }
  }
  for (int f = 0; f < nf; ++f) {
    report->root_shift_m = std::max(report->root_shift_m, total[f].norm());
    report->shifted_frames += total[f].norm() > 1e-4;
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
