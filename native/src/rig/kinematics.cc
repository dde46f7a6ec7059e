#include "mimic/rig/kinematics.h"

#include <string>

#include "mimic/base/parallel.h"

namespace mimic {
namespace {

// Frames are independent: long clips are split between the cores.
constexpr int kFramesPerThread = 2048;

// One frame of a subset track: FK of `order` (JointsWithAncestors of its stored joints) into
// the scratch arrays, then the stored joints into the track's row.
void SubsetRow(const Skeleton& skeleton, const Motion& motion, const std::vector<int>& order, int f,
               Eigen::Vector3d* pos_ms, Eigen::Quaterniond* rot_ms, PoseTrack* out) {
  const size_t base = static_cast<size_t>(f) * skeleton.num_joints();
  const Eigen::Quaterniond* rot = &motion.rotations[base];
  const Eigen::Vector3d* trans = &motion.translations[base];
  for (int j : order) ForwardKinematicsJoint(skeleton, j, rot[j], trans[j], pos_ms, rot_ms);
  const int columns = static_cast<int>(out->stored_joints.size());
  const size_t row = static_cast<size_t>(f) * columns;
  for (int c = 0; c < columns; ++c) {
    out->positions_ms[row + c] = pos_ms[out->stored_joints[c]];
    out->rotations_ms[row + c] = rot_ms[out->stored_joints[c]];
  }
}

}  // namespace

void ForwardKinematicsFrame(const Skeleton& skeleton, const Eigen::Quaterniond* rotations,
                            const Eigen::Vector3d* translations, Eigen::Vector3d* positions_ms,
                            Eigen::Quaterniond* rotations_ms) {
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    ForwardKinematicsJoint(skeleton, j, rotations[j], translations[j], positions_ms, rotations_ms);
  }
}

Status ForwardKinematics(const Skeleton& skeleton, const Motion& motion, PoseTrack* out) {
  if (Status s = skeleton.Validate(); !s.ok()) return s;
  if (Status s = motion.Validate(skeleton); !s.ok()) return s;
  const int nj = skeleton.num_joints();
  const size_t n = static_cast<size_t>(motion.num_frames) * nj;
  out->num_frames = motion.num_frames;
  out->num_joints = nj;
  out->column_of.clear();
  out->stored_joints.clear();
  out->positions_ms.resize(n);
  out->rotations_ms.resize(n);
  ParallelRanges(motion.num_frames, kFramesPerThread, [&](int begin, int end) {
    for (int f = begin; f < end; ++f) {
      const size_t base = static_cast<size_t>(f) * nj;
      ForwardKinematicsFrame(skeleton, &motion.rotations[base], &motion.translations[base], &out->positions_ms[base],
                             &out->rotations_ms[base]);
    }
  });
  return Status::Ok();
}

Status ForwardKinematicsFrames(const Skeleton& skeleton, const Motion& motion, const std::vector<int>& frames,
                               PoseTrack* out) {
  if (Status s = skeleton.Validate(); !s.ok()) return s;
  if (Status s = motion.Validate(skeleton); !s.ok()) return s;
  for (int f : frames) {
    if (f < 0 || f >= motion.num_frames) {
      return Status::Invalid("frame " + std::to_string(f) + " is outside the clip (0-" +
                             std::to_string(motion.num_frames - 1) + ")");
    }
  }
  const int nj = skeleton.num_joints();
  out->num_frames = static_cast<int>(frames.size());
  out->num_joints = nj;
  out->column_of.clear();
  out->stored_joints.clear();
  out->positions_ms.resize(frames.size() * nj);
  out->rotations_ms.resize(frames.size() * nj);
  for (size_t i = 0; i < frames.size(); ++i) {
    const size_t src = static_cast<size_t>(frames[i]) * nj;
    ForwardKinematicsFrame(skeleton, &motion.rotations[src], &motion.translations[src], &out->positions_ms[i * nj],
                           &out->rotations_ms[i * nj]);
  }
  return Status::Ok();
}

Status ForwardKinematicsSubset(const Skeleton& skeleton, const Motion& motion, const std::vector<int>& joints,
                               PoseTrack* out) {
  if (Status s = skeleton.Validate(); !s.ok()) return s;
  if (Status s = motion.Validate(skeleton); !s.ok()) return s;
  return ForwardKinematicsSubsetUnchecked(skeleton, motion, joints, out);
}

std::vector<int> JointsWithAncestors(const Skeleton& skeleton, const std::vector<int>& joints) {
  const int nj = skeleton.num_joints();
  std::vector<char> needed(nj, 0);
  for (int j : joints) {
    for (int k = j; k >= 0 && !needed[k]; k = skeleton.parents[k]) needed[k] = 1;
  }
  std::vector<int> order;
  for (int j = 0; j < nj; ++j) {
    if (needed[j]) order.push_back(j);
  }
  return order;
}

Status ForwardKinematicsSubsetUnchecked(const Skeleton& skeleton, const Motion& motion, const std::vector<int>& joints,
                                        PoseTrack* out) {
  const int nj = skeleton.num_joints();
  out->column_of.assign(nj, -1);
  out->stored_joints.clear();
  for (int j : joints) {
    if (j < 0 || j >= nj) return Status::Invalid("joint index " + std::to_string(j) + " is not in the skeleton");
    if (out->column_of[j] < 0) {
      out->column_of[j] = static_cast<int>(out->stored_joints.size());
      out->stored_joints.push_back(j);
    }
  }
  const std::vector<int> order = JointsWithAncestors(skeleton, joints);  // parents first
  const int columns = static_cast<int>(out->stored_joints.size());
  out->num_frames = motion.num_frames;
  out->num_joints = nj;
  out->positions_ms.resize(static_cast<size_t>(motion.num_frames) * columns);
  out->rotations_ms.resize(static_cast<size_t>(motion.num_frames) * columns);
  ParallelRanges(motion.num_frames, kFramesPerThread, [&](int begin, int end) {
    std::vector<Eigen::Vector3d> pos_ms(nj, Eigen::Vector3d::Zero());  // one frame, the chains only
    std::vector<Eigen::Quaterniond> rot_ms(nj, Eigen::Quaterniond::Identity());
    for (int f = begin; f < end; ++f) SubsetRow(skeleton, motion, order, f, pos_ms.data(), rot_ms.data(), out);
  });
  return Status::Ok();
}

void UpdateForwardKinematicsSubset(const Skeleton& skeleton, const Motion& motion, const std::vector<char>& changed,
                                   PoseTrack* track) {
  const int nj = skeleton.num_joints();
  const std::vector<int> order = JointsWithAncestors(skeleton, track->stored_joints);
  ParallelRanges(motion.num_frames, kFramesPerThread, [&](int begin, int end) {
    std::vector<Eigen::Vector3d> pos_ms(nj, Eigen::Vector3d::Zero());
    std::vector<Eigen::Quaterniond> rot_ms(nj, Eigen::Quaterniond::Identity());
    for (int f = begin; f < end; ++f) {
      if (changed[f]) SubsetRow(skeleton, motion, order, f, pos_ms.data(), rot_ms.data(), track);
    }
  });
}

void RestPose(const Skeleton& skeleton, std::vector<Eigen::Vector3d>* positions_ms,
              std::vector<Eigen::Quaterniond>* rotations_ms) {
  const int n = skeleton.num_joints();
  std::vector<Eigen::Quaterniond> identity(n, Eigen::Quaterniond::Identity());
  std::vector<Eigen::Vector3d> zero(n, Eigen::Vector3d::Zero());
  positions_ms->resize(n);
  rotations_ms->resize(n);
  ForwardKinematicsFrame(skeleton, identity.data(), zero.data(), positions_ms->data(), rotations_ms->data());
}

namespace {

Status NewRestFrames(const Skeleton& skeleton, const std::vector<Eigen::Quaterniond>& new_rest_rotations_ms,
                     std::vector<Eigen::Quaterniond>* new_rest) {
  const int nj = skeleton.num_joints();
  if (static_cast<int>(new_rest_rotations_ms.size()) != nj) {
    return Status::Invalid("ReorientRest needs one rest rotation per joint (" + std::to_string(nj) + "), got " +
                           std::to_string(new_rest_rotations_ms.size()));
  }
  new_rest->resize(nj);
  for (int j = 0; j < nj; ++j) {
    if (!new_rest_rotations_ms[j].coeffs().allFinite() || new_rest_rotations_ms[j].squaredNorm() < 1e-12) {
      return Status::Invalid("new rest rotation of joint '" + skeleton.names[j] + "' is not a rotation");
    }
    (*new_rest)[j] = new_rest_rotations_ms[j].normalized();
  }
  return Status::Ok();
}

// change_j maps the old rest frame onto the new one: A'^-1 A.
std::vector<Eigen::Quaterniond> ChangeOfRest(const std::vector<Eigen::Quaterniond>& new_rest,
                                             const std::vector<Eigen::Quaterniond>& old_rest) {
  std::vector<Eigen::Quaterniond> change(new_rest.size());
  for (size_t j = 0; j < new_rest.size(); ++j) change[j] = new_rest[j].conjugate() * old_rest[j];
  return change;
}

}  // namespace

Status RestFrameChange(const Skeleton& skeleton, const std::vector<Eigen::Quaterniond>& new_rest_rotations_ms,
                       std::vector<Eigen::Quaterniond>* change) {
  if (Status s = skeleton.Validate(); !s.ok()) return s;
  std::vector<Eigen::Quaterniond> new_rest;
  if (Status s = NewRestFrames(skeleton, new_rest_rotations_ms, &new_rest); !s.ok()) return s;
  std::vector<Eigen::Vector3d> heads;
  std::vector<Eigen::Quaterniond> old_rest;
  RestPose(skeleton, &heads, &old_rest);
  *change = ChangeOfRest(new_rest, old_rest);
  return Status::Ok();
}

Status ReorientRest(const Skeleton& skeleton, const Motion& motion,
                    const std::vector<Eigen::Quaterniond>& new_rest_rotations_ms, Skeleton* out_skeleton,
                    Motion* out_motion) {
  if (Status s = skeleton.Validate(); !s.ok()) return s;
  if (Status s = motion.Validate(skeleton); !s.ok()) return s;
  const int nj = skeleton.num_joints();
  std::vector<Eigen::Quaterniond> new_rest;
  if (Status s = NewRestFrames(skeleton, new_rest_rotations_ms, &new_rest); !s.ok()) return s;
  std::vector<Eigen::Vector3d> heads;
  std::vector<Eigen::Quaterniond> old_rest;
  RestPose(skeleton, &heads, &old_rest);
  const std::vector<Eigen::Quaterniond> change = ChangeOfRest(new_rest, old_rest);

  Skeleton s = skeleton;
  for (int j = 0; j < nj; ++j) {
    const int p = skeleton.parents[j];
    if (p < 0) {
      s.rest_rotations_ls[j] = new_rest[j];
    } else {
      s.rest_rotations_ls[j] = (new_rest[p].conjugate() * new_rest[j]).normalized();
      s.rest_offsets_ls[j] = new_rest[p].conjugate() * (heads[j] - heads[p]);
    }
    s.end_sites_ls[j] = new_rest[j].conjugate() * (old_rest[j] * skeleton.end_sites_ls[j]);
  }

  Motion m = motion;
  for (int f = 0; f < motion.num_frames; ++f) {
    const size_t base = static_cast<size_t>(f) * nj;
    for (int j = 0; j < nj; ++j) {
      m.rotations[base + j] = (change[j] * motion.rotations[base + j] * change[j].conjugate()).normalized();
      m.translations[base + j] = change[j] * motion.translations[base + j];
    }
  }
  *out_skeleton = std::move(s);
  *out_motion = std::move(m);
  return Status::Ok();
}

Status LocalPoseFromModel(const Skeleton& skeleton, const PoseTrack& track, double fps, Motion* out) {
  if (Status s = skeleton.Validate(); !s.ok()) return s;
  const int nj = skeleton.num_joints();
  const size_t n = static_cast<size_t>(track.num_frames) * nj;
  if (track.num_joints != nj || track.positions_ms.size() != n || track.rotations_ms.size() != n) {
    return Status::Invalid("pose track holds " + std::to_string(track.num_joints) + " joints, skeleton has " +
                           std::to_string(nj));
  }
  if (track.num_frames < 1) return Status::Invalid("pose track has no frames");
  Motion m = Motion::Rest(track.num_frames, nj, fps);
  for (size_t i = 0; i < n; ++i) {
    const int j = static_cast<int>(i % nj);
    const int p = skeleton.parents[j];
    const Eigen::Quaterniond& w = track.rotations_ms[i];
    if (!w.coeffs().allFinite() || w.squaredNorm() < 1e-12 || !track.positions_ms[i].allFinite()) {
      return Status::Invalid("pose track has a bad value at frame " + std::to_string(i / nj) + ", joint '" +
                             skeleton.names[j] + "'");
    }
    const Eigen::Quaterniond parent_ms =
        p < 0 ? Eigen::Quaterniond::Identity() : track.rotations_ms[i - j + p].normalized();
    const Eigen::Vector3d parent_head = p < 0 ? Eigen::Vector3d::Zero() : track.positions_ms[i - j + p];
    const Eigen::Quaterniond& rest = skeleton.rest_rotations_ls[j];
    m.rotations[i] = (rest.conjugate() * parent_ms.conjugate() * w.normalized()).normalized();
    const Eigen::Vector3d offset_in_parent = parent_ms.conjugate() * (track.positions_ms[i] - parent_head);
    m.translations[i] = rest.conjugate() * (offset_in_parent - skeleton.rest_offsets_ls[j]);
  }
  *out = std::move(m);
  return Status::Ok();
}

}  // namespace mimic
