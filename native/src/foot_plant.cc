#include "mimic/foot_plant.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "mimic/kinematics.h"

namespace mimic {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

// Smoothstep of w in [0, 1].
double Smooth(double w) { return w * w * (3.0 - 2.0 * w); }

// Frames a release takes: at least `min_frames`, and long enough to close `gap_m` at the
// release speed (the smoothstep's peak is 1.5x its mean).
int ReleaseFrames(const PlantInput& in, double gap_m) {
  return std::max(in.release_frames, static_cast<int>(std::ceil(1.5 * gap_m / in.release_speed_mps * in.fps)));
}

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
Status SolvePlant(const PlantInput& in, int side, const EffectorGoal& g, const Vector3d& pole, FramePose* pose) {
  const Limb& l = in.legs[side];
  IkTarget t;
  t.effector = l.end;
  const Vector3d point = PointOnJoint(*pose, g.effector, g.effector_offset_ls);
  t.offset_ls = pose->rotations_ms[l.end].conjugate() * (point - pose->positions_ms[l.end]);
  t.position_ms = g.location_ms;
  if (g.keep_orientation) {
    t.has_orientation = true;
    t.orientation_ms = g.orientation_ms;
  }
  TwoBoneOptions tb;
  tb.fallback_pole_ms = pole;
  IkReport rep;
  return SolveTwoBone(*in.target, {l.upper, l.lower, l.end}, t, tb, pose, &rep);
}

// One foot's goal making, carried from segment to segment of its contact states.
struct FootGoals {
  FootGoals(const PlantInput& plant, const Motion& m, const std::vector<int>& states, int foot, FramePose* scratch,
            std::vector<PlannedGoal>* out)
      : in(plant), motion(m), state(states), side(foot), pose(scratch), goals(out) {}
  const PlantInput& in;
  const Motion& motion;
  const std::vector<int>& state;
  int side;
  FramePose* pose;
  std::vector<PlannedGoal>* goals;
  bool heel_set = false, toe_set = false;
  Vector3d heel_anchor = Vector3d::Zero(), toe_anchor = Vector3d::Zero();
  std::optional<EffectorGoal> prev;  // the last goal of the previous segment of this stance
  int free_from = 0;                 // first frame after this foot's last goal

  int nf() const { return motion.num_frames; }
  int Joint(int k) const { return k == 1 ? in.feet[side].toe : in.feet[side].foot; }
  const Vector3d& Offset(int k) const { return k == 1 ? in.feet[side].toe_offset_ls : in.feet[side].heel_offset_ls; }
  void Load(int f) { LoadFrameJoints(motion, f, pose, *in.target, in.leg_joints[side]); }
  // Mapped sole point k (0 heel, 1 toe) at frame f.
  Vector3d MappedPoint(int f, int k) {
    Load(f);
    return PointOnJoint(*pose, Joint(k), Offset(k));
  }
  void Push(const EffectorGoal& g, double share) {
    PlannedGoal pg;
    pg.goal = g;
    pg.limb = in.legs[side];
    pg.solver = GoalSolver::kLimb;
    pg.planted = true;
    pg.side = side;
    pg.mapped_share = share;
    goals->push_back(std::move(pg));
  }
  // A goal on sole point k at frame f, all of it taken from the mapped foot.
  void PointGoal(int f, int k, const Vector3d& location) {
    EffectorGoal g;
    g.effector = Joint(k);
    g.effector_offset_ls = Offset(k);
    g.frame = g.hold_start = g.hold_end = f;
    g.kind = GoalLocationKind::kAbsolute;
    g.location_ms = location;
    Push(g, 1.0);
  }
  // The horizontal step from a toward b, at most slide_step long.
  Vector3d Capped(const Vector3d& a, const Vector3d& b) const {
    Vector3d d(b.x() - a.x(), b.y() - a.y(), 0.0);
    const double n = d.norm();
    return n > in.slide_step_m ? Vector3d(d * (in.slide_step_m / n)) : d;
  }

  Vector3d Touchdown(int s);
  Status Stance(int s, int e, const Vector3d& pole, const Vector3d& landing_shift);
  void LiftOff(int e);
};

// Touchdown: the frames before the stance starting at s where the mapped point is already
// near the floor. The capture's foot often still slides there (a heel strike moving 1 m/s at
// 3 cm); the point slows to slide_step per frame instead, and the stance holds where it then
// lands (the rest of the distance is closed by the release, in the air). Returns the landing
// shift (horizontal, metres; zero when nothing slowed).
Vector3d FootGoals::Touchdown(int s) {
  Vector3d landing_shift = Vector3d::Zero();
  if (prev || in.touch_frames <= 0 || !(in.slide_step_m > 0.0)) return landing_shift;
  const int k = state[s] == 2 ? 1 : 0;
  int a = s;
  while (a - 1 >= std::max(free_from, s - in.touch_frames) && state[a - 1] == 0 &&
         MappedPoint(a - 1, k).z() - in.floor_m < in.touch_height_m) {
    --a;
  }
  if (a >= s) return landing_shift;
  std::vector<Vector3d> track;
  for (int f = a; f <= s; ++f) track.push_back(MappedPoint(f, k));
  Vector3d q = track[0];
  std::vector<Vector3d> slowed{q};
  for (size_t i = 1; i < track.size(); ++i) {
    q += Capped(q, track[i]);
    q.z() = track[i].z();
    slowed.push_back(q);
  }
  landing_shift = slowed.back() - track.back();
  landing_shift.z() = 0.0;
  if (landing_shift.norm() > 1e-6) {
    for (int f = a; f < s; ++f) PointGoal(f, k, slowed[f - a]);
  } else {
    landing_shift.setZero();
  }
  return landing_shift;
}

// The segment [s, e] of constant contact state: one goal per frame.
Status FootGoals::Stance(int s, int e, const Vector3d& pole, const Vector3d& landing_shift) {
  const FootPoints& fp = in.feet[side];
  Load(s);
  // Continue from where the previous segment's solve left the foot, so nothing jumps.
  if (prev) {
    if (Status st = SolvePlant(in, side, *prev, pole, pose); !st.ok()) return st;
  }
  const bool first = !prev.has_value();
  const Vector3d heel_p = PointOnJoint(*pose, fp.foot, fp.heel_offset_ls);
  const Vector3d toe_p = fp.toe >= 0 ? PointOnJoint(*pose, fp.toe, fp.toe_offset_ls) : heel_p;
  // A stance starts where the mapped foot touches, never below the target's floor.
  auto on_floor = [&](const Vector3d& p) {
    return first ? Vector3d(Vector3d(p.x(), p.y(), std::max(p.z(), in.floor_m)) + landing_shift) : p;
  };
  EffectorGoal g;
  g.frame = s;
  g.hold_start = s;
  g.hold_end = e;
  g.kind = GoalLocationKind::kAbsolute;
  // An anchor lasts while its point stays down: a heel that lifts while the foot pivots on
  // the toe lands again where the pivot put it, not where it first stood.
  if (state[s] == 2) heel_set = false;
  if (state[s] == 1) toe_set = false;
  if (state[s] == 2) {
    if (!toe_set) toe_anchor = on_floor(toe_p);
    toe_set = true;
    g.effector = fp.toe;
    g.effector_offset_ls = fp.toe_offset_ls;
    g.location_ms = toe_anchor;
  } else {
    g.effector = fp.foot;
    g.effector_offset_ls = fp.heel_offset_ls;
    // Heel and toe down (state 3): the heel holds and the foot keeps the mapped foot's turn
    // from the shin. Holding its model-space frame fixed, or turning it so the toe stays on
    // its first spot (both tried), made the knee jump or the heel skate where the capture
    // pivots on the toe; the toe's own jitter is left as captured.
    if (!heel_set) heel_anchor = on_floor(heel_p);
    // A toe-only segment after this starts where this one leaves the toe.
    if (state[s] == 3) toe_set = false;
    heel_set = true;
    g.location_ms = heel_anchor;
  }
  // One goal per frame: the planted point holds its place on the floor plane (x, y) and
  // follows only the source's own height change of that point since the segment began,
  // scaled to the target (a heel rising inside the contact rises on the target too).
  // Following the source's horizontal residual too (tried) copies its skating.
  const std::vector<Vector3d>& src_track = in.source->tracks[2 * side + (state[s] == 2 ? 1 : 0)];
  int stance_end = e;
  while (stance_end + 1 < nf() && state[stance_end + 1] != 0) ++stance_end;
  // The release closes the gap to the mapped foot at the stance's end; none at the clip's end.
  int release = 0;
  if (stance_end < nf() - 1) {
    Load(stance_end);
    const Vector3d mapped_end = PointOnJoint(*pose, g.effector, g.effector_offset_ls);
    release = ReleaseFrames(in, (mapped_end - g.location_ms).head<2>().norm());
  }
  Vector3d held = g.location_ms;
  for (int f = s; f <= e; ++f) {
    EffectorGoal gf = g;
    gf.frame = gf.hold_start = gf.hold_end = f;
    held = g.location_ms + in.scale * Vector3d(0.0, 0.0, src_track[f].z() - src_track[s].z());
    gf.location_ms = held;
    double share = 0.0;
    // Over the stance's last frames the point eases back onto the mapped foot, so the leg
    // leaves the contact from where the swing continues (no knee snap at lift-off).
    const int to_end = stance_end - f;
    if (to_end < release) {
      Load(f);
      const Vector3d mapped = PointOnJoint(*pose, gf.effector, gf.effector_offset_ls);
      const double w = Smooth(1.0 - static_cast<double>(to_end + 1) / (release + 1));
      gf.location_ms = (1.0 - w) * held + w * mapped;
      share = w;
    }
    Push(gf, share);
  }
  prev = goals->back().goal;
  if (state[s] == 2) toe_anchor = held; else heel_anchor = held;
  free_from = e + 1;
  return Status::Ok();
}

// Lift-off after the stance ending at e: while the mapped point is still near the floor it
// leaves at most slide_step per frame, then closes the lag in the air like a release.
void FootGoals::LiftOff(int e) {
  if (!(e + 1 < nf() && in.touch_frames > 0 && in.slide_step_m > 0.0)) return;
  const int k = state[e] == 2 ? 1 : 0;
  Vector3d q = goals->back().goal.location_ms;
  std::vector<Vector3d> slowed;
  double lag = 0.0;
  for (int f = e + 1; f < nf() && f <= e + in.touch_frames && state[f] == 0; ++f) {
    const Vector3d p = MappedPoint(f, k);
    if (p.z() - in.floor_m >= in.touch_height_m) break;
    q += Capped(q, p);
    q.z() = p.z();
    slowed.push_back(q);
    lag = std::max(lag, (p - q).norm());
  }
  if (!(lag > 1e-6)) return;
  for (size_t i = 0; i < slowed.size(); ++i) PointGoal(e + 1 + static_cast<int>(i), k, slowed[i]);
  const Vector3d gap = slowed.back() - MappedPoint(e + static_cast<int>(slowed.size()), k);
  const int catch_up = ReleaseFrames(in, gap.norm());
  int frame = e + 1 + static_cast<int>(slowed.size());
  for (int i = 1; i <= catch_up && frame < nf() && state[frame] == 0; ++i, ++frame) {
    const double w = Smooth(static_cast<double>(i) / (catch_up + 1));
    PointGoal(frame, k, MappedPoint(frame, k) + (1.0 - w) * gap);
  }
  free_from = frame;
}

}  // namespace

Status ValidateFootPlantSettings(const FootPlantSettings& feet) {
  if (Status st = ValidateFloorContactOptions(feet.contact); !st.ok()) return st;
  if (!(feet.max_extension > 0.5 && feet.max_extension <= 1.0) || !(feet.root_ease_s >= 0.0) || !(feet.max_root_drop_m >= 0.0) ||
      !(feet.touch_window_s >= 0.0 && feet.touch_window_s <= 1.0) || !(feet.slide_speed_mps >= 0.0 && std::isfinite(feet.slide_speed_mps))) {
    return Status::Invalid("foot planting settings out of range (max_extension in (0.5, 1], ease, drop, slide speed >= 0, "
                           "touch window in [0, 1] s)");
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

Status PrepareFootPlant(const Skeleton& tgt, const BoneMap& tmap, const Motion& src_motion, const LegTracks& source_legs,
                        const LegTracks& naive_legs, double root_scale, double source_floor_m,
                        const FootPlantSettings& settings, PlantInput* in, FootReport* report,
                        std::vector<std::string>* warnings) {
  const double fps = src_motion.fps;
  const int nf = src_motion.num_frames;
  in->target = &tgt;
  in->source = &source_legs.soles;
  in->min_segment = std::max(1, static_cast<int>(std::lround(settings.min_segment_s * fps)));
  in->release_speed_mps = settings.release_speed_mps;
  in->fps = fps;
  in->release_frames = std::max(0, static_cast<int>(std::lround(settings.release_s * fps)));
  in->touch_height_m = settings.skate.height_m;
  in->touch_frames = std::max(0, static_cast<int>(std::lround(settings.touch_window_s * fps)));
  in->slide_step_m = settings.slide_speed_mps / fps;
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
    if (settings.enabled) warnings->push_back("feet: the rigs do not map thighs, shins and feet on both sides; feet are not planted");
    return Status::Ok();
  }
  report->measured = true;
  // The mapped hips stand above the source's floor; the target's floor is the given plane,
  // else the same definition on the naive copy.
  report->source_floor_m = source_floor_m;
  report->target_floor_m = std::isfinite(settings.floor_height_m) ? settings.floor_height_m : LowestSoleHeight(naive_legs.soles);
  in->floor_m = report->target_floor_m;
  for (int k = 0; k < 4; ++k) {
    if (source_legs.soles.tracks[k].empty()) continue;
    if (Status st = DetectFloorContacts(source_legs.soles.tracks[k].data(), nf, fps, report->source_floor_m, settings.contact,
                                        &report->contacts[k]); !st.ok()) {
      return st;
    }
  }
  return Status::Ok();
}

Status MakePlantGoals(const PlantInput& in, const FootReport& report, const Motion& motion, const Vector3d& pole,
                      FramePose* pose, std::vector<PlannedGoal>* goals) {
  const int nf = motion.num_frames;
  for (int side = 0; side < 2; ++side) {
    const std::vector<int> state = ContactStates(in, report, side, nf);
    FootGoals foot(in, motion, state, side, pose, goals);
    for (int s = 0; s < nf;) {
      if (state[s] == 0) {
        foot.heel_set = foot.toe_set = false;
        foot.prev.reset();
        ++s;
        continue;
      }
      int e = s;
      while (e + 1 < nf && state[e + 1] == state[s]) ++e;
      const Vector3d landing_shift = foot.Touchdown(s);
      if (Status st = foot.Stance(s, e, pole, landing_shift); !st.ok()) return st;
      int stance_end = e;
      while (stance_end + 1 < nf && state[stance_end + 1] != 0) ++stance_end;
      if (e == stance_end) foot.LiftOff(e);
      s = e + 1;
    }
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
      const Vector3d point = PointOnJoint(*pose, g.effector, g.effector_offset_ls);
      const Quaterniond r_end = g.keep_orientation ? g.orientation_ms : pose->rotations_ms[l.end];
      const Vector3d offset_ls = pose->rotations_ms[l.end].conjugate() * (point - pose->positions_ms[l.end]);
      const Vector3d ankle = g.location_ms - r_end * offset_ls;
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
  // the feet a little), and whatever lowering is still needed is added. The goals of that
  // last round move down with its lowering by their share taken from the mapped foot
  // (release, touchdown, lift-off; held points stay): a released leg then meets the swing in
  // the mapped pose, and no correction left at a stance's end bends the swing knee between
  // two stances (where the clip's largest knee jumps are).
  const Quaterniond to_local = tgt.rest_rotations_ls[0].conjugate();
  std::vector<double> total_drop(nf, 0.0), drop, applied(nf, 0.0);
  std::vector<PlannedGoal> planted;
  for (int round = 0; round < 2; ++round) {
    planted.clear();
    if (Status st = MakePlantGoals(in, *report, *motion, forward_ms, pose, &planted); !st.ok()) return st;
    // A caller's goal on a leg wins over planting there (the others kept in order).
    planted.erase(std::remove_if(planted.begin(), planted.end(), [&](const PlannedGoal& p) {
      for (size_t i = 0; i < caller_goals; ++i) {
        const PlannedGoal& c = (*plan)[i];
        if (c.limb.chain != in.legs[p.side].chain || c.solver != GoalSolver::kLimb) continue;
        if (c.goal.first() <= p.goal.last() && p.goal.first() <= c.goal.last()) return true;
      }
      return false;
    }), planted.end());
    PlantRootDrop(in, planted, *motion, settings, pose, &drop);
    for (int f = 0; f < nf; ++f) {
      applied[f] = std::min(drop[f], std::max(0.0, settings.max_root_drop_m - total_drop[f]));
      motion->translations[static_cast<size_t>(f) * nt] += to_local * Vector3d(0.0, 0.0, -applied[f]);
      total_drop[f] += applied[f];
      report->root_drop_m = std::max(report->root_drop_m, total_drop[f]);
    }
  }
  for (PlannedGoal& p : planted) p.goal.location_ms.z() -= p.mapped_share * applied[p.goal.frame];
  plan->reserve(plan->size() + planted.size());
  for (PlannedGoal& p : planted) plan->push_back(std::move(p));
  report->planted = true;
  report->plant_goals = static_cast<int>(plan->size() - caller_goals);
  return Status::Ok();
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
