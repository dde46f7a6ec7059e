#include "mimic/rig/motion.h"

#include <cmath>
#include <string>

namespace mimic {

Motion Motion::Rest(int frames, int joints, double fps) {
  Motion m;
  m.ResetToRest(frames, joints, fps);
  return m;
}

void Motion::ResetToRest(int frames, int joints, double frames_per_second) {
  fps = frames_per_second;
  num_frames = frames;
  num_joints = joints;
  const size_t n = static_cast<size_t>(frames) * joints;
  translations.assign(n, Eigen::Vector3d::Zero());  // assign keeps the capacity
  rotations.assign(n, Eigen::Quaterniond::Identity());
}

Status Motion::Validate(const Skeleton& skeleton) const {
  if (!(fps > 0.0) || !std::isfinite(fps)) return Status::Invalid("motion fps must be positive");
  if (num_frames < 1) return Status::Invalid("motion has no frames");
  if (num_joints != skeleton.num_joints()) {
    return Status::Invalid("motion has " + std::to_string(num_joints) + " joints, skeleton has " +
                           std::to_string(skeleton.num_joints()));
  }
  const size_t n = static_cast<size_t>(num_frames) * num_joints;
  if (translations.size() != n || rotations.size() != n) {
    return Status::Invalid("motion arrays do not hold frames x joints values");
  }
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Quaterniond& q = rotations[i];
    const bool bad_q = !q.coeffs().allFinite() || std::abs(q.squaredNorm() - 1.0) > 1e-3;
    if (bad_q || !translations[i].allFinite()) {
      return Status::Invalid(std::string(bad_q ? "bad rotation" : "non-finite translation") + " at frame " +
                             std::to_string(i / num_joints) + ", joint '" + skeleton.names[i % num_joints] + "'");
    }
  }
  return Status::Ok();
}

}  // namespace mimic
