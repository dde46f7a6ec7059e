// Abstraction of one clip (paper §3, §4, §6; docs/spec.md §3): the single entry the add-on calls.
//
//   sensors' trajectories -> stops (zero-crossings) -> proximity to tag sites -> spatial
//   constraints (hold intervals, grasp/release, SELF locations bone-relative)
//   head's line of sight -> fixations -> ray vs tag figures -> gaze constraints
#pragma once

#include <string>
#include <vector>

#include "mimic/abstraction/constraints.h"
#include "mimic/abstraction/gaze.h"
#include "mimic/abstraction/tags.h"
#include "mimic/base/status.h"
#include "mimic/rig/kinematics.h"
#include "mimic/rig/motion.h"
#include "mimic/rig/skeleton.h"

namespace mimic {

struct AbstractionSettings {
  ConstraintSettings constraints;
  GazeSettings gaze;
  bool find_gaze = true;  // off: no line of sight needed, gaze list empty
  // Line of sight; head < 0 derives it from the rig (FindLineOfSight).
  LineOfSight line_of_sight{-1, {}, Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, -1.0, 0.0)};
};

struct AbstractionResult {
  std::vector<SpatialConstraint> constraints;
  std::vector<GazeConstraint> gaze;
  std::vector<CarryInterval> carries;
  std::vector<NearMiss> near_misses;    // tags with no constraint: each sensor's closest approach
  std::vector<SensorAnalysis> sensors;  // per sensor: filtered trajectory and speed extrema
  GazeResult gaze_analysis;             // filtered direction and angular speed extrema
  TagTrack tags;                        // per-frame tag site poses, carries applied
  LineOfSight line_of_sight;            // the one used (derived or given)
  std::vector<std::string> warnings;    // e.g. gaze skipped because the rig has no head
};

struct AbstractionContext {
  ConstraintContext constraints;
  GazeContext gaze;
  ConstraintResult scratch_result;
  PoseTrack track;  // used by the Motion overload
};

// `track`: every frame's joint transforms of the source (ForwardKinematics), at `fps`.
// Validates all inputs before any work and returns why it refused.
Status Abstract(const Skeleton& skeleton, const PoseTrack& track, double fps, const std::vector<Sensor>& sensors,
                const std::vector<TagSite>& tags, const AbstractionSettings& settings, AbstractionContext* context,
                AbstractionResult* out);

// Same, running forward kinematics of `motion` first.
Status Abstract(const Skeleton& skeleton, const Motion& motion, const std::vector<Sensor>& sensors,
                const std::vector<TagSite>& tags, const AbstractionSettings& settings, AbstractionContext* context,
                AbstractionResult* out);

}  // namespace mimic
