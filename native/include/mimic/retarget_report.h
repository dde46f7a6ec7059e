// The retarget report (the last stage): every goal is re-measured through forward kinematics
// of the result (and of the naive copy for error_before), gaze errors likewise, and carried
// objects are placed per frame on the result.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "mimic/gaze_solve.h"
#include "mimic/goal_plan.h"
#include "mimic/ik.h"
#include "mimic/motion.h"
#include "mimic/skeleton.h"
#include "mimic/status.h"
#include "mimic/transfer.h"

namespace mimic {

// A MOBILE object carried by the target: it waits where the target grasps it, follows the
// effector with the grasp offset from grasp_frame to release_frame, then stays put.
struct CarriedObject {
  int effector = -1;  // target joint
  int grasp_frame = -1;
  int release_frame = -1;  // -1: carried to the end of the clip
  // The object's frame in the effector's frame (metres; unit quaternion).
  Eigen::Vector3d offset_position_ls = Eigen::Vector3d::Zero();
  Eigen::Quaterniond offset_rotation_ls = Eigen::Quaterniond::Identity();
};

struct CarriedTrack {
  std::vector<Eigen::Vector3d> positions_ms;     // per frame, metres
  std::vector<Eigen::Quaterniond> rotations_ms;  // per frame
};

// The naive copy of one frame (NaiveCopyFrame, then FK) into `pose`: what "before" measures.
// `scratch` is the TransferScratch the transfer filled.
void NaiveFrame(const TransferSetup& setup, const Motion& source_motion, const Skeleton& target, int frame,
                TransferScratch* scratch, FramePose* pose);

// Each goal's error after (result FK) and, for the caller's goals, before (naive copy), max
// over its hold; reached against `reach_tolerance_m`; a warning per unreached, solvable
// caller's goal. Planted goals only raise *plant_error_m (their largest error after).
void MeasureGoals(const Skeleton& target, const TransferSetup& setup, const Motion& source_motion, const Motion& result,
                  double reach_tolerance_m, std::vector<PlannedGoal>* plan, FramePose* pose, TransferScratch* scratch,
                  double* plant_error_m, std::vector<std::string>* warnings);

// Gaze errors of the result and of the naive copy at each gaze frame.
void MeasureGaze(const Skeleton& target, const TransferSetup& setup, const Motion& source_motion, const Motion& result,
                 const GazeRig& rig, const std::vector<GazeGoal>& gaze, FramePose* pose, TransferScratch* scratch,
                 std::vector<GazeReport>* out);

// Carried objects per frame on `motion` (FK of the carrying effectors only): waiting where they
// are grasped, following the effector, staying where they are put down.
Status TrackCarried(const Skeleton& target, const Motion& motion, const std::vector<CarriedObject>& carried,
                    std::vector<CarriedTrack>* out);

}  // namespace mimic
