#include "stages/root_goals.h"

#include <algorithm>

#include "mimic/base/math.h"

namespace mimic {

using Eigen::Quaterniond;
using Eigen::Vector3d;

void ApplyRootGoals(const RootGoalsModel& model, Motion* motion, FramePose* pose, std::vector<std::string>* warnings) {
  const Skeleton& tgt = model.target;
  const Motion& src_motion = model.source_motion;
  const std::vector<PlannedGoal>& plan = model.plan;
  const GoalFrames& root_frames = model.root_frames;
  if (root_frames.empty()) return;
  const int nf = src_motion.num_frames, nt = tgt.num_joints();
  std::vector<int> frames;
  std::vector<Vector3d> deltas;
  for (const auto& [f, active] : root_frames) {
    if (active.size() > 1) warnings->push_back("several root goals at frame " + std::to_string(f) + "; the last wins");
    LoadFrame(*motion, f, pose, tgt);
    const EffectorGoal& g = plan[active.back()].goal;
    const Vector3d point = PointOnJoint(*pose, 0, g.effector_offset_ls);
    frames.push_back(f);
    deltas.push_back(GoalLocation(g, pose->positions_ms.data(), pose->rotations_ms.data()) - point);
  }
  std::vector<double> travel(nf, 0.0);
  for (int f = 1; f < nf; ++f)
    travel[f] = travel[f - 1] + (src_motion.translation(f, 0) - src_motion.translation(f - 1, 0)).norm();
  const Quaterniond to_local = tgt.rest_rotations_ls[0].conjugate();
  const double ease = src_motion.fps;  // frames: one second
  size_t k = 0;
  for (int f = 0; f < nf; ++f) {
    while (k + 1 < frames.size() && frames[k + 1] <= f) ++k;
    Vector3d d;
    if (f <= frames.front()) {
      d = deltas.front() * Smoothstep(1.0 - (frames.front() - f) / ease);
    } else if (k + 1 >= frames.size()) {
      d = deltas.back() * Smoothstep(1.0 - (f - frames.back()) / ease);
    } else {
      const double span = travel[frames[k + 1]] - travel[frames[k]];
      const double s_hat = span > 1e-9 ? (travel[f] - travel[frames[k]]) / span
                                       : static_cast<double>(f - frames[k]) / (frames[k + 1] - frames[k]);
      d = (1.0 - s_hat) * deltas[k] + s_hat * deltas[k + 1];
    }
    motion->translations[static_cast<size_t>(f) * nt] += to_local * d;
  }
}

}  // namespace mimic
