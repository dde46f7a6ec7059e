#include "mimic/abstraction/abstraction.h"

#include <utility>

namespace mimic {

Status Abstract(const Skeleton& skeleton, const PoseTrack& track, double fps, const std::vector<Sensor>& sensors,
                const std::vector<TagSite>& tags, const AbstractionSettings& settings, AbstractionContext* ctx,
                AbstractionResult* out) {
  if (settings.find_gaze) {
    if (Status s = ValidateGazeSettings(settings.gaze); !s.ok()) return s;
  }
  ConstraintResult& cr = ctx->scratch_result;
  if (Status s =
          FindSpatialConstraints(skeleton, track, fps, sensors, tags, settings.constraints, &ctx->constraints, &cr);
      !s.ok()) {
    return s;
  }
  out->warnings.clear();
  out->gaze.clear();
  out->gaze_analysis.constraints.clear();
  out->gaze_analysis.extrema.clear();
  if (settings.find_gaze) {
    LineOfSight sight = settings.line_of_sight;
    bool have_sight = sight.head >= 0;
    if (!have_sight) {
      Result<LineOfSight> found = FindLineOfSight(skeleton);
      if (found.ok()) {
        sight = found.value;
        have_sight = true;
      } else {
        out->warnings.push_back("gaze skipped: " + found.status.message);
      }
    }
    if (have_sight) {
      if (Status s = FindGazeConstraints(skeleton, track, fps, sight, tags, cr.tags, settings.gaze, &ctx->gaze,
                                         &out->gaze_analysis);
          !s.ok()) {
        return s;
      }
      out->gaze = out->gaze_analysis.constraints;
    }
    out->line_of_sight = sight;
  }
  // Swap rather than copy: the context keeps the old buffers for the next clip.
  std::swap(out->constraints, cr.constraints);
  std::swap(out->carries, cr.carries);
  std::swap(out->near_misses, cr.near_misses);
  std::swap(out->sensors, cr.sensors);
  std::swap(out->tags, cr.tags);
  return Status::Ok();
}

Status Abstract(const Skeleton& skeleton, const Motion& motion, const std::vector<Sensor>& sensors,
                const std::vector<TagSite>& tags, const AbstractionSettings& settings, AbstractionContext* ctx,
                AbstractionResult* out) {
  // Abstraction reads the sensors' joints, the SELF sites' bones and the line of sight's head
  // and eyes: forward kinematics of those chains only (a few of a rig's joints).
  std::vector<int> joints;
  for (const Sensor& sensor : sensors) joints.push_back(sensor.joint);
  for (const TagSite& tag : tags) {
    if (tag.type == TagType::kSelf) joints.push_back(tag.bone);
  }
  if (settings.find_gaze) {
    LineOfSight sight = settings.line_of_sight;
    if (sight.head < 0) {
      Result<LineOfSight> found = FindLineOfSight(skeleton);
      if (found.ok()) sight = found.value;
    }
    if (sight.head >= 0) joints.push_back(sight.head);
    joints.insert(joints.end(), sight.eyes.begin(), sight.eyes.end());
  }
  const int nj = skeleton.num_joints();
  for (int& j : joints) {
    if (j < 0 || j >= nj) j = 0;  // bad indices are refused below, by the validation of each stage
  }
  if (Status s = ForwardKinematicsSubset(skeleton, motion, joints, &ctx->track); !s.ok()) return s;
  return Abstract(skeleton, ctx->track, motion.fps, sensors, tags, settings, ctx, out);
}

}  // namespace mimic
