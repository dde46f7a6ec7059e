// Clearance (retarget stage 8, after the limbs; beyond the paper, §8 leaves it open): FK of
// the result; a run of frames where a hand's point is inside an obstacle box (a tagged
// figure; not the one the hand is constrained to during that goal's hold) gets a waypoint at
// its deepest frame, pushed out along the nearest face's normal plus a margin; the arm is
// solved there and re-interpolated between its existing keys and the waypoints (constraint
// keys are kept exactly); repeated a few times.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "mimic/goal_plan.h"
#include "mimic/limb_solve.h"
#include "mimic/motion.h"
#include "mimic/status.h"
#include "mimic/tags.h"

namespace mimic {

// An oriented box the hands keep out of (a tagged figure's bounding box, model space: centre
// and half extents in metres, half extents > 0 on every axis), static over
// [first_frame, last_frame] (last_frame -1 = to the clip's end).
struct Obstacle {
  OrientedBox box_ms;
  int first_frame = 0;
  int last_frame = -1;
};

// Refuses a box that is not finite, has a non-unit rotation or a half extent <= 0, or an
// unordered or negative frame range; the message names obstacle `index`.
Status ValidateObstacle(const Obstacle& obstacle, int index);

struct ClearanceSettings {
  bool enabled = false;     // the add-on's default is on (pipeline.Settings.clearance)
  double margin_m = 0.015;  // waypoints sit this far outside the face, >= 0
  int max_iterations = 6;   // >= 0
};

// Checked when clearance is enabled.
Status ValidateClearanceSettings(const ClearanceSettings& settings);

struct ClearanceReport {
  bool checked = false;
  int frames_inside_before = 0, frames_inside_after = 0;  // (hand, obstacle, frame) triples
  double depth_before_m = 0.0, depth_after_m = 0.0;       // deepest inside any box
  int waypoints = 0;
  int iterations = 0;
};

// Depth of `p_ms` inside the box (> 0 inside, metres) and the outward normal of the nearest
// face (may be null).
double BoxDepth(const OrientedBox& box, const Eigen::Vector3d& p_ms, Eigen::Vector3d* normal_ms);

// The stage, over the mapped hands of `rig`: `plan` says which (hand, obstacle) frames are
// excused (a goal with that obstacle, on that arm, during its hold); `anchors` are the arms'
// keys so far (kept, and extended by the waypoints). Warns when a hand stays inside.
Status KeepClear(const LimbRig& rig, const LimbSolveSettings& limb_settings, const ClearanceSettings& settings,
                 const std::vector<Obstacle>& obstacles, const std::vector<PlannedGoal>& plan, Motion* motion,
                 ChainAnchors* anchors, LimbScratch* scratch, ClearanceReport* report,
                 std::vector<std::string>* warnings);

}  // namespace mimic
