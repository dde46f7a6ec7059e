#include "mimic/abstraction.h"

#include <utility>

namespace mimic {

Status Abstract(const Skeleton& skeleton, const PoseTrack& track, double fps, const std::vector<Sensor>& sensors,
                const std::vector<TagSite>& tags, const AbstractionSettings& settings, AbstractionContext* ctx,
                AbstractionResult* out) {
  if (settings.find_gaze) {
    if (Status s = ValidateGazeSettings(settings.gaze); !s.ok()) return s;
  }
  ConstraintResult& cr = ctx->scratch_result;
  if (Status s = FindSpatialConstraints(skeleton, track, fps, sensors, tags, settings.constraints, &ctx->constraints,
                                        &cr);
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
  std::swap(out->sensors, cr.sensors);
  std::swap(out->tags, cr.tags);
  return Status::Ok();
}

Status Abstract(const Skeleton& skeleton, const Motion& motion, const std::vector<Sensor>& sensors,
                const std::vector<TagSite>& tags, const AbstractionSettings& settings, AbstractionContext* ctx,
                AbstractionResult* out) {
  if (Status s = ForwardKinematics(skeleton, motion, &ctx->track); !s.ok()) return s;
  return Abstract(skeleton, ctx->track, motion.fps, sensors, tags, settings, ctx, out);
}

}  // namespace mimic
