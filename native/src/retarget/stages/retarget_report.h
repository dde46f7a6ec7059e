// The retarget report (the last stage): every goal is re-measured through forward kinematics
// of the result (and of the naive copy for error_before), gaze errors likewise, and carried
// objects are placed per frame on the result.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "mimic/base/status.h"
#include "mimic/retarget/retarget.h"
#include "mimic/retarget/transfer.h"
#include "mimic/rig/ik.h"
#include "mimic/rig/motion.h"
#include "mimic/rig/skeleton.h"
#include "stages/gaze_solve.h"
#include "stages/goal_plan.h"

namespace mimic {

// What the report reads: the target, the transfer (for the naive copy), the source and the
// result; a goal within reach_tolerance_m is reached.
struct ReportModel {
  const Skeleton& target;
  const TransferSetup& setup;
  const Motion& source_motion;
  const Motion& result;
  double reach_tolerance_m;
};

// Scratch of the report's measures (`scratch`: the TransferScratch the transfer filled), the
// planted goals' largest error and the warnings.
struct ReportData {
  FramePose* pose;
  TransferScratch* scratch;
  double* plant_error_m;
  std::vector<std::string>* warnings;
};

// The naive copy of one frame (NaiveCopyFrame, then FK) into `pose`: what "before" measures.
void NaiveFrame(const ReportModel& model, int frame, TransferScratch* scratch, FramePose* pose);

// Each goal's error after (result FK) and, for the caller's goals, before (naive copy), max
// over its hold; reached against `reach_tolerance_m`; a warning per unreached, solvable
// caller's goal. Planted goals only raise *plant_error_m (their largest error after).
void MeasureGoals(const ReportModel& model, std::vector<PlannedGoal>* plan, ReportData data);

// Gaze errors of the result and of the naive copy at each gaze frame.
std::vector<GazeReport> MeasureGaze(const ReportModel& model, const GazeRig& rig, const std::vector<GazeGoal>& gaze,
                                    ReportData data);

// Carried objects per frame on `motion` (FK of the carrying effectors only): waiting where they
// are grasped, following the effector, staying where they are put down.
Status TrackCarried(const Skeleton& target, const Motion& motion, const std::vector<CarriedObject>& carried,
                    std::vector<CarriedTrack>* out);

}  // namespace mimic
