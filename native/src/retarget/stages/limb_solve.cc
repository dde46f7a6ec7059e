#include "stages/limb_solve.h"

#include <algorithm>

#include "mimic/base/parallel.h"
#include "mimic/rig/kinematics.h"

namespace mimic {
namespace {

using Eigen::Vector3d;

// The spine joints each arm's shoulder hangs from (not bones the spine chain merely carries,
// e.g. breasts under the chest), side 0 left.
void ArmSpineJoints(const LimbRig& rig, double limit_rad, std::vector<DlsJoint> out[2]) {
  const std::vector<int>& spine = rig.chains->joints[static_cast<int>(ChainKind::kSpine)];
  for (int side = 0; side < 2; ++side) {
    const int upper = (*rig.target_map)[side == 0 ? Role::kLeftUpperArm : Role::kRightUpperArm];
    for (int j : spine) {
      if (upper >= 0 && rig.target->IsAncestorOrSelf(j, upper)) out[side].push_back({j, limit_rad, 2.0});
    }
  }
}

// One goal's limb at the loaded frame: two-bone, then clavicle DLS and two-bone again when out
// of reach. Returns the solve's report.
Status SolveLimbGoal(const LimbRig& rig, const LimbSolveSettings& settings, const PlannedGoal& pg, FramePose* pose,
                     DlsScratch* dls_scratch, IkReport* rep) {
  const Skeleton& tgt = *rig.target;
  const Limb& l = pg.limb;
  TwoBoneOptions tb;
  tb.tolerance_m = settings.reach_tolerance_m * 0.1;
  tb.fallback_pole_ms = LimbPole(l.arm, rig.forward_ms);
  if (Status s = SolveTwoBone(tgt, {l.upper, l.lower, l.end}, LimbTarget(pg, *pose), tb, pose, rep); !s.ok()) return s;
  if (rep->reached || !l.arm || l.clavicle < 0) return Status::Ok();
  // Out of reach: let the clavicle help (limited), then finish analytically.
  const std::vector<DlsJoint> dls = {
      {l.clavicle, settings.clavicle_limit_rad, 2.0}, {l.upper, 3.2, 1.0}, {l.lower, 3.2, 1.0}};
  if (Status s = SolveDls(tgt, dls, LimbTarget(pg, *pose), DlsOptions(), pose, rep, dls_scratch); !s.ok()) return s;
  return SolveTwoBone(tgt, {l.upper, l.lower, l.end}, LimbTarget(pg, *pose), tb, pose, rep);
}

// The goals of pass `pass` active at frame f (pose loaded for all of `active`); marks the
// chains they moved.
Status SolveFrame(const LimbRig& rig, const LimbSolveSettings& settings, int f, const std::vector<int>& active,
                  int pass, std::vector<PlannedGoal>* plan, LimbScratch* scratch,
                  std::array<bool, kChainCount>* touched, std::vector<std::string>* warnings) {
  FramePose* pose = scratch->pose;
  std::array<bool, kChainCount> by_chain_goal{};  // a chain goal (a held knee) set the limb up for a limb goal
  for (int gi : active) {
    PlannedGoal& pg = (*plan)[gi];
    if (pg.pass != pass) continue;
    const int c = static_cast<int>(pg.limb.chain);
    IkReport rep;
    if (pg.solver == GoalSolver::kChain) {
      IkTarget t;
      t.effector = pg.goal.effector;
      t.offset_ls = pg.goal.effector_offset_ls;
      t.position_ms = GoalLocation(pg.goal, pose->positions_ms.data(), pose->rotations_ms.data());
      if (Status s = SolveDls(*rig.target, pg.chain_dls, t, DlsOptions(), pose, &rep, scratch->dls); !s.ok()) return s;
    } else {
      if ((*touched)[c] && !by_chain_goal[c]) {
        warnings->push_back("goal " + std::to_string(gi) + ": another goal drives the same limb at frame " +
                            std::to_string(f) + "; the later one wins");
      }
      if (Status s = SolveLimbGoal(rig, settings, pg, pose, scratch->dls, &rep); !s.ok()) return s;
    }
    (*touched)[c] = true;
    by_chain_goal[c] = pg.solver == GoalSolver::kChain;
    pg.report.remaining_m = std::max(pg.report.remaining_m, rep.remaining_m);
  }
  return Status::Ok();
}

}  // namespace

ChainKeys KeysOf(const LimbRig& rig, ChainKind chain) {
  return ChainKeysFor(rig.chains->joints[static_cast<int>(chain)], *rig.source_of_target);
}

Status SpineAssist(const LimbRig& rig, const LimbSolveSettings& settings, const GoalFrames& limb_frames,
                   LimbData data) {
  std::vector<PlannedGoal>* plan = data.plan;
  Motion* motion = data.motion;
  ChainAnchors* anchors = data.anchors;
  LimbScratch* scratch = data.scratch;
  const Skeleton& tgt = *rig.target;
  const BoneMap& tmap = *rig.target_map;
  if (rig.chains->joints[static_cast<int>(ChainKind::kSpine)].empty() || limb_frames.empty()) return Status::Ok();
  FramePose& pose = *scratch->pose;
  std::vector<Vector3d> heads;
  std::vector<Eigen::Quaterniond> rests;
  RestPose(tgt, &heads, &rests);
  ChainKeys keys = KeysOf(rig, ChainKind::kSpine);
  std::vector<DlsJoint> arm_dls[2];
  ArmSpineJoints(rig, settings.spine_limit_rad, arm_dls);
  for (const auto& [f, active] : limb_frames) {
    if (std::none_of(active.begin(), active.end(), [&](int gi) { return (*plan)[gi].limb.arm; })) continue;
    LoadFrameJoints(*motion, f, &pose, tgt, JointsRead(tgt, *plan, active, &scratch->reads));
    bool moved = false;
    for (int gi : active) {
      PlannedGoal& pg = (*plan)[gi];
      const Limb& l = pg.limb;
      if (!l.arm) continue;
      const IkTarget t = LimbTarget(pg, pose);
      const Vector3d wrist =
          t.position_ms - (t.has_orientation ? t.orientation_ms : pose.rotations_ms[l.end]) * t.offset_ls;
      const Vector3d shoulder = pose.positions_ms[l.upper];
      const double reach = LimbReach(l, heads);
      if ((wrist - shoulder).norm() <= 0.995 * reach) continue;
      // Bring the shoulder to where the arm, slightly bent, reaches the wrist target.
      IkTarget st;
      st.effector = l.upper;
      st.position_ms = wrist + (shoulder - wrist).normalized() * 0.97 * reach;
      const std::vector<DlsJoint>& dls = arm_dls[l.upper == tmap[Role::kLeftUpperArm] ? 0 : 1];
      if (dls.empty()) continue;
      IkReport rep;
      if (Status s = SolveDls(tgt, dls, st, DlsOptions(), &pose, &rep, scratch->dls); !s.ok()) return s;
      moved = true;
      pg.report.spine_used = true;
    }
    if (moved) AddKey(&keys, f, pose.rotations.data());
  }
  if (keys.frames.empty()) return Status::Ok();
  if (Status st = InterpolateChain(keys, *rig.source, settings.mode, motion, scratch->interpolate); !st.ok()) return st;
  (*anchors)[static_cast<int>(ChainKind::kSpine)] = keys.frames;
  return Status::Ok();
}

Status SolveLimbs(const LimbRig& rig, const LimbSolveSettings& settings, const GoalFrames& limb_frames, LimbData data) {
  std::vector<PlannedGoal>* plan = data.plan;
  Motion* motion = data.motion;
  ChainAnchors* anchors = data.anchors;
  LimbScratch* scratch = data.scratch;
  std::vector<std::string>* warnings = data.warnings;
  const Skeleton& tgt = *rig.target;
  FramePose& pose = *scratch->pose;
  for (const int pass : {0, 1}) {
    std::array<ChainKeys, kChainCount> keys;
    for (int c = 0; c < kChainCount; ++c) {
      keys[c] = KeysOf(rig, static_cast<ChainKind>(c));
      keys[c].frames.reserve(limb_frames.size());  // untouched capacity costs no memory
      keys[c].rotations.reserve(limb_frames.size() * keys[c].joints.size());
    }
    for (const auto& [f, all_active] : limb_frames) {
      if (std::none_of(all_active.begin(), all_active.end(), [&](int gi) { return (*plan)[gi].pass == pass; }))
        continue;
      LoadFrameJoints(*motion, f, &pose, tgt, JointsRead(tgt, *plan, all_active, &scratch->reads));
      std::array<bool, kChainCount> touched{};
      if (Status st = SolveFrame(rig, settings, f, all_active, pass, plan, scratch, &touched, warnings); !st.ok())
        return st;
      for (int c = 0; c < kChainCount; ++c) {
        if (touched[c]) AddKey(&keys[c], f, pose.rotations.data());
      }
    }
    // The chains share no joint (ChainDecomposition): each one's interpolation reads and writes
    // only its own joints of the motion, so the chains are split between the cores.
    std::array<Status, kChainCount> status;
    ParallelRanges(kChainCount, 1, [&](int begin, int end) {
      InterpolateScratch own;
      InterpolateScratch* interpolate = begin == 0 ? scratch->interpolate : &own;
      for (int c = begin; c < end; ++c) {
        if (keys[c].frames.empty()) continue;
        // Earlier keys of this chain (gaze, spine, the first pass) stay as they are.
        MergeKeys((*anchors)[c], *motion, &keys[c]);
        status[c] = InterpolateChain(keys[c], *rig.source, settings.mode, motion, interpolate);
        if (status[c].ok()) (*anchors)[c] = keys[c].frames;
      }
    });
    for (const Status& st : status) {
      if (!st.ok()) return st;
    }
  }
  return Status::Ok();
}

}  // namespace mimic
