// Clearance (the retarget stage after the limbs; beyond the paper, §8 leaves it open): FK of
// the result; a run of frames where a hand's point is inside an obstacle box (a tagged
// figure; not the one the hand is constrained to during that goal's hold) gets a waypoint at
// its deepest frame, pushed out along the nearest face's normal plus a margin; the arm is
// solved there and re-interpolated between its existing keys and the waypoints (constraint
// keys are kept exactly); repeated a few times.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "mimic/abstraction/tags.h"
#include "mimic/base/status.h"
#include "mimic/retarget/retarget.h"
#include "mimic/rig/motion.h"
#include "stages/goal_plan.h"
#include "stages/limb_solve.h"

namespace mimic {

// Refuses a box that is not finite, has a non-unit rotation or a half extent <= 0, or an
// unordered or negative frame range; the message names obstacle `index`.
Status ValidateObstacle(const Obstacle& obstacle, int index);

// Checked when clearance is enabled.
Status ValidateClearanceSettings(const ClearanceSettings& settings);

// Depth of `p_ms` inside the box (> 0 inside, metres) and the outward normal of the nearest
// face (may be null).
double BoxDepth(const OrientedBox& box, const Eigen::Vector3d& p_ms, Eigen::Vector3d* normal_ms);

// The stage, over the mapped hands of `rig`: `plan` says which (hand, obstacle) frames are
// excused (a goal with that obstacle, on that arm, during its hold); `anchors` are the arms'
// keys so far (kept, and extended by the waypoints). Warns when a hand stays inside.
struct ClearanceModel {
  const LimbRig& rig;
  const LimbSolveSettings& limb_settings;
  const ClearanceSettings& settings;
  const std::vector<Obstacle>& obstacles;
  const std::vector<PlannedGoal>& plan;
};
struct ClearanceData {
  Motion* motion;
  ChainAnchors* anchors;
  LimbScratch* scratch;
  ClearanceReport* report;
  std::vector<std::string>* warnings;
};
Status KeepClear(const ClearanceModel& model, ClearanceData data);

}  // namespace mimic
