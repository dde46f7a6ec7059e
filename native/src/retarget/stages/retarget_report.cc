#include "stages/retarget_report.h"

#include <algorithm>

#include "mimic/rig/kinematics.h"

namespace mimic {

using Eigen::Quaterniond;
using Eigen::Vector3d;

void NaiveFrame(const ReportModel& model, int frame, TransferScratch* scratch, FramePose* pose) {
  NaiveCopyFrame(model.setup, model.source_motion, model.target, scratch, frame, pose->rotations.data(),
                 pose->translations.data());
  pose->Update(model.target);
}

void MeasureGoals(const ReportModel& model, std::vector<PlannedGoal>* plan, ReportData data) {
  const Skeleton& tgt = model.target;
  const Motion& result = model.result;
  FramePose* pose = data.pose;
  double* plant_error_m = data.plant_error_m;
  FramePose naive;
  naive.Resize(tgt.num_joints());
  GoalReads reads;
  const std::vector<int>* goal_reads = nullptr;
  for (size_t i = 0; i < plan->size(); ++i) {
    PlannedGoal& pg = (*plan)[i];
    const EffectorGoal& g = pg.goal;
    GoalReport& rep = pg.report;
    const EffectorGoal* before = i == 0 ? nullptr : &(*plan)[i - 1].goal;
    if (!before || g.effector != before->effector || g.kind != before->kind ||
        g.relative_joint != before->relative_joint) {
      goal_reads = &JointsRead(tgt, *plan, {static_cast<int>(i)}, &reads);  // planted goals come in runs of one foot
    }
    for (int f = g.first(); f <= g.last(); ++f) {
      LoadFrameJoints(result, f, pose, tgt, *goal_reads);
      const Vector3d p = PointOnJoint(*pose, g.effector, g.effector_offset_ls);
      rep.error_after_m = std::max(rep.error_after_m,
                                   (p - GoalLocation(g, pose->positions_ms.data(), pose->rotations_ms.data())).norm());
      if (pg.planted) continue;  // only its error after is reported (plant_error)
      NaiveFrame(model, f, data.scratch, &naive);
      const Vector3d q = PointOnJoint(naive, g.effector, g.effector_offset_ls);
      rep.error_before_m = std::max(rep.error_before_m,
                                    (q - GoalLocation(g, naive.positions_ms.data(), naive.rotations_ms.data())).norm());
    }
    rep.reached = rep.error_after_m <= model.reach_tolerance_m;
    if (pg.planted) {
      *plant_error_m = std::max(*plant_error_m, rep.error_after_m);
      continue;
    }
    if (!rep.reached && pg.solver != GoalSolver::kNone) {
      data.warnings->push_back("goal " + std::to_string(i) + " ('" + tgt.names[g.effector] + "' at frame " +
                               std::to_string(g.frame) + "): out of reach, " + std::to_string(rep.error_after_m) +
                               " m short");
    }
  }
}

std::vector<GazeReport> MeasureGaze(const ReportModel& model, const GazeRig& rig, const std::vector<GazeGoal>& gaze,
                                    ReportData data) {
  const Skeleton& tgt = model.target;
  FramePose* pose = data.pose;
  FramePose naive;
  naive.Resize(tgt.num_joints());
  std::vector<GazeReport> out(gaze.size(), GazeReport());
  for (size_t i = 0; i < gaze.size(); ++i) {
    LoadFrame(model.result, gaze[i].frame, pose, tgt);
    out[i].error_after_deg = GazeErrorDeg(rig, *pose, gaze[i].point_ms);
    NaiveFrame(model, gaze[i].frame, data.scratch, &naive);
    out[i].error_before_deg = GazeErrorDeg(rig, naive, gaze[i].point_ms);
  }
  return out;
}

Status TrackCarried(const Skeleton& tgt, const Motion& motion, const std::vector<CarriedObject>& carried,
                    std::vector<CarriedTrack>* out) {
  out->assign(carried.size(), CarriedTrack());
  if (carried.empty()) return Status::Ok();
  const int nf = motion.num_frames;
  for (CarriedTrack& c : *out) {
    c.positions_ms.resize(nf);
    c.rotations_ms.resize(nf);
  }
  // Only the carrying hands are read: FK of their chains, a subset track.
  std::vector<int> effectors;
  for (const CarriedObject& o : carried) effectors.push_back(o.effector);
  PoseTrack track;
  if (Status st = ForwardKinematicsSubsetUnchecked(tgt, motion, effectors, &track); !st.ok()) return st;
  for (int f = 0; f < nf; ++f) {
    for (size_t i = 0; i < carried.size(); ++i) {
      const CarriedObject& o = carried[i];
      const Vector3d p = track.position(f, o.effector);
      const Quaterniond r = track.rotation(f, o.effector);
      (*out)[i].positions_ms[f] = p + r * o.offset_position_ls;
      (*out)[i].rotations_ms[f] = (r * o.offset_rotation_ls.normalized()).normalized();
    }
  }
  for (size_t i = 0; i < carried.size(); ++i) {
    const CarriedObject& o = carried[i];
    CarriedTrack& c = (*out)[i];
    // Waits where it will be grasped; stays where it was put down.
    for (int f = 0; f < o.grasp_frame; ++f) {
      c.positions_ms[f] = c.positions_ms[o.grasp_frame];
      c.rotations_ms[f] = c.rotations_ms[o.grasp_frame];
    }
    if (o.release_frame < 0) continue;
    for (int f = o.release_frame + 1; f < nf; ++f) {
      c.positions_ms[f] = c.positions_ms[o.release_frame];
      c.rotations_ms[f] = c.rotations_ms[o.release_frame];
    }
  }
  return Status::Ok();
}

}  // namespace mimic
