#include "stages/foot_plant.h"

#include <algorithm>
#include <cmath>

#include "stages/foot_goals.h"

namespace mimic {

using namespace foot_plant_detail;  // NOLINT: the stage's own parts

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

LegTracks ComputeLegs(const Skeleton& s, const BoneMap& map, const Motion& m, const FootPoints* feet) {
  LegTracks out;
  out.have_soles = out.have_knees = false;
  if (feet && ComputeLegTracks(s, map, m, feet, &out.soles, &out.knees, true).ok()) {
    out.have_soles = out.have_knees = true;
    return out;
  }
  if (feet) out.have_soles = ComputeSoleTracks(s, m, feet, &out.soles, true).ok();
  out.have_knees = ComputeKneeAngles(s, map, m, &out.knees, true).ok();
  return out;
}

Status PrepareFootPlant(const FootPlantModel& model, FootPlantPrepared out) {
  const Skeleton& tgt = model.target;
  const BoneMap& tmap = model.target_map;
  const Motion& src_motion = model.source_motion;
  const LegTracks& source_legs = model.source_legs;
  const LegTracks& naive_legs = model.naive_legs;
  const FootPlantSettings& settings = model.settings;
  PlantInput* in = out.in;
  FootReport* report = out.report;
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
  in->scale = model.root_scale;
  if (ok) ok = naive_legs.have_soles;
  if (!ok) {
    if (settings.enabled)
      out.warnings->push_back("feet: the rigs do not map thighs, shins and feet on both sides; feet are not planted");
    return Status::Ok();
  }
  report->measured = true;
  // The mapped hips stand above the source's floor; the target's floor is the given plane,
  // else the same definition on the naive copy.
  report->source_floor_m = model.source_floor_m;
  report->target_floor_m =
      std::isfinite(settings.floor_height_m) ? settings.floor_height_m : LowestSoleHeight(naive_legs.soles);
  in->floor_m = report->target_floor_m;
  in->source_floor_m = report->source_floor_m;
  for (int k = 0; k < 4; ++k) {
    if (source_legs.soles.tracks[k].empty()) continue;
    const std::vector<Vector3d>& hips = source_legs.soles.hips[k / 2];  // a raised support is below its hip
    if (Status st = DetectFloorContacts(source_legs.soles.tracks[k].data(), nf, fps, report->source_floor_m,
                                        settings.contact, &report->contacts[k], hips.empty() ? nullptr : hips.data());
        !st.ok()) {
      return st;
    }
  }
  return Status::Ok();
}

Status PlantFeet(const PlantInput& in, const FootPlantSettings& settings, const Vector3d& forward_ms, PlantData data) {
  Motion* motion = data.motion;
  FramePose* pose = data.pose;
  std::vector<PlannedGoal>* plan = data.plan;
  FootReport* report = data.report;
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
  PoseTrack legs;
  for (int round = 0; round < 2; ++round) {
    planted.clear();
    if (Status st = LegTrack(in, *motion, &legs); !st.ok()) return st;
    if (Status st = MakePlantGoals(in, {*report, *motion, total_drop, forward_ms, &legs}, pose, &planted); !st.ok())
      return st;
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
    PlantRootDrop(in, planted, *motion, legs, settings, pose, &drop);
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

Status MeasureFeet(const FootPlantModel& model, const PlantInput& in, const Motion& result, FootReport* fr) {
  const Motion& src_motion = model.source_motion;
  const LegTracks& source_legs = model.source_legs;
  const LegTracks& naive_legs = model.naive_legs;
  const FootPlantSettings& settings = model.settings;
  const LegTracks result_legs = ComputeLegs(model.target, model.target_map, result, in.feet);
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
