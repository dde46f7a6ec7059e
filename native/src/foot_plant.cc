#include "mimic/foot_plant.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "mimic/bounded_steps.h"
#include "mimic/kinematics.h"
#include "mimic/math.h"

namespace mimic {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

// Heel above toe by this much (metres), the foot pivots on the toe alone; the toe above by as
// much, on the heel; in between the two share.
constexpr double kPivotBand = 0.04;

// Per-frame contact state of one foot: bit 0 heel down, bit 1 toe down. A state that lasts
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

// Two-bone solve of one planted-foot goal on `pose` (already loaded).
Status SolvePlant(const PlantInput& in, const PlannedGoal& pg, const Vector3d& pole, FramePose* pose) {
  const Limb& l = in.legs[pg.side];
  TwoBoneOptions tb;
  tb.fallback_pole_ms = pole;
  IkReport rep;
  return SolveTwoBone(*in.target, {l.upper, l.lower, l.end}, LimbTarget(pg, *pose), tb, pose, &rep);
}

// How much a swinging foot is lifted per frame (metres; `lift` sized like the tracks) so that it
// does not skate by the measure reported: where its heel or toe moves horizontally more than
// 0.8 of skate.displacement_m over a skate step (centred), it is kept kLiftMargin above
// skate.height_m; the need is widened by a max filter of kLiftSpreadS either way. The lift
// is zero at the swing's ends (`from`, `to`: the stance frames, indices into the tracks,
// possibly outside them at the clip's ends), where the foot is on the floor, and its step
// into frame i stays within [lo[i], hi[i]] (metres; FootGoals::LiftRates): the lowest such
// curve at or above the need where it may be; where it could not leave or reach the floor in
// time the foot passes lower (it skates rather than pops). A step the bounds force (lo > 0,
// hi < 0: the swing's own goals would pop the knee) lifts the foot even where it would not
// skate; forced steps are dropped when they cannot all be met.
constexpr double kLiftMargin = 0.005;   // metres
constexpr double kLiftSpreadS = 0.025;  // seconds either way: half a skate step at 20 fps, whatever the clip's rate
constexpr double kLiftSpeed = 0.5;      // metres per second: a brisk toe-off
constexpr double kEaseShare = 0.7;      // a swing's horizontal slowing at lift-off and touchdown (FootGoals::Swing)
void FootClearance(const PlantInput& in, const std::vector<Vector3d>& heel, const std::vector<Vector3d>& toe,
                   std::vector<double> lo, std::vector<double> hi, int from, int to, std::vector<double>* lift) {
  const int n = static_cast<int>(heel.size()), k = std::max(1, in.skate_step);
  lift->assign(n, 0.0);
  if (!(in.skate_displacement_m > 0.0) || !(in.touch_height_m > 0.0)) return;
  std::vector<double> need(n, 0.0);
  const int half = k / 2;
  for (int i = 0; i < n; ++i) {
    const int a = std::max(0, i - half), b = std::min(n - 1, i - half + k);
    if (b <= a) continue;
    const double moved =
        std::max((heel[b] - heel[a]).head<2>().norm(), (toe[b] - toe[a]).head<2>().norm()) * k / (b - a);
    if (moved <= 0.8 * in.skate_displacement_m) continue;
    const double low = std::min(heel[i].z(), toe[i].z()) - in.floor_m;
    need[i] = std::max(0.0, in.touch_height_m + kLiftMargin - low);
  }
  const int r = std::max(1, static_cast<int>(std::lround(kLiftSpreadS * in.fps)));  // frames either way
  std::vector<double> wide(n, 0.0);
  std::vector<char> pinned(n);
  for (int i = 0; i < n; ++i) {
    for (int j = std::max(0, i - r); j <= std::min(n - 1, i + r); ++j) wide[i] = std::max(wide[i], need[j]);
    pinned[i] = i <= from || i >= to;
  }
  if (LowestWithinSteps(wide, pinned, lo, hi, lift)) return;
  for (int i = 0; i < n; ++i) lo[i] = std::min(lo[i], 0.0), hi[i] = std::max(hi[i], 0.0);
  LowestWithinSteps(wide, pinned, lo, hi, lift);  // always holds: no step forced, zero fits
}

// One foot's goal making, carried from segment to segment of its contact states.
//
// While the source foot is in contact, the planted points do not move on the floor: the heel
// holds where it touched while the heel is down, the toe where it touched while the toe is
// down, and while both are down the foot turns (a minimal rotation from the mapped foot's) so
// that both hold. Only the source's own height change of a point is followed. Every
// correction is left to the swing (Swing): the foot's correction where it left the floor is
// blended into the one where it lands, lift-off and touchdown are slowed over the floor and a
// foot that would skate is lifted clear, as footskate cleanup does it (Kovar, Schreiner and
// Gleicher 2002). After a two-point hold the foot's turn eases back onto the mapped foot's
// over `release_frames`, pivoting on the point still down.
struct FootGoals {
  FootGoals(const PlantInput& plant, const Motion& m, const std::vector<double>& lowering,
            const std::vector<int>& states, int foot, const Vector3d& knee_pole, FramePose* scratch,
            std::vector<PlannedGoal>* out)
      : in(plant), motion(m), lowered(lowering), state(states), side(foot), pole(knee_pole), pose(scratch), goals(out) {
    // The mapped foot, read once per frame (one FK pass over the leg): its sole points and the
    // model-space frames of the foot and toe joints.
    const int n = m.num_frames;
    for (int k = 0; k < 2; ++k) {
      mapped_points[k].resize(n);
      mapped_frames[k].resize(n);
    }
    hips.resize(n);
    for (int f = 0; f < n; ++f) {
      Load(f);
      for (int k = 0; k < 2; ++k) {
        const int j = Joint(k) >= 0 ? Joint(k) : Joint(0);
        mapped_points[k][f] =
            PointOnJoint(*pose, j, Joint(k) >= 0 ? Offset(k) : Offset(0)) + Vector3d(0.0, 0.0, Lowered(f));
        mapped_frames[k][f] = pose->rotations_ms[j];
      }
      FloorTrue(f);
      const Limb& l = in.legs[side];
      hips[f] = pose->positions_ms[l.upper];
      if (f == 0) {
        thigh_m = (pose->positions_ms[l.lower] - hips[f]).norm();
        shin_m = (pose->positions_ms[l.end] - pose->positions_ms[l.lower]).norm();
      }
    }
  }
  const PlantInput& in;
  const Motion& motion;
  const std::vector<double>& lowered;  // the root lowering `motion` carries, per frame (empty: none)
  const std::vector<int>& state;
  int side;
  Vector3d pole;
  FramePose* pose;
  std::vector<PlannedGoal>* goals;
  std::vector<Vector3d>
      mapped_points[2];  // [heel | toe][frame], heights as mapped (MappedPoint); no toe bone: the heel's
  std::vector<Quaterniond> mapped_frames[2];  // [foot | toe joint][frame], model space
  std::vector<Vector3d> hips;                 // the mapped thigh joint per frame (model space)
  double thigh_m = 0.0, shin_m = 0.0;
  bool heel_set = false, toe_set = false;
  Vector3d heel_anchor = Vector3d::Zero(), toe_anchor = Vector3d::Zero();
  int heel_since = 0, toe_since = 0;  // the frames the anchors were set: their heights follow the source's since
  std::optional<PlannedGoal> prev;    // the last goal of the previous segment of this stance
  Quaterniond turn_exit = Quaterniond::Identity();  // the foot's turn when its two-point hold ended
  int turn_frames_left = 0;                         // frames of that turn's easing still to come

  // The mapped foot's lean on the floor made the source's (FootTilt, relative to each rig's
  // flat-footed rest): the foot and toe turn (minimally, about the heel point) from where the
  // mapping put them to where their "up" leans as the source's does in the foot's own heading.
  // A mapping that aligns bone directions pitches a foot of another shape (a higher ankle, a
  // longer toe) by the difference of their rest slopes: its ball or tip would stand up or dig
  // in while the source's is flat on the floor.
  void FloorTrue(int f) {
    const std::vector<Vector3d>& tilts = in.source->tilts[side];
    if (static_cast<int>(tilts.size()) != motion.num_frames) return;
    const FootPoints& fp = in.feet[side];
    const Quaterniond delta = mapped_frames[0][f] * fp.foot_rest_ms.conjugate();
    Vector3d ahead = delta * fp.forward_rest_ms;
    ahead.z() = 0.0;
    if (ahead.norm() < 1e-9) return;
    ahead.normalize();
    const Vector3d& s = tilts[f];
    const Vector3d want = s.x() * ahead + s.y() * Vector3d::UnitZ().cross(ahead) + s.z() * Vector3d::UnitZ();
    const Quaterniond c = Quaterniond::FromTwoVectors(delta * Vector3d::UnitZ(), want);
    for (int k = 0; k < 2; ++k) mapped_frames[k][f] = (c * mapped_frames[k][f]).normalized();
    mapped_points[1][f] = mapped_points[0][f] + c * (mapped_points[1][f] - mapped_points[0][f]);
  }
  int nf() const { return motion.num_frames; }
  int Joint(int k) const { return k == 1 ? in.feet[side].toe : in.feet[side].foot; }
  const Vector3d& Offset(int k) const { return k == 1 ? in.feet[side].toe_offset_ls : in.feet[side].heel_offset_ls; }
  void Load(int f) { LoadFrameJoints(motion, f, pose, *in.target, in.leg_joints[side]); }
  // The root lowering carried at frame f: whether a foot is near the floor is the mapped
  // motion's, not a consequence of planting.
  double Lowered(int f) const { return lowered.empty() ? 0.0 : lowered[f]; }
  // Mapped sole point k (0 heel, 1 toe) at frame f, at its height as mapped (before any root
  // lowering): goal heights are absolute, so lowering the root gives planted legs reach.
  const Vector3d& MappedPoint(int f, int k) const { return mapped_points[k][f]; }
  // A goal on sole point k at frame f.
  PlannedGoal Goal(int f, int k, const Vector3d& location) const {
    PlannedGoal pg;
    EffectorGoal& g = pg.goal;
    g.effector = Joint(k);
    g.effector_offset_ls = Offset(k);
    g.frame = g.hold_start = g.hold_end = f;
    g.kind = GoalLocationKind::kAbsolute;
    g.location_ms = location;
    pg.limb = in.legs[side];
    pg.solver = GoalSolver::kLimb;
    pg.planted = true;
    pg.side = side;
    return pg;
  }
  // Sets the goal's orientation: `turn` times the mapped foot's (model space). A planted foot
  // keeps the mapped foot's turn on the floor; a foot that turned with the shin instead (its
  // local rotation kept) would dig its toe in wherever the knee bends more than mapped.
  void Orient(const Quaterniond& turn, PlannedGoal* pg) {
    pg->goal.keep_orientation = true;
    pg->goal.orientation_ms =
        (turn * mapped_frames[pg->goal.effector == Joint(0) ? 0 : 1][pg->goal.frame]).normalized();
  }
  // Pushes a goal outside a two-point hold, with the mapped foot's turn; what is left of a
  // two-point hold's turn eases out.
  void Push(PlannedGoal pg) {
    Quaterniond turn = Quaterniond::Identity();
    if (turn_frames_left > 0) {
      const double w = Smoothstep(1.0 - static_cast<double>(turn_frames_left) / (in.release_frames + 1));
      --turn_frames_left;
      turn = turn_exit.slerp(w, Quaterniond::Identity());
    }
    Orient(turn, &pg);
    goals->push_back(std::move(pg));
  }
  // A goal's correction of the mapped foot: the heel point's offset (model space, metres) and
  // the foot's turn.
  struct Correction {
    Vector3d offset = Vector3d::Zero();
    Quaterniond turn = Quaterniond::Identity();
  };
  Status CorrectionAt(const PlannedGoal& pg, Correction* out);
  void Swing(int from, const Correction& at_from, int to, const Correction& at_to);
  void LiftRates(int first, const std::vector<Vector3d>& heel, const std::vector<Quaterniond>& turned,
                 std::vector<double>* lo, std::vector<double>* hi) const;
  Vector3d Centring(int s, int stance_end);
  Status Stance(int s, int e, const Vector3d& centring);
  void ClearFreePoint(int s, int e, size_t first_goal);
};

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

// The swing between two planted goals of this foot (frames `from` and `to`, exclusive; -1 and
// nf: the clip's ends, where nothing is corrected): the heel follows the mapped heel at its
// height as mapped (never lowered with the root, never below the floor) plus a correction
// blended by smoothstep from the one at `from` to the one at `to`; over a long swing each
// fades within swing_frames of its end and the middle is the mapped foot. A foot that moves
// as fast as a skating step (skate.displacement_m per skate step, 0.8 of it to be sure) is
// lifted to the skate height where it passes lower (FootClearance). Frames with nothing to
// correct get no goal (the limbs stage interpolates there).
void FootGoals::Swing(int from, const Correction& at_from, int to, const Correction& at_to) {
  const int span = to - from, w = std::max(1, in.swing_frames);
  const int first = std::max(0, from), last = std::min(nf() - 1, to);  // the ends' own frames too
  const int n = last - first + 1;
  if (span <= 1 || n <= 0) return;
  std::vector<Vector3d> heel(n), toe(n);
  std::vector<Quaterniond> turns(n);
  std::vector<char> wanted(n, 0);
  // Lift-off and touchdown are slowed over the floor: over the swing's first and last
  // touch_frames (at most half of it each) its horizontal way is retimed, leaving and landing
  // at 1 - kEaseShare of the mapped foot's speed (the same path, the same frames at the ends).
  // Each window ends where the foot leaves the floor's reach (its lowest sole point above twice
  // the skate height: a kick is not retimed, only its way off and back onto the floor).
  auto near_floor = [&](int f) {
    return std::min(MappedPoint(f, 0).z(), MappedPoint(f, 1).z()) - in.floor_m < 2.0 * in.touch_height_m;
  };
  int leave = 0, land = 0;
  while (from >= 0 && leave < std::min(in.touch_frames, span / 2) && near_floor(from + leave + 1)) ++leave;
  while (to < nf() && land < std::min(in.touch_frames, span / 2) && near_floor(to - land - 1)) ++land;
  auto retimed = [&](int f) {
    if (leave >= 2 && f - from < leave) {
      const double v = static_cast<double>(f - from) / leave;
      return from + leave * (v - kEaseShare * v * (1.0 - v) * (1.0 - v));
    }
    if (land >= 2 && to - f < land) {
      const double v = static_cast<double>(f - (to - land)) / land;
      return to - land + land * (v + kEaseShare * v * v * (1.0 - v));
    }
    return static_cast<double>(f);
  };
  for (int f = first; f <= last; ++f) {
    double a = 0.0, b = 0.0;  // weights of at_from and at_to
    if (f <= from) {
      a = 1.0;
    } else if (f >= to) {
      b = 1.0;
    } else if (span <= 2 * w) {
      b = Smoothstep(static_cast<double>(f - from) / span);
      a = 1.0 - b;
    } else {
      a = 1.0 - Smoothstep(std::min(1.0, static_cast<double>(f - from) / w));
      b = Smoothstep(std::max(0.0, 1.0 - static_cast<double>(to - f) / w));
    }
    const Vector3d offset = a * at_from.offset + b * at_to.offset;
    const int i = f - first;
    turns[i] = Quaterniond::Identity().slerp(a, at_from.turn) * Quaterniond::Identity().slerp(b, at_to.turn);
    const Vector3d mapped_heel = MappedPoint(f, 0);
    heel[i] = mapped_heel + offset;
    const double t = f > from && f < to ? retimed(f) : f;
    if (t != f) {
      // The heel's way over the floor, retimed (its height keeps its own timing).
      const int t0 = std::clamp(static_cast<int>(std::floor(t)), std::max(from, 0), std::min(to, nf() - 1) - 1);
      const double x = t - t0;
      const Vector3d along = (1.0 - x) * MappedPoint(t0, 0) + x * MappedPoint(t0 + 1, 0);
      heel[i].head<2>() = along.head<2>() + offset.head<2>();
    }
    toe[i] = heel[i] + turns[i] * (MappedPoint(f, 1) - mapped_heel);
    wanted[i] = t != f || offset.norm() >= 1e-5 || turns[i].angularDistance(Quaterniond::Identity()) >= 1e-5 ||
                Lowered(f) >= 1e-5;
  }
  std::vector<Quaterniond> turned(n);
  for (int i = 0; i < n; ++i) turned[i] = (turns[i] * mapped_frames[0][first + i]).normalized();
  std::vector<double> lo, hi, lift;
  LiftRates(first, heel, turned, &lo, &hi);
  FootClearance(in, heel, toe, std::move(lo), std::move(hi), from - first, to - first, &lift);
  for (int f = from + 1; f < to; ++f) {
    const int i = f - first;
    if (!wanted[i] && lift[i] < 1e-5) continue;
    PlannedGoal pg = Goal(f, 0, heel[i] + Vector3d(0.0, 0.0, lift[i]));
    Orient(turns[i], &pg);
    goals->push_back(std::move(pg));
  }
}

// The bounds of a swinging foot's lift per step (`lo`, `hi`: metres, the step into each frame)
// for the swing's heel goals `heel` with the foot's frames `turned` (model space) at frames
// first..: at most a brisk toe-off's speed (kLiftSpeed) either way, and only what keeps the
// knee's change over each step within the source's largest knee change per frame. The goals
// fix the knee's angle (a two-bone leg bends by its hip-to-ankle distance), and raising the
// ankle by dz bends it by |leg.z| / (|thigh| |shin| sin(angle)) dz more: the lift makes no new
// pop, and where the goals alone would make one it takes it back (a forced step).
void FootGoals::LiftRates(int first, const std::vector<Vector3d>& heel, const std::vector<Quaterniond>& turned,
                          std::vector<double>* lo, std::vector<double>* hi) const {
  const int n = static_cast<int>(heel.size());
  const double speed = kLiftSpeed / in.fps;
  lo->assign(n, -speed);
  hi->assign(n, speed);
  if (!(in.knee_jump_max_rad > 0.0) || !(thigh_m > 0.0) || !(shin_m > 0.0)) return;
  const double lengths = thigh_m * shin_m;
  std::vector<double> angle(n), gain(n);
  for (int i = 0; i < n; ++i) {
    const Vector3d leg = heel[i] - turned[i] * Offset(0) - hips[first + i];
    const double c = std::clamp((leg.squaredNorm() - thigh_m * thigh_m - shin_m * shin_m) / (2.0 * lengths), -1.0, 1.0);
    angle[i] = std::acos(c);
    gain[i] = std::abs(leg.z()) / (lengths * std::max(std::sin(angle[i]), 0.05));
  }
  for (int i = 1; i < n; ++i) {
    const double bend = angle[i] - angle[i - 1], g = std::max(gain[i], gain[i - 1]);
    (*hi)[i] = std::min(speed, (in.knee_jump_max_rad - bend) / g);
    (*lo)[i] = std::min((*hi)[i], std::max(-speed, -(in.knee_jump_max_rad + bend) / g));
  }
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

}  // namespace

Status ValidateFootPlantSettings(const FootPlantSettings& feet) {
  if (Status st = ValidateFloorContactOptions(feet.contact); !st.ok()) return st;
  if (!(feet.max_extension > 0.5 && feet.max_extension <= 1.0) || !(feet.root_ease_s >= 0.0) ||
      !(feet.max_root_drop_m >= 0.0) || !(feet.touch_window_s >= 0.0 && feet.touch_window_s <= 1.0) ||
      !(feet.swing_blend_s > 0.0 && std::isfinite(feet.swing_blend_s))) {
    return Status::Invalid(
        "foot planting settings out of range (max_extension in (0.5, 1], ease, drop >= 0, "
        "touch window in [0, 1] s, swing blend > 0 s)");
  }
  return Status::Ok();
}

void ComputeLegs(const Skeleton& s, const BoneMap& map, const Motion& m, const FootPoints* feet, LegTracks* out) {
  out->have_soles = out->have_knees = false;
  if (feet && ComputeLegTracks(s, map, m, feet, &out->soles, &out->knees, true).ok()) {
    out->have_soles = out->have_knees = true;
    return;
  }
  if (feet) out->have_soles = ComputeSoleTracks(s, m, feet, &out->soles, true).ok();
  out->have_knees = ComputeKneeAngles(s, map, m, &out->knees, true).ok();
}

Status PrepareFootPlant(const Skeleton& tgt, const BoneMap& tmap, const Motion& src_motion,
                        const LegTracks& source_legs, const LegTracks& naive_legs, double root_scale,
                        double source_floor_m, const FootPlantSettings& settings, PlantInput* in, FootReport* report,
                        std::vector<std::string>* warnings) {
  const double fps = src_motion.fps;
  const int nf = src_motion.num_frames;
  in->target = &tgt;
  in->source = &source_legs.soles;
  in->min_segment = std::max(1, static_cast<int>(std::lround(settings.min_segment_s * fps)));
  in->fps = fps;
  in->release_frames = std::max(0, static_cast<int>(std::lround(settings.release_s * fps)));
  in->swing_frames = std::max(1, static_cast<int>(std::lround(settings.swing_blend_s * fps)));
  in->skate_step = SkateStep(fps, settings.skate);
  in->skate_displacement_m = settings.skate.displacement_m;
  in->touch_height_m = settings.skate.height_m;
  in->touch_frames = std::max(0, static_cast<int>(std::lround(settings.touch_window_s * fps)));
  in->knee_jump_max_rad = source_legs.have_knees ? source_legs.knees.max_jump_rad : 0.0;
  bool ok = source_legs.have_soles;
  for (int side = 0; side < 2 && ok; ++side) {
    Result<FootPoints> b = MakeFootPoints(tgt, tmap, side == 0);
    ok = b.ok();
    if (!ok) break;
    in->feet[side] = b.value;
    in->legs[side] = LimbOf(tgt, tmap, b.value.foot);
    ok = in->legs[side].upper >= 0 && (b.value.toe < 0 || LimbOf(tgt, tmap, b.value.toe).end == b.value.foot);
    in->leg_joints[side] = JointsWithAncestors(tgt, {b.value.foot, b.value.toe});
  }
  // Stride and drop scale: one definition with the transfer (leg-length ratio unless the
  // caller set a root scale).
  in->scale = root_scale;
  if (ok) ok = naive_legs.have_soles;
  if (!ok) {
    if (settings.enabled)
      warnings->push_back("feet: the rigs do not map thighs, shins and feet on both sides; feet are not planted");
    return Status::Ok();
  }
  report->measured = true;
  // The mapped hips stand above the source's floor; the target's floor is the given plane,
  // else the same definition on the naive copy.
  report->source_floor_m = source_floor_m;
  report->target_floor_m =
      std::isfinite(settings.floor_height_m) ? settings.floor_height_m : LowestSoleHeight(naive_legs.soles);
  in->floor_m = report->target_floor_m;
  in->source_floor_m = report->source_floor_m;
  for (int k = 0; k < 4; ++k) {
    if (source_legs.soles.tracks[k].empty()) continue;
    if (Status st = DetectFloorContacts(source_legs.soles.tracks[k].data(), nf, fps, report->source_floor_m,
                                        settings.contact, &report->contacts[k]);
        !st.ok()) {
      return st;
    }
  }
  return Status::Ok();
}

Status MakePlantGoals(const PlantInput& in, const FootReport& report, const Motion& motion,
                      const std::vector<double>& lowered, const Vector3d& pole, FramePose* pose,
                      std::vector<PlannedGoal>* goals) {
  const int nf = motion.num_frames;
  for (int side = 0; side < 2; ++side) {
    const std::vector<int> state = ContactStates(in, report, side, nf);
    FootGoals foot(in, motion, lowered, state, side, pole, pose, goals);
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
  }
  return Status::Ok();
}

void PlantRootDrop(const PlantInput& in, const std::vector<PlannedGoal>& goals, const Motion& motion,
                   const FootPlantSettings& settings, FramePose* pose, std::vector<double>* drop) {
  const Skeleton& tgt = *in.target;
  const int nf = motion.num_frames;
  std::vector<double> need(nf, 0.0);
  std::vector<Vector3d> heads;
  std::vector<Quaterniond> rests;
  RestPose(tgt, &heads, &rests);
  for (const PlannedGoal& pg : goals) {
    const EffectorGoal& g = pg.goal;
    const Limb& l = in.legs[pg.side];
    const double reach = settings.max_extension * LimbReach(l, heads);
    const double full = reach / settings.max_extension;
    for (int f = g.first(); f <= g.last(); ++f) {
      LoadFrameJoints(motion, f, pose, tgt, in.leg_joints[pg.side]);
      const IkTarget t = LimbTarget(pg, *pose);  // the ankle's target: the end's frame, not the effector's
      const Vector3d ankle =
          t.position_ms - (t.has_orientation ? t.orientation_ms : pose->rotations_ms[l.end]) * t.offset_ls;
      const Vector3d d = ankle - pose->positions_ms[l.upper];
      // A leg the mapped pose already holds this straight (standing) may stay so.
      const double mapped = (pose->positions_ms[l.end] - pose->positions_ms[l.upper]).norm();
      const double allowed = std::min(std::max(reach, mapped), 0.999 * full);
      if (d.norm() <= allowed) continue;
      const double h = d.head<2>().norm();
      const double dz = h < allowed ? -std::sqrt(allowed * allowed - h * h) - d.z() : -d.z();
      need[f] = std::max(need[f], std::clamp(dz, 0.0, settings.max_root_drop_m));
    }
  }
  drop->assign(nf, 0.0);
  if (std::all_of(need.begin(), need.end(), [](double n) { return n == 0.0; })) return;
  const int w = std::max(1, static_cast<int>(std::lround(settings.root_ease_s * motion.fps)));
  std::vector<double> wide(nf, 0.0);
  for (int f = 0; f < nf; ++f) {
    for (int k = std::max(0, f - w); k <= std::min(nf - 1, f + w); ++k) wide[f] = std::max(wide[f], need[k]);
  }
  const double sigma = 0.5 * w;
  std::vector<double> window(2 * w + 1);
  double weight = 0.0;
  for (int k = -w; k <= w; ++k) weight += window[k + w] = std::exp(-0.5 * k * k / (sigma * sigma));
  for (int f = 0; f < nf; ++f) {
    double sum = 0.0;
    for (int k = -w; k <= w; ++k) sum += window[k + w] * wide[std::clamp(f + k, 0, nf - 1)];
    (*drop)[f] = sum / weight;
  }
}

Status PlantFeet(const PlantInput& in, const FootPlantSettings& settings, const Vector3d& forward_ms, Motion* motion,
                 FramePose* pose, std::vector<PlannedGoal>* plan, FootReport* report) {
  const Skeleton& tgt = *in.target;
  const int nf = motion->num_frames, nt = tgt.num_joints();
  const size_t caller_goals = plan->size();
  // Goals, then the root lowering they need; then once more on the lowered motion, so each
  // segment continues from the pose the limbs stage will actually solve (the lowering turns
  // the feet a little), and whatever lowering is still needed is added. Goal heights are
  // absolute (the mapped heights before lowering), so the lowering gives the legs reach.
  const Quaterniond to_local = tgt.rest_rotations_ls[0].conjugate();
  std::vector<double> total_drop(nf, 0.0), drop;
  std::vector<PlannedGoal> planted;
  for (int round = 0; round < 2; ++round) {
    planted.clear();
    if (Status st = MakePlantGoals(in, *report, *motion, total_drop, forward_ms, pose, &planted); !st.ok()) return st;
    // A caller's goal on a leg wins over planting there (the others kept in order).
    planted.erase(std::remove_if(planted.begin(), planted.end(),
                                 [&](const PlannedGoal& p) {
                                   for (size_t i = 0; i < caller_goals; ++i) {
                                     const PlannedGoal& c = (*plan)[i];
                                     if (c.limb.chain != in.legs[p.side].chain || c.solver != GoalSolver::kLimb)
                                       continue;
                                     if (c.goal.first() <= p.goal.last() && p.goal.first() <= c.goal.last())
                                       return true;
                                   }
                                   return false;
                                 }),
                  planted.end());
    PlantRootDrop(in, planted, *motion, settings, pose, &drop);
    for (int f = 0; f < nf; ++f) {
      const double applied = std::min(drop[f], std::max(0.0, settings.max_root_drop_m - total_drop[f]));
      motion->translations[static_cast<size_t>(f) * nt] += to_local * Vector3d(0.0, 0.0, -applied);
      total_drop[f] += applied;
      report->root_drop_m = std::max(report->root_drop_m, total_drop[f]);
    }
  }
  BendToes(in, motion, pose, &planted);
  plan->reserve(plan->size() + planted.size());
  for (PlannedGoal& p : planted) plan->push_back(std::move(p));
  report->planted = true;
  report->plant_goals = static_cast<int>(plan->size() - caller_goals);
  return Status::Ok();
}

namespace {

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

}  // namespace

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

Status MeasureFeet(const Skeleton& tgt, const BoneMap& tmap, const PlantInput& in, const Motion& result,
                   const Motion& src_motion, const LegTracks& source_legs, const LegTracks& naive_legs,
                   const FootPlantSettings& settings, FootReport* fr) {
  LegTracks result_legs;
  ComputeLegs(tgt, tmap, result, in.feet, &result_legs);
  if (!result_legs.have_soles) return Status::Invalid("feet: the result's sole points could not be computed");
  const int nf = src_motion.num_frames;
  const double fps = src_motion.fps;
  FootSkateOptions at_clip = settings.skate;
  at_clip.eval_fps = 0.0;
  fr->skate_source = FootSkateRatio(source_legs.soles, nf, fps, fr->source_floor_m, settings.skate);
  fr->skate_naive = FootSkateRatio(naive_legs.soles, nf, fps, fr->target_floor_m, settings.skate);
  fr->skate_result = FootSkateRatio(result_legs.soles, nf, fps, fr->target_floor_m, settings.skate);
  fr->skate_source_clip = FootSkateRatio(source_legs.soles, nf, fps, fr->source_floor_m, at_clip);
  fr->skate_naive_clip = FootSkateRatio(naive_legs.soles, nf, fps, fr->target_floor_m, at_clip);
  fr->skate_result_clip = FootSkateRatio(result_legs.soles, nf, fps, fr->target_floor_m, at_clip);
  if (source_legs.have_knees) fr->knee_jump_source_rad = source_legs.knees.max_jump_rad;
  if (naive_legs.have_knees) fr->knee_jump_naive_rad = naive_legs.knees.max_jump_rad;
  if (result_legs.have_knees) fr->knee_jump_result_rad = result_legs.knees.max_jump_rad;
  return Status::Ok();
}

}  // namespace mimic
