#include "mimic/retarget/retarget.h"

#include "stages/body_holds.h"
#include "stages/clearance.h"
#include "stages/foot_plant.h"
#include "stages/gaze_solve.h"
#include "stages/goal_plan.h"
#include "stages/limb_solve.h"
#include "stages/retarget_report.h"
#include "stages/root_goals.h"
#include "stages/surface_goals.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <string>

#include "mimic/base/rotation.h"

namespace mimic {
namespace {

using Eigen::Vector3d;

std::string GoalName(size_t i) { return "goal " + std::to_string(i); }

Status ValidateRigs(const RetargetRequest& r, const RetargetSettings& settings) {
  if (!r.source || !r.source_motion || !r.target)
    return Status::Invalid("retarget needs a source skeleton, its motion and a target skeleton");
  if (Status st = r.source->Validate(); !st.ok()) return Status::Invalid("source skeleton: " + st.message);
  if (Status st = r.target->Validate(); !st.ok()) return Status::Invalid("target skeleton: " + st.message);
  if (Status st = r.source_motion->Validate(*r.source); !st.ok())
    return Status::Invalid("source motion: " + st.message);
  if (Status st = r.source_map.Validate(*r.source); !st.ok()) return Status::Invalid("source " + st.message);
  if (Status st = r.target_map.Validate(*r.target); !st.ok()) return Status::Invalid("target " + st.message);
  if (!(settings.reach_tolerance_m > 0.0) || !(settings.spine_limit_rad >= 0.0) ||
      !(settings.clavicle_limit_rad >= 0.0) || !(settings.neck_share >= 0.0 && settings.neck_share <= 1.0)) {
    return Status::Invalid("retarget settings out of range (tolerance > 0, limits >= 0, neck_share in [0, 1])");
  }
  if (settings.mode != InterpolationMode::kProfile && settings.mode != InterpolationMode::kWarp) {
    return Status::Invalid("unknown interpolation mode");
  }
  return Status::Ok();
}

Status ValidateGoal(const RetargetRequest& r, size_t i) {
  const int nf = r.source_motion->num_frames, nt = r.target->num_joints();
  auto bad_frame = [nf](int f) { return f < 0 || f >= nf; };
  const EffectorGoal& g = r.goals[i];
  const std::string who = GoalName(i);
  if (g.effector < 0 || g.effector >= nt)
    return Status::Invalid(who + ": effector " + std::to_string(g.effector) + " is not a target joint");
  if (bad_frame(g.frame))
    return Status::Invalid(who + ": frame " + std::to_string(g.frame) + " is outside the clip of " +
                           std::to_string(nf) + " frames");
  if ((g.hold_start < 0) != (g.hold_end < 0)) return Status::Invalid(who + ": give both hold ends or neither");
  if (g.hold_start >= 0 && (bad_frame(g.hold_start) || bad_frame(g.hold_end) || g.hold_start > g.hold_end ||
                            g.frame < g.hold_start || g.frame > g.hold_end)) {
    return Status::Invalid(who + ": hold [" + std::to_string(g.hold_start) + ", " + std::to_string(g.hold_end) +
                           "] must lie in the clip, be ordered and contain frame " + std::to_string(g.frame));
  }
  if (!g.effector_offset_ls.allFinite() || !g.location_ms.allFinite() || !g.relative_offset_ls.allFinite()) {
    return Status::Invalid(who + ": non-finite offset or location");
  }
  if (g.kind != GoalLocationKind::kAbsolute && g.kind != GoalLocationKind::kRelative)
    return Status::Invalid(who + ": unknown location kind");
  if (g.kind == GoalLocationKind::kRelative && (g.relative_joint < 0 || g.relative_joint >= nt)) {
    return Status::Invalid(who + ": relative joint " + std::to_string(g.relative_joint) + " is not a target joint");
  }
  if (g.kind == GoalLocationKind::kRelative && r.target->IsAncestorOrSelf(g.effector, g.relative_joint)) {
    return Status::Invalid(who + ": relative joint '" + r.target->names[g.relative_joint] +
                           "' moves with the effector itself");
  }
  if (g.keep_orientation && !IsUsableRotation(g.orientation_ms))
    return Status::Invalid(who + ": orientation is not a rotation");
  return Status::Ok();
}

Status ValidateCarried(const RetargetRequest& r, size_t i) {
  const int nf = r.source_motion->num_frames, nt = r.target->num_joints();
  auto bad_frame = [nf](int f) { return f < 0 || f >= nf; };
  const CarriedObject& c = r.carried[i];
  const std::string who = "carried object " + std::to_string(i);
  if (c.effector < 0 || c.effector >= nt) return Status::Invalid(who + ": effector is not a target joint");
  if (bad_frame(c.grasp_frame)) return Status::Invalid(who + ": grasp frame outside the clip");
  if (c.release_frame != -1 && (bad_frame(c.release_frame) || c.release_frame < c.grasp_frame)) {
    return Status::Invalid(who + ": release frame must be -1 or in the clip, not before the grasp");
  }
  if (!c.offset_position_ls.allFinite() || !IsUsableRotation(c.offset_rotation_ls))
    return Status::Invalid(who + ": non-finite grasp offset");
  return Status::Ok();
}

Status ValidateRequest(const RetargetRequest& r, const RetargetSettings& settings) {
  if (Status st = ValidateRigs(r, settings); !st.ok()) return st;
  for (size_t i = 0; i < r.goals.size(); ++i) {
    if (Status st = ValidateGoal(r, i); !st.ok()) return st;
  }
  const int nf = r.source_motion->num_frames;
  for (size_t i = 0; i < r.gaze.size(); ++i) {
    if (r.gaze[i].frame < 0 || r.gaze[i].frame >= nf) {
      return Status::Invalid("gaze " + std::to_string(i) + ": frame " + std::to_string(r.gaze[i].frame) +
                             " is outside the clip");
    }
    if (!r.gaze[i].point_ms.allFinite()) return Status::Invalid("gaze " + std::to_string(i) + ": non-finite point");
  }
  for (size_t i = 0; i < r.obstacles.size(); ++i) {
    if (Status st = ValidateObstacle(r.obstacles[i], static_cast<int>(i)); !st.ok()) return st;
  }
  for (size_t i = 0; i < r.goals.size(); ++i) {
    if (r.goals[i].obstacle < -1 || r.goals[i].obstacle >= static_cast<int>(r.obstacles.size())) {
      return Status::Invalid(GoalName(i) + ": obstacle " + std::to_string(r.goals[i].obstacle) +
                             " is not in the request");
    }
  }
  if (settings.feet.enabled) {
    if (Status st = ValidateFootPlantSettings(settings.feet); !st.ok()) return st;
  }
  if (Status st = ValidateBodyHoldSettings(settings.body); !st.ok()) return st;
  if (settings.clearance.enabled) {
    if (Status st = ValidateClearanceSettings(settings.clearance); !st.ok()) return st;
  }
  for (size_t i = 0; i < r.carried.size(); ++i) {
    if (Status st = ValidateCarried(r, i); !st.ok()) return st;
  }
  return Status::Ok();
}

// The transfer stage: the source's legs (its floor), the transfer, the naive copy's legs, the target's
// chains. Warns when the source animates translations below the root.
struct TransferData {
  RetargetResult* result;
  LegTracks* source_legs;
  LegTracks* naive_legs;
};
Status TransferStage(const RetargetRequest& request, const RetargetSettings& settings, RetargetContext* ctx,
                     TransferData data) {
  RetargetResult* out = data.result;
  LegTracks* source_legs = data.source_legs;
  LegTracks* naive_legs = data.naive_legs;
  const Skeleton& src = *request.source;
  const Skeleton& tgt = *request.target;
  const Motion& src_motion = *request.source_motion;
  FootPoints source_feet[2];
  bool have_source_feet = true;
  for (int side = 0; side < 2; ++side) {
    Result<FootPoints> a = MakeFootPoints(src, request.source_map, side == 0);
    have_source_feet = have_source_feet && a.ok();
    if (a.ok()) source_feet[side] = a.value;
  }
  *source_legs = ComputeLegs(src, request.source_map, src_motion, have_source_feet ? source_feet : nullptr);
  // The source's floor: the plane the hips' height is measured from in the transfer.
  TransferOptions transfer_options = settings.transfer;
  if (std::isfinite(settings.feet.floor_height_m)) {
    transfer_options.floor_m = settings.feet.floor_height_m;
  } else if (source_legs->have_soles) {
    transfer_options.floor_m = LowestSoleHeight(source_legs->soles);
  }
  if (Status st = PrepareTransfer(src, request.source_map, tgt, request.target_map, transfer_options, &ctx->setup);
      !st.ok())
    return st;
  out->warnings = ctx->setup.warnings;
  // Inputs were validated above; the setup was made for these rigs.
  if (Status st = TransferMotionUnchecked(ctx->setup, src, src_motion, tgt, &out->motion, &ctx->transfer); !st.ok())
    return st;
  // Assigned, not built from a conditional: a reused result keeps its storage.
  if (settings.keep_mapped) {
    out->mapped = out->motion;
  } else {
    out->mapped = Motion();
  }
  // The naive copy's legs, for planting and the report, taken now: out->mapped is not kept
  // unless asked for (it is as large as the result).
  Result<FootPoints> left = MakeFootPoints(tgt, request.target_map, true),
                     right = MakeFootPoints(tgt, request.target_map, false);
  const FootPoints feet[2] = {left.ok() ? left.value : FootPoints(), right.ok() ? right.value : FootPoints()};
  *naive_legs = ComputeLegs(tgt, request.target_map, out->motion, left.ok() && right.ok() ? feet : nullptr);
  Result<ChainDecomposition> chains = DecomposeChains(tgt, request.target_map);
  if (!chains.ok()) return chains.status;
  out->chains = std::move(chains.value);
  for (int f = 0; f < src_motion.num_frames && out->warnings.size() < 64; ++f) {
    bool moved = false;
    for (int j = 1; j < src.num_joints(); ++j) moved |= src_motion.translation(f, j).squaredNorm() > 1e-12;
    if (moved) {
      out->warnings.push_back("source animates translations of joints other than the root; they are not transferred");
      break;
    }
  }
  return Status::Ok();
}

}  // namespace

Status Retarget(const RetargetRequest& request, const RetargetSettings& settings, RetargetResult* result,
                RetargetContext* context) {
  if (Status st = ValidateRequest(request, settings); !st.ok()) return st;
  RetargetContext local;
  RetargetContext& ctx = context ? *context : local;
  const Skeleton& tgt = *request.target;
  const BoneMap& tmap = request.target_map;
  const Motion& src_motion = *request.source_motion;
  RetargetResult& out = *result;
  out.warnings.clear();
  out.feet = FootReport();
  out.body = BodyContactReport();
  out.clearance = ClearanceReport();
  ctx.pose.Resize(tgt.num_joints());

  // Transfer.
  LegTracks source_legs, naive_legs;
  if (Status st = TransferStage(request, settings, &ctx, {&out, &source_legs, &naive_legs}); !st.ok()) return st;

  // Goal plan.
  std::vector<PlannedGoal> plan;
  PlanGoals({tgt, tmap, out.chains, settings.spine_limit_rad * 2.0}, request.goals, &plan, &out.warnings);
  Vector3d forward(0.0, -1.0, 0.0);
  if (Result<GazeRig> gr = MakeGazeRig(tgt, tmap, request.line_of_sight); gr.ok()) forward = gr.value.forward_ms;

  // Root goals.
  GoalFrames root_frames;
  IndexGoalFrames(plan, nullptr, &root_frames);
  ApplyRootGoals({tgt, src_motion, plan, root_frames}, &out.motion, &ctx.pose, &out.warnings);

  // Feet (after the root goals: they move the hips).
  PlantInput plant;
  const FootPlantModel feet_model{
      tgt, tmap, src_motion, source_legs, naive_legs, ctx.setup.root_scale, ctx.transfer.floor_m, settings.feet};
  if (Status st = PrepareFootPlant(feet_model, {&plant, &out.feet, &out.warnings}); !st.ok()) return st;
  if (settings.feet.enabled && out.feet.measured) {
    if (Status st = PlantFeet(plant, settings.feet, forward, {&out.motion, &ctx.pose, &plan, &out.feet}); !st.ok())
      return st;
  }
  // Body: hands and knees on the floor (with the feet planted: their floor), then the root
  // shift that keeps every hold.
  const BodyModel body_model{
      *request.source,         request.source_map,      src_motion,           tgt,          tmap, out.chains,
      out.feet.source_floor_m, out.feet.target_floor_m, ctx.setup.root_scale, settings.body};
  const BodyData body_data{static_cast<int>(request.goals.size()), &ctx.pose, &plan, &out.body};
  BodyContactInput body;
  size_t body_first = plan.size();  // the contact goals, last in the plan
  if (settings.feet.enabled && settings.body.floor_contacts && out.feet.measured) {
    if (Status st = PrepareBodyContacts(body_model, &body, &out.body); !st.ok()) return st;
    if (Status st = MakeBodyContactGoals(body_model, body, out.motion, body_data); !st.ok()) return st;
    body_first = plan.size() - static_cast<size_t>(out.body.goals);
  }
  if (settings.body.whole_body) {
    if (Status st = HoldWithBody(body_model, plan, &out.motion, body_data); !st.ok()) return st;
  }
  GoalFrames limb_frames;
  IndexGoalFrames(plan, &limb_frames, nullptr);
  // A held knee before its leg's planted foot at a frame: the thigh turns the knee onto the
  // floor, then the foot's two-bone solve keeps that swivel.
  for (auto& [f, active] : limb_frames) {
    std::stable_partition(active.begin(), active.end(), [&](int gi) {
      return static_cast<size_t>(gi) >= body_first && plan[gi].solver == GoalSolver::kChain;
    });
  }

  // Spine assist.
  const LimbRig rig{&tgt, &tmap, &out.chains, &ctx.setup.source_of_target, &src_motion, forward};
  const LimbSolveSettings limb_settings{settings.mode, settings.spine_limit_rad, settings.clavicle_limit_rad,
                                        settings.reach_tolerance_m};
  LimbScratch scratch;
  scratch.pose = &ctx.pose;
  scratch.dls = &ctx.dls;
  scratch.interpolate = &ctx.interpolate;
  ChainAnchors anchors;
  if (settings.spine_assist) {
    if (Status st = SpineAssist(rig, limb_settings, limb_frames, {&plan, &out.motion, &anchors, &scratch, nullptr});
        !st.ok())
      return st;
  }

  // Gaze.
  GazeRig gaze_rig;
  if (!request.gaze.empty()) {
    Result<GazeRig> gr = MakeGazeRig(tgt, tmap, request.line_of_sight);
    if (!gr.ok()) return gr.status;
    gaze_rig = gr.value;
    ChainKeys keys = KeysOf(rig, ChainKind::kNeckHead);
    const GazeModel gaze_model{tgt, gaze_rig, settings.neck_share, src_motion, settings.mode};
    if (Status st =
            SolveGazeGoals(gaze_model, request.gaze, {&out.motion, &keys, &ctx.pose, &ctx.interpolate, &out.warnings});
        !st.ok()) {
      return st;
    }
    anchors[static_cast<int>(ChainKind::kNeckHead)] = keys.frames;
  }

  // Limbs; then surface goals out of reach move on their surface, and the limbs are solved
  // again from the same start (the copy only where a goal has a surface).
  AssignPasses(tgt, out.chains, &plan);
  const bool surfaces =
      std::any_of(plan.begin(), plan.end(), [](const PlannedGoal& pg) { return !pg.goal.surface_ms.empty(); });
  Motion before_limbs;
  ChainAnchors anchors_before_limbs;
  if (surfaces) {
    before_limbs = out.motion;
    anchors_before_limbs = anchors;
  }
  if (Status st = SolveLimbs(rig, limb_settings, limb_frames, {&plan, &out.motion, &anchors, &scratch, &out.warnings});
      !st.ok()) {
    return st;
  }
  if (surfaces) {
    bool moved = false;
    if (Status st = SlideOnSurfaces(tgt, out.motion, settings.reach_tolerance_m, {&plan, &moved, &out.warnings});
        !st.ok()) {
      return st;
    }
    if (moved) {
      out.motion = std::move(before_limbs);
      anchors = std::move(anchors_before_limbs);
      for (PlannedGoal& pg : plan) pg.report.remaining_m = 0.0;
      std::vector<std::string> again;  // the first solve's warnings already said it
      if (Status st = SolveLimbs(rig, limb_settings, limb_frames, {&plan, &out.motion, &anchors, &scratch, &again});
          !st.ok()) {
        return st;
      }
    }
  }

  // Clearance.
  if (settings.clearance.enabled && !request.obstacles.empty()) {
    const ClearanceModel clearance{rig, limb_settings, settings.clearance, request.obstacles, plan};
    if (Status st = KeepClear(clearance, {&out.motion, &anchors, &scratch, &out.clearance, &out.warnings}); !st.ok()) {
      return st;
    }
  }

  // Report (the contact goals measured per limb, not as goals).
  std::vector<PlannedGoal> body_goals(std::make_move_iterator(plan.begin() + static_cast<std::ptrdiff_t>(body_first)),
                                      std::make_move_iterator(plan.end()));
  plan.resize(body_first);
  const ReportModel report{tgt, ctx.setup, src_motion, out.motion, settings.reach_tolerance_m};
  MeasureGoals(report, &plan, {&ctx.pose, &ctx.transfer, &out.feet.plant_error_m, &out.warnings});
  out.goals.clear();
  for (size_t i = 0; i < request.goals.size(); ++i) out.goals.push_back(plan[i].report);
  if (out.feet.measured) {
    if (Status st = MeasureFeet(feet_model, plant, out.motion, &out.feet); !st.ok()) return st;
  }
  if (Status st = MeasureBodyContacts(body, body_goals, out.motion, &out.body); !st.ok()) return st;
  out.gaze = MeasureGaze(report, gaze_rig, request.gaze, {&ctx.pose, &ctx.transfer, nullptr, nullptr});
  return TrackCarried(tgt, out.motion, request.carried, &out.carried);
}

}  // namespace mimic
