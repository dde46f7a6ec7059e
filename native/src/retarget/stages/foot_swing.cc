// The feet stage's swings (foot_plant.h): the correction blended from lift-off to touchdown,
// the retimed lift-off and touchdown, and the lift that keeps a swinging foot from skating.
#include "stages/foot_goals.h"

#include <algorithm>
#include <cmath>

#include "mimic/base/bounded_steps.h"

namespace mimic::foot_plant_detail {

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

}  // namespace mimic::foot_plant_detail
