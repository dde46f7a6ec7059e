// The feet stage's planted goals (foot_plant.h): each contact's stance goals, the corrections
// they make, a foot held by one point lifting the other clear, the toes bending.
#include "stages/foot_goals.h"

#include <algorithm>
#include <cmath>
#include <iterator>

#include "mimic/base/parallel.h"

namespace mimic {
namespace foot_plant_detail {

// A state that lasts
// only a few frames inside a stance (a toe that stays down one frame after the heel lifts)
// keeps the state before it: switching the planted point for so short a time only makes the
// knee jump.
std::vector<int> ContactStates(const PlantInput& in, const FootReport& report, int side, int nf) {
  std::vector<int> state(nf, 0);
  for (int k = 0; k < 2; ++k) {
    if (k == 1 && in.feet[side].toe < 0) continue;
    for (const ContactInterval& c : report.contacts[2 * side + k]) {
      for (int f = c.start; f <= c.end; ++f) state[f] |= 1 << k;
    }
  }
  for (int s = 0, last_state = 0; s < nf;) {
    int e = s;
    while (e + 1 < nf && state[e + 1] == state[s]) ++e;
    if (state[s] != 0 && last_state != 0 && e - s + 1 < in.min_segment) {
      for (int f = s; f <= e; ++f) state[f] = last_state;
    }
    last_state = state[s];
    s = e + 1;
  }
  return state;
}

Status SolvePlant(const PlantInput& in, const PlannedGoal& pg, const Vector3d& pole, FramePose* pose) {
  const Limb& l = in.legs[pg.side];
  TwoBoneOptions tb;
  tb.fallback_pole_ms = pole;
  IkReport rep;
  return SolveTwoBone(*in.target, {l.upper, l.lower, l.end}, LimbTarget(pg, *pose), tb, pose, &rep);
}

// The correction a planted goal makes: solved on its frame's pose.
Status FootGoals::CorrectionAt(const PlannedGoal& pg, Correction* out) {
  const FootPoints& fp = in.feet[side];
  const Vector3d mapped = MappedPoint(pg.goal.frame, 0);
  const Quaterniond mapped_turn = mapped_frames[0][pg.goal.frame];
  Load(pg.goal.frame);
  if (Status st = SolvePlant(in, pg, pole, pose); !st.ok()) return st;
  out->offset = PointOnJoint(*pose, fp.foot, fp.heel_offset_ls) - mapped;
  out->turn = (pose->rotations_ms[fp.foot] * mapped_turn.conjugate()).normalized();
  return Status::Ok();
}

// A foot held by one point (goals[first_goal..], one per frame s..e): where its other point
// moves as fast as a skating step below the skate height (a heel swivelling about the held
// toe), the foot pitches about the held point to lift it clear, as a swing is lifted
// (FootClearance, within LiftRates' bounds); from nothing where the segment begins, back to
// nothing where that point comes down next. No toe bone: nothing to do.
void FootGoals::ClearFreePoint(int s, int e, size_t first_goal) {
  if (in.feet[side].toe < 0) return;
  const int held_k = (state[s] & 2) != 0 ? 1 : 0, free_k = 1 - held_k;
  const bool pin_end = e + 1 < nf() && (state[e + 1] & (1 << free_k)) != 0;
  // The frame before the segment (and the one after it, when the free point comes down there)
  // is where the lift is pinned to zero; it borrows the segment's nearest goal for its points.
  const int a = std::max(0, s - 1), b = pin_end ? e + 1 : e, n = b - a + 1;
  std::vector<Vector3d> free_p(n), heel(n), held_p(n);
  std::vector<Quaterniond> turned(n);
  for (int f = a; f <= b; ++f) {
    const int g = std::clamp(f, s, e), i = f - a;
    const EffectorGoal& goal = (*goals)[first_goal + static_cast<size_t>(g - s)].goal;
    const Quaterniond turn = goal.orientation_ms * mapped_frames[held_k][g].conjugate();
    held_p[i] = goal.location_ms;
    free_p[i] = goal.location_ms + turn * (MappedPoint(g, free_k) - MappedPoint(g, held_k));
    heel[i] = free_k == 0 ? free_p[i] : held_p[i];
    turned[i] = (turn * mapped_frames[0][g]).normalized();
  }
  std::vector<double> lo, hi, lift;
  LiftRates(a, heel, turned, &lo, &hi);
  FootClearance(in, free_p, free_p, std::move(lo), std::move(hi), s > 0 ? 0 : -1, pin_end ? n - 1 : n, &lift);
  for (int f = s; f <= e; ++f) {
    const int i = f - a;
    if (lift[i] < 1e-5) continue;
    // Rotating v (held to free point) by phi about the horizontal axis across it raises the
    // free point to A cos(phi) + B sin(phi), A = v.z, B the across component's height gain.
    const Vector3d v = free_p[i] - held_p[i];
    const Vector3d across = Vector3d::UnitZ().cross(v);
    if (across.norm() < 1e-6) continue;
    Vector3d axis = across.normalized();
    if (axis.cross(v).z() < 0.0) axis = -axis;
    const double A = v.z(), B = axis.cross(v).z(), R = std::hypot(A, B);
    const double phi = std::atan2(B, A) - std::acos(std::min(A + lift[i], 0.999 * R) / R);
    EffectorGoal& goal = (*goals)[first_goal + static_cast<size_t>(f - s)].goal;
    goal.orientation_ms = (Quaterniond(Eigen::AngleAxisd(phi, axis)) * goal.orientation_ms).normalized();
  }
}

// Where a stance is planted, relative to the mapped foot at its touchdown (horizontal,
// metres): the mean over the stance of how far the mapped foot has slid since (the point that
// is down, the heel while it is), so the stance sits in the middle of the mapped foot's
// slide and the correction left to either swing is about half of it.
Vector3d FootGoals::Centring(int s, int stance_end) {
  Vector3d slid = Vector3d::Zero(), sum = Vector3d::Zero();
  for (int f = s + 1; f <= stance_end; ++f) {
    const int k = (state[f] & 1) != 0 ? 0 : 1;
    Vector3d step = MappedPoint(f, k) - MappedPoint(f - 1, k);
    step.z() = 0.0;
    slid += step;
    sum += slid;
  }
  return sum / (stance_end - s + 1);
}

// The segment [s, e] of constant contact state: one goal per frame.
Status FootGoals::Stance(int s, int e, const Vector3d& centring) {
  const FootPoints& fp = in.feet[side];
  const int st = state[s];
  const bool heel_down = (st & 1) != 0, toe_down = (st & 2) != 0;
  Load(s);
  // Continue from where the previous segment's solve left the foot, so nothing jumps.
  if (prev) {
    if (Status status = SolvePlant(in, *prev, pole, pose); !status.ok()) return status;
  }
  const bool first = !prev.has_value();
  const Vector3d heel_p = PointOnJoint(*pose, fp.foot, fp.heel_offset_ls);
  const Vector3d toe_p = fp.toe >= 0 ? PointOnJoint(*pose, fp.toe, fp.toe_offset_ls) : heel_p;
  // A point comes down at the height above the target's floor that the source's point has
  // above its own (scaled; each sole point's rest height is the sole's on both rigs), where
  // the mapped foot touches when the stance starts, else where the previous segment's solve
  // left it (nothing jumps along the floor). The height is the source's, not the pose's: a
  // foot coming down about its heel has its ball one frame's turn up in the frame before,
  // a third of a centimetre at 120 fps but 1-2 cm at 30 fps, and the ball would be held there.
  auto on_floor = [&](const Vector3d& p, int k) {
    const std::vector<Vector3d>& src = in.source->tracks[2 * side + (k == 1 && fp.toe >= 0 ? 1 : 0)];
    const Vector3d q(p.x(), p.y(), in.floor_m + in.scale * std::max(0.0, src[s].z() - in.source_floor_m));
    return first ? Vector3d(q + centring) : q;
  };
  // An anchor lasts while its point stays down: a heel that lifts while the foot pivots on
  // the toe lands again where the pivot put it, not where it first stood.
  if (!heel_down) heel_set = false;
  if (!toe_down) toe_set = false;
  if (heel_down && !heel_set) heel_anchor = on_floor(heel_p, 0), heel_since = s;
  if (toe_down && !toe_set) toe_anchor = on_floor(toe_p, 1), toe_since = s;
  heel_set = heel_down;
  toe_set = toe_down;
  // The held points follow only the source's own height change since each came down, scaled
  // to the target (a heel rising inside the contact rises on the target too); counted from the
  // segment's start instead, a point would keep the source's last frame's step before it
  // (1.3 cm at 30 fps, a heel settling as the ball comes down).
  // Following the source's horizontal residual too (tried) copies its skating.
  const std::vector<Vector3d>& heel_src = in.source->tracks[2 * side];
  const std::vector<Vector3d>& toe_src = in.source->tracks[2 * side + 1];
  auto held = [&](int f, int k) {
    const std::vector<Vector3d>& src = k == 1 ? toe_src : heel_src;
    const int since = k == 1 ? toe_since : heel_since;
    Vector3d p = (k == 1 ? toe_anchor : heel_anchor) + in.scale * Vector3d(0.0, 0.0, src[f].z() - src[since].z());
    p.z() = std::max(p.z(), in.floor_m);
    return p;
  };
  const size_t first_goal = goals->size();
  for (int f = s; f <= e; ++f) {
    if (st == 3) {
      // Both down: the foot turns (minimally) so that its heel-to-toe line runs from one held
      // point to the other; what the toe's bend leaves of their distance moves the higher of
      // the two (the foot pivots on the point that bears: a rising heel about the toe).
      PlannedGoal pg = Goal(f, 0, held(f, 0));
      const Vector3d heel_to_toe = MappedPoint(f, 1) - MappedPoint(f, 0);
      const Vector3d wanted = held(f, 1) - held(f, 0);
      const Quaterniond turn = Quaterniond::FromTwoVectors(heel_to_toe, wanted);
      const double heel_share = Smoothstep(std::clamp(0.5 + (held(f, 0).z() - held(f, 1).z()) / kPivotBand, 0.0, 1.0));
      pg.goal.location_ms += heel_share * (wanted.norm() - heel_to_toe.norm()) * wanted.normalized();
      Orient(turn, &pg);
      turn_exit = turn;
      turn_frames_left = in.release_frames;
      goals->push_back(std::move(pg));
    } else {
      Push(Goal(f, toe_down ? 1 : 0, held(f, toe_down ? 1 : 0)));
    }
  }
  if (st != 3) ClearFreePoint(s, e, first_goal);
  prev = goals->back();
  return Status::Ok();
}

// BendToes' turn of a toe tip `tip` about the horizontal axis across it through `pivot` (model
// space) at frame f: the source's tip height above its floor (less its rest height), scaled,
// while that is at most half `band`, blending back to where the tip is by `band`, and never
// below the target's floor (plus the tip's rest height). The tip's height after a turn phi is
// A cos(phi) + B sin(phi) above the pivot (ClearFreePoint's rule); the smaller turn wins.
// False: nothing to turn.
bool TipTurn(const PlantInput& in, const FootPoints& fp, int side, int f, double band, const Vector3d& pivot,
             const Vector3d& tip, double* phi, Vector3d* axis) {
  const double src_h = in.source->tips[side][f].z() - in.source_floor_m - in.source->tip_rest_m[side];
  const double w = src_h <= 0.5 * band ? 1.0 : src_h >= band ? 0.0 : Smoothstep((band - src_h) / (0.5 * band));
  const double rest_z = in.floor_m + fp.tip_rest_m;
  const double want = std::max(rest_z, tip.z() + w * (rest_z + in.scale * std::max(0.0, src_h) - tip.z()));
  if (std::abs(want - tip.z()) < 1e-5) return false;
  const Vector3d v = tip - pivot;
  const Vector3d across = Vector3d::UnitZ().cross(v);
  if (across.norm() < 1e-6) return false;
  *axis = across.normalized();
  const double A = v.z(), B = axis->cross(v).z(), R = std::hypot(A, B);
  if (!(R > 1e-6)) return false;
  const double base = std::atan2(B, A), d = std::acos(std::clamp((want - pivot.z()) / R, -0.999, 0.999));
  auto wrap = [](double a) { return std::remainder(a, 2.0 * kPi); };
  *phi = std::abs(wrap(base + d)) < std::abs(wrap(base - d)) ? wrap(base + d) : wrap(base - d);
  return true;
}

}  // namespace foot_plant_detail

using namespace foot_plant_detail;  // NOLINT: the stage's own parts

Status LegTrack(const PlantInput& in, const Motion& motion, PoseTrack* track) {
  std::vector<int> joints = in.leg_joints[0];
  joints.insert(joints.end(), in.leg_joints[1].begin(), in.leg_joints[1].end());
  return ForwardKinematicsSubsetUnchecked(*in.target, motion, joints, track);
}

namespace {

// One foot's planted goals (MakePlantGoals), appended to `goals`.
Status FootPlantGoals(const PlantInput& in, const PlantRound& round, const PoseTrack& legs, int side, FramePose* pose,
                      std::vector<PlannedGoal>* goals) {
  const Motion& motion = round.motion;
  const int nf = motion.num_frames;
  const std::vector<int> state = ContactStates(in, round.report, side, nf);
  FootGoals foot(in, motion, legs, round.lowered, state, side, round.pole_ms, pose, goals);
  // Each stance's goals (touchdown, the stance, lift-off), then the swings between them.
  std::vector<std::vector<PlannedGoal>> stances;
  for (int s = 0; s < nf;) {
    if (state[s] == 0) {
      foot.heel_set = foot.toe_set = false;
      foot.prev.reset();
      foot.turn_frames_left = 0;
      ++s;
      continue;
    }
    int e = s;
    while (e + 1 < nf && state[e + 1] == state[s]) ++e;
    int stance_end = e;
    while (stance_end + 1 < nf && state[stance_end + 1] != 0) ++stance_end;
    if (!foot.prev) {
      stances.emplace_back();
      foot.goals = &stances.back();
    }
    const Vector3d centring = foot.prev ? Vector3d::Zero() : foot.Centring(s, stance_end);
    if (Status st = foot.Stance(s, e, centring); !st.ok()) return st;
    s = e + 1;
  }
  foot.goals = goals;
  FootGoals::Correction before;  // the clip's first frame: none
  int last = -1;
  for (const std::vector<PlannedGoal>& stance : stances) {
    FootGoals::Correction first;
    if (Status st = foot.CorrectionAt(stance.front(), &first); !st.ok()) return st;
    foot.Swing(last, before, stance.front().goal.frame, first);
    goals->insert(goals->end(), stance.begin(), stance.end());
    last = stance.back().goal.frame;
    if (Status st = foot.CorrectionAt(stance.back(), &before); !st.ok()) return st;
  }
  foot.Swing(last, before, nf, FootGoals::Correction());
  return Status::Ok();
}

}  // namespace

Status MakePlantGoals(const PlantInput& in, const PlantRound& round, FramePose* pose, std::vector<PlannedGoal>* goals) {
  PoseTrack own_legs;
  if (!round.legs) {
    if (Status st = LegTrack(in, round.motion, &own_legs); !st.ok()) return st;
  }
  const PoseTrack& legs = round.legs ? *round.legs : own_legs;
  // The feet are independent (each reads the motion and writes its own goals and pose): one
  // core each; the left foot's goals first, as a serial pass makes them. The right foot uses
  // the caller's pose, as the serial pass left it last.
  FramePose left_pose = *pose;
  std::vector<PlannedGoal> side_goals[2];
  Status status[2];
  ParallelRanges(2, 1, [&](int begin, int end) {
    for (int side = begin; side < end; ++side)
      status[side] = FootPlantGoals(in, round, legs, side, side == 0 ? &left_pose : pose, &side_goals[side]);
  });
  for (int side = 0; side < 2; ++side) {
    if (!status[side].ok()) return status[side];
    goals->insert(goals->end(), std::make_move_iterator(side_goals[side].begin()),
                  std::make_move_iterator(side_goals[side].end()));
  }
  return Status::Ok();
}

void BendToes(const PlantInput& in, Motion* motion, FramePose* pose, std::vector<PlannedGoal>* goals) {
  const Skeleton& tgt = *in.target;
  const int nt = tgt.num_joints(), nf = motion->num_frames;
  const double band = in.touch_height_m;  // the source's tip at most half this above its rest height: followed fully
  std::vector<char> done(2 * static_cast<size_t>(nf), 0);
  for (PlannedGoal& pg : *goals) {
    const int side = pg.side, f = pg.goal.frame;
    const FootPoints& fp = in.feet[side];
    const std::vector<Vector3d>& src_tip = in.source->tips[side];
    if (!pg.planted || side < 0 || side > 1 || f < 0 || f >= nf || !fp.has_tip ||
        (fp.toe >= 0 && tgt.parents[fp.toe] != fp.foot) || static_cast<int>(src_tip.size()) != nf ||
        !pg.goal.keep_orientation || !(band > 0.0)) {
      continue;
    }
    char& once = done[2 * static_cast<size_t>(f) + side];
    if (once) continue;
    once = 1;
    if (fp.toe < 0) {
      // No toe bone: the rigid foot turns about its held heel point.
      const Quaterniond& foot_ms = pg.goal.orientation_ms;
      const Vector3d tip = pg.goal.location_ms - foot_ms * pg.goal.effector_offset_ls + foot_ms * fp.tip_ls;
      double phi = 0.0;
      Vector3d axis;
      if (!TipTurn(in, fp, side, f, band, pg.goal.location_ms, tip, &phi, &axis)) continue;
      pg.goal.orientation_ms = (Quaterniond(Eigen::AngleAxisd(phi, axis)) * foot_ms).normalized();
      continue;
    }
    LoadFrameJoints(*motion, f, pose, tgt, in.leg_joints[side]);
    // The foot's and toe's frames as the goal has them, the toe's local rotation as mapped.
    const Quaterniond rel = pose->rotations_ms[fp.foot].conjugate() * pose->rotations_ms[fp.toe];
    const Vector3d toe_in_foot =
        pose->rotations_ms[fp.foot].conjugate() * (pose->positions_ms[fp.toe] - pose->positions_ms[fp.foot]);
    const bool on_toe = pg.goal.effector == fp.toe;
    Quaterniond foot_ms, toe_ms;
    Vector3d pivot;
    if (on_toe) {
      toe_ms = pg.goal.orientation_ms;
      foot_ms = toe_ms * rel.conjugate();
      pivot = pg.goal.location_ms;  // the held ball point stays where it is held
    } else {
      foot_ms = pg.goal.orientation_ms;
      toe_ms = foot_ms * rel;
      pivot = pg.goal.location_ms - foot_ms * pg.goal.effector_offset_ls + foot_ms * toe_in_foot;  // the toe joint
    }
    const Vector3d head = on_toe ? Vector3d(pivot - toe_ms * fp.toe_offset_ls) : pivot;
    const Vector3d tip = head + toe_ms * fp.tip_ls;
    double phi = 0.0;
    Vector3d axis;
    if (!TipTurn(in, fp, side, f, band, pivot, tip, &phi, &axis)) continue;
    const Quaterniond bent = (Quaterniond(Eigen::AngleAxisd(phi, axis)) * toe_ms).normalized();
    motion->rotations[static_cast<size_t>(f) * nt + fp.toe] =
        (tgt.rest_rotations_ls[fp.toe].conjugate() * foot_ms.conjugate() * bent).normalized();
    if (on_toe) pg.goal.orientation_ms = bent;
  }
}

}  // namespace mimic
