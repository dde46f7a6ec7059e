#include "stages/goal_plan.h"

#include <algorithm>
#include <array>

#include "mimic/rig/kinematics.h"

namespace mimic {

using Eigen::Quaterniond;
using Eigen::Vector3d;

Vector3d GoalLocation(const EffectorGoal& goal, const Vector3d* positions_ms, const Quaterniond* rotations_ms) {
  if (goal.kind == GoalLocationKind::kAbsolute) return goal.location_ms;
  return positions_ms[goal.relative_joint] + rotations_ms[goal.relative_joint] * goal.relative_offset_ls;
}

Limb LimbOf(const Skeleton& s, const BoneMap& map, int effector) {
  const Role ends[4] = {Role::kLeftHand, Role::kRightHand, Role::kLeftFoot, Role::kRightFoot};
  for (int k = 0; k < 4; ++k) {
    const int e = map[ends[k]];
    if (e < 0 || !s.IsAncestorOrSelf(e, effector)) continue;
    Limb l;
    l.arm = k < 2;
    l.end = e;
    if (k == 0) {
      l.upper = map[Role::kLeftUpperArm];
      l.lower = map[Role::kLeftForearm];
      l.clavicle = map[Role::kLeftClavicle];
      l.chain = ChainKind::kLeftArm;
    }
    if (k == 1) {
      l.upper = map[Role::kRightUpperArm];
      l.lower = map[Role::kRightForearm];
      l.clavicle = map[Role::kRightClavicle];
      l.chain = ChainKind::kRightArm;
    }
    if (k == 2) {
      l.upper = map[Role::kLeftThigh];
      l.lower = map[Role::kLeftShin];
      l.chain = ChainKind::kLeftLeg;
    }
    if (k == 3) {
      l.upper = map[Role::kRightThigh];
      l.lower = map[Role::kRightShin];
      l.chain = ChainKind::kRightLeg;
    }
    if (l.upper >= 0 && l.lower >= 0) return l;
  }
  return Limb{};
}

void PlanGoals(const GoalPlanModel& model, const std::vector<EffectorGoal>& goals, std::vector<PlannedGoal>* plan,
               std::vector<std::string>* warnings) {
  const Skeleton& tgt = model.target;
  const BoneMap& tmap = model.target_map;
  const ChainDecomposition& chains = model.chains;
  const double chain_limit_rad = model.chain_limit_rad;
  plan->assign(goals.size(), PlannedGoal());
  for (size_t i = 0; i < goals.size(); ++i) {
    PlannedGoal& pg = (*plan)[i];
    const EffectorGoal& g = pg.goal = goals[i];
    pg.limb = LimbOf(tgt, tmap, g.effector);
    if (pg.limb.upper >= 0) {
      pg.solver = GoalSolver::kLimb;
    } else if (g.effector == 0) {
      pg.solver = GoalSolver::kRoot;
    } else {
      // Up to four ancestors within the effector's own chain, so other chains' keys stand.
      const int chain = chains.chain_of_joint[g.effector];
      for (int p = tgt.parents[g.effector]; p > 0 && pg.chain_dls.size() < 4 && chains.chain_of_joint[p] == chain;
           p = tgt.parents[p]) {
        pg.chain_dls.push_back({p, chain_limit_rad, 1.0});
      }
      if (!pg.chain_dls.empty()) pg.solver = GoalSolver::kChain;
      pg.limb.chain = static_cast<ChainKind>(chain);
    }
    const std::string who = "goal " + std::to_string(i);
    if (pg.solver == GoalSolver::kNone) {
      warnings->push_back(who + ": effector '" + tgt.names[g.effector] +
                          "' has no joint above it to move; left as mapped");
      continue;
    }
    if (g.keep_orientation && pg.solver != GoalSolver::kLimb) {
      warnings->push_back(who + ": orientation is kept only for hands and feet");
    }
  }
}

void IndexGoalFrames(const std::vector<PlannedGoal>& plan, GoalFrames* limb_frames, GoalFrames* root_frames) {
  if (limb_frames) limb_frames->clear();
  if (root_frames) root_frames->clear();
  for (size_t i = 0; i < plan.size(); ++i) {
    const PlannedGoal& pg = plan[i];
    if (pg.solver == GoalSolver::kNone) continue;
    GoalFrames* frames = pg.solver == GoalSolver::kRoot ? root_frames : limb_frames;
    if (!frames) continue;
    for (int f = pg.goal.first(); f <= pg.goal.last(); ++f) (*frames)[f].push_back(static_cast<int>(i));
  }
  if (!limb_frames) return;
  for (auto& [f, active] : *limb_frames) {
    std::stable_sort(active.begin(), active.end(), [&](int a, int b) { return plan[a].goal.kind < plan[b].goal.kind; });
  }
}

void AssignPasses(const Skeleton& tgt, const ChainDecomposition& chains, std::vector<PlannedGoal>* plan) {
  std::array<bool, kChainCount> driven{};
  for (const PlannedGoal& pg : *plan) {
    if (pg.solver == GoalSolver::kLimb || pg.solver == GoalSolver::kChain)
      driven[static_cast<int>(pg.limb.chain)] = true;
  }
  for (PlannedGoal& pg : *plan) {
    pg.pass = 0;
    if (pg.goal.kind != GoalLocationKind::kRelative) continue;
    for (int p = pg.goal.relative_joint; p >= 0; p = tgt.parents[p]) {
      const int c = chains.chain_of_joint[p];
      if (driven[c] && c != static_cast<int>(pg.limb.chain)) pg.pass = 1;
    }
  }
}

const std::vector<int>& JointsRead(const Skeleton& tgt, const std::vector<PlannedGoal>& plan,
                                   const std::vector<int>& active, GoalReads* scratch) {
  scratch->listed.clear();
  for (int gi : active) {
    const EffectorGoal& g = plan[gi].goal;
    scratch->listed.push_back(g.effector);
    if (g.kind == GoalLocationKind::kRelative) scratch->listed.push_back(g.relative_joint);
  }
  scratch->joints = JointsWithAncestors(tgt, scratch->listed);
  return scratch->joints;
}

IkTarget LimbTarget(const PlannedGoal& pg, const FramePose& p) {
  const EffectorGoal& g = pg.goal;
  const Limb& l = pg.limb;
  IkTarget t;
  t.effector = l.end;
  const Vector3d point = PointOnJoint(p, g.effector, g.effector_offset_ls);
  t.offset_ls = p.rotations_ms[l.end].conjugate() * (point - p.positions_ms[l.end]);
  t.position_ms = GoalLocation(g, p.positions_ms.data(), p.rotations_ms.data());
  if (g.keep_orientation) {
    t.has_orientation = true;
    t.orientation_ms =
        (g.orientation_ms.normalized() * (p.rotations_ms[g.effector].conjugate() * p.rotations_ms[l.end])).normalized();
  }
  return t;
}

double LimbReach(const Limb& l, const std::vector<Vector3d>& heads) {
  return (heads[l.lower] - heads[l.upper]).norm() + (heads[l.end] - heads[l.lower]).norm();
}

Vector3d LimbPole(bool arm, const Vector3d& forward_ms) {
  return arm ? Vector3d(-Vector3d::UnitZ() - 0.5 * forward_ms) : forward_ms;
}

}  // namespace mimic
