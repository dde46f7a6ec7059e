#include "mimic/abstraction/foot_contacts.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "mimic/base/signal.h"
#include "mimic/rig/kinematics.h"

namespace mimic {

using Eigen::Quaterniond;
using Eigen::Vector3d;

Result<FootPoints> MakeFootPoints(const Skeleton& skeleton, const BoneMap& map, bool left) {
  if (Status st = map.Validate(skeleton); !st.ok()) return st;
  FootPoints p;
  p.foot = map[left ? Role::kLeftFoot : Role::kRightFoot];
  p.toe = map[left ? Role::kLeftToes : Role::kRightToes];
  if (p.foot < 0)
    return Status::Invalid(std::string("feet: the ") + (left ? "left" : "right") + "_foot role is not mapped");
  if (p.toe >= 0 && skeleton.parents[p.toe] < 0) p.toe = -1;
  std::vector<Vector3d> heads;
  std::vector<Quaterniond> rest;
  RestPose(skeleton, &heads, &rest);
  double sole_z = heads[p.foot].z();
  if (p.toe >= 0) {
    sole_z = heads[p.toe].z();
    if (p.toe < static_cast<int>(skeleton.has_end_site.size()) && skeleton.has_end_site[p.toe]) {
      sole_z = std::min(sole_z, (heads[p.toe] + rest[p.toe] * skeleton.end_sites_ls[p.toe]).z());
    }
    for (int c = p.toe + 1; c < skeleton.num_joints(); ++c) {
      if (skeleton.parents[c] == p.toe) sole_z = std::min(sole_z, heads[c].z());
    }
  } else if (p.foot < static_cast<int>(skeleton.has_end_site.size()) && skeleton.has_end_site[p.foot]) {
    // No toe bone: the foot's own end site is its toe tip (DAZ-style clips end the leg there).
    sole_z = std::min(sole_z, (heads[p.foot] + rest[p.foot] * skeleton.end_sites_ls[p.foot]).z());
  }
  // Sole below the foot head only: a rig whose toe sits above the ankle keeps the ankle.
  sole_z = std::min(sole_z, heads[p.foot].z());
  // The toe tip: the end of the chain from the toe (the foot without one).
  int end = p.tip_joint();
  for (;;) {
    int only = -1, count = 0;
    for (int c = end + 1; c < skeleton.num_joints(); ++c) {
      if (skeleton.parents[c] == end) only = c, ++count;
    }
    if (count != 1) break;
    end = only;
  }
  const bool site = end < static_cast<int>(skeleton.has_end_site.size()) && skeleton.has_end_site[end];
  if (site || end != p.tip_joint()) {
    const Vector3d tip = site ? Vector3d(heads[end] + rest[end] * skeleton.end_sites_ls[end]) : heads[end];
    p.has_tip = true;
    p.tip_ls = rest[p.tip_joint()].conjugate() * (tip - heads[p.tip_joint()]);
    p.tip_rest_m = tip.z() - sole_z;
  }
  p.heel_offset_ls = rest[p.foot].conjugate() * Vector3d(0.0, 0.0, sole_z - heads[p.foot].z());
  if (p.toe >= 0) {
    p.toe_offset_ls = rest[p.toe].conjugate() * Vector3d(0.0, 0.0, sole_z - heads[p.toe].z());
    const Vector3d toe_point = heads[p.toe] + rest[p.toe] * p.toe_offset_ls;
    p.toe_in_foot_ls = rest[p.foot].conjugate() * (toe_point - heads[p.foot]);
  }
  p.foot_rest_ms = rest[p.foot];
  Vector3d ahead = p.toe >= 0  ? Vector3d(rest[p.foot] * p.toe_in_foot_ls - rest[p.foot] * p.heel_offset_ls)
                   : p.has_tip ? Vector3d(rest[p.foot] * p.tip_ls - rest[p.foot] * p.heel_offset_ls)
                               : Vector3d(rest[p.foot] * Vector3d::UnitY());
  ahead.z() = 0.0;
  if (ahead.norm() > 1e-9) p.forward_rest_ms = ahead.normalized();
  return p;
}

Vector3d FootTilt(const FootPoints& feet, const Quaterniond& foot_ms) {
  const Quaterniond delta = foot_ms * feet.foot_rest_ms.conjugate();
  const Vector3d up = delta * Vector3d::UnitZ();
  Vector3d ahead = delta * feet.forward_rest_ms;
  ahead.z() = 0.0;
  if (ahead.norm() < 1e-9) ahead = Vector3d::UnitY();  // standing on its tip: any heading
  ahead.normalize();
  const Vector3d left = Vector3d::UnitZ().cross(ahead);
  return Vector3d(up.dot(ahead), up.dot(left), up.z());
}

Status ValidateFloorContactOptions(const FloorContactOptions& o) {
  if (!(o.height_tolerance_m > 0.0) || !(o.speed_tolerance_mps > 0.0) || !(o.smoothing_sigma_s > 0.0) ||
      !(o.min_duration_s >= 0.0) || !(o.max_gap_s >= 0.0) || !(o.level_tolerance_m > 0.0) ||
      !std::isfinite(o.height_tolerance_m + o.speed_tolerance_mps + o.smoothing_sigma_s + o.min_duration_s +
                     o.max_gap_s + o.level_tolerance_m)) {
    return Status::Invalid(
        "floor contact options: tolerances (height, speed, level) and smoothing must be > 0, durations >= 0");
  }
  return Status::Ok();
}

Status DetectFloorContacts(const Vector3d* points_ms, int num_frames, double fps, double floor_height_m,
                           const FloorContactOptions& options, std::vector<ContactInterval>* out,
                           const Vector3d* roots_ms) {
  out->clear();
  if (Status st = ValidateFloorContactOptions(options); !st.ok()) return st;
  if (!points_ms || num_frames < 2) return Status::Invalid("floor contacts need at least 2 frames");
  if (!(fps > 0.0) || !std::isfinite(fps) || !std::isfinite(floor_height_m))
    return Status::Invalid("floor contacts: fps must be > 0 and the floor finite");
  GaussianKernels kernels;
  if (Status st = MakeGaussianKernels(options.smoothing_sigma_s, fps, &kernels); !st.ok()) return st;
  SignalScratch scratch;
  FilteredTrajectory filtered;
  if (Status st = FilterTrajectory(points_ms, num_frames, kernels, &scratch, &filtered); !st.ok())
    return Status::Invalid("floor contacts: " + st.message);
  if (roots_ms) {
    for (int f = 0; f < num_frames; ++f) {
      if (!roots_ms[f].allFinite()) return Status::Invalid("floor contacts: the limb's root is not finite");
    }
  }
  std::vector<char> on(num_frames, 0);
  for (int f = 0; f < num_frames; ++f) {
    const double height = filtered.position[f].z() - floor_height_m;
    const double speed = filtered.velocity[f].head<2>().norm();
    // A raised support bears weight: still in height too, and below the limb's root where known.
    const bool raised = options.raised_supports && std::abs(filtered.velocity[f].z()) <= options.speed_tolerance_mps &&
                        (!roots_ms || filtered.position[f].z() < roots_ms[f].z());
    const bool low = height <= options.height_tolerance_m || raised;
    on[f] = low && speed <= options.speed_tolerance_mps;
  }
  const int max_gap = static_cast<int>(std::floor(options.max_gap_s * fps + 1e-9));
  const int min_len = std::max(1, static_cast<int>(std::ceil(options.min_duration_s * fps - 1e-9)));
  std::vector<ContactInterval> runs;
  for (int f = 0; f < num_frames;) {
    if (!on[f]) {
      ++f;
      continue;
    }
    int e = f;
    while (e + 1 < num_frames && on[e + 1]) ++e;
    if (!runs.empty() && f - runs.back().end - 1 <= max_gap) {
      runs.back().end = e;
    } else {
      runs.push_back({f, e});
    }
    f = e + 1;
  }
  for (ContactInterval r : runs) {
    double level = std::numeric_limits<double>::infinity();
    for (int f = r.start; f <= r.end; ++f) level = std::min(level, filtered.position[f].z());
    const double top = level + options.level_tolerance_m;
    while (r.start < r.end && filtered.position[r.start].z() > top) ++r.start;
    while (r.end > r.start && filtered.position[r.end].z() > top) --r.end;
    if (r.end - r.start + 1 >= min_len) out->push_back(r);
  }
  return Status::Ok();
}

namespace {

const Role kLegRoles[2][3] = {{Role::kLeftThigh, Role::kLeftShin, Role::kLeftFoot},
                              {Role::kRightThigh, Role::kRightShin, Role::kRightFoot}};

Status SoleJoints(const Skeleton& skeleton, const FootPoints feet[2], std::vector<int>* joints) {
  for (int s = 0; s < 2; ++s) {
    if (feet[s].foot < 0 || feet[s].foot >= skeleton.num_joints())
      return Status::Invalid("sole tracks: foot joint is not in the skeleton");
    if (feet[s].toe >= skeleton.num_joints()) return Status::Invalid("sole tracks: toe joint is not in the skeleton");
    joints->push_back(feet[s].foot);
    if (feet[s].toe >= 0) joints->push_back(feet[s].toe);
  }
  return Status::Ok();
}

Status KneeJoints(const Skeleton& skeleton, const BoneMap& map, std::vector<int>* joints) {
  if (Status st = map.Validate(skeleton); !st.ok()) return st;
  for (const auto& side : kLegRoles) {
    for (Role r : side) {
      if (map[r] < 0) return Status::Invalid(std::string("knee angles: role '") + RoleName(r) + "' is not mapped");
      joints->push_back(map[r]);
    }
  }
  return Status::Ok();
}

void SolesFromTrack(const PoseTrack& track, const FootPoints feet[2], SoleTracks* out) {
  const int nf = track.num_frames;
  for (int s = 0; s < 2; ++s) {
    std::vector<Vector3d>& heel = out->tracks[2 * s];
    std::vector<Vector3d>& toe = out->tracks[2 * s + 1];
    std::vector<Vector3d>& tip = out->tips[s];
    heel.resize(nf);
    toe.clear();
    tip.clear();
    if (feet[s].toe >= 0) toe.resize(nf);
    if (feet[s].has_tip) tip.resize(nf);
    out->tip_rest_m[s] = feet[s].tip_rest_m;
    out->tilts[s].resize(nf);
    const int tj = feet[s].tip_joint();
    for (int f = 0; f < nf; ++f) {
      heel[f] = track.position(f, feet[s].foot) + track.rotation(f, feet[s].foot) * feet[s].heel_offset_ls;
      if (feet[s].toe >= 0)
        toe[f] = track.position(f, feet[s].toe) + track.rotation(f, feet[s].toe) * feet[s].toe_offset_ls;
      if (feet[s].has_tip) tip[f] = track.position(f, tj) + track.rotation(f, tj) * feet[s].tip_ls;
      out->tilts[s][f] = FootTilt(feet[s], track.rotation(f, feet[s].foot));
    }
  }
}

void KneesFromTrack(const PoseTrack& track, const BoneMap& map, KneeAngles* out) {
  out->max_jump_rad = 0.0;
  for (int s = 0; s < 2; ++s) {
    std::vector<double>& a = out->angles[s];
    a.resize(track.num_frames);
    for (int f = 0; f < track.num_frames; ++f) {
      const Vector3d thigh = track.position(f, map[kLegRoles[s][1]]) - track.position(f, map[kLegRoles[s][0]]);
      const Vector3d shin = track.position(f, map[kLegRoles[s][2]]) - track.position(f, map[kLegRoles[s][1]]);
      a[f] = std::atan2(thigh.cross(shin).norm(), thigh.dot(shin));
      if (f > 0) out->max_jump_rad = std::max(out->max_jump_rad, std::abs(a[f] - a[f - 1]));
    }
  }
}

}  // namespace

Status ComputeSoleTracks(const Skeleton& skeleton, const Motion& motion, const FootPoints feet[2], SoleTracks* out,
                         bool inputs_checked) {
  return ComputeLegTracks(skeleton, BoneMap(), motion, feet, out, nullptr, inputs_checked);
}

double LowestSoleHeight(const SoleTracks& tracks) {
  double lowest = std::numeric_limits<double>::infinity();
  for (const auto& t : tracks.tracks) {
    for (const Vector3d& p : t) lowest = std::min(lowest, p.z());
  }
  return std::isfinite(lowest) ? lowest : 0.0;
}

int SkateStep(double fps, const FootSkateOptions& options) {
  return options.eval_fps > 0.0 && fps > options.eval_fps
             ? std::max(1, static_cast<int>(std::lround(fps / options.eval_fps)))
             : 1;
}

FootSkate FootSkateRatio(const SoleTracks& tracks, int num_frames, double fps, double floor_height_m,
                         const FootSkateOptions& options) {
  FootSkate r;
  const int k = SkateStep(fps, options);
  r.eval_fps = fps / k;
  for (const auto& t : tracks.tracks) {
    if (static_cast<int>(t.size()) < num_frames) continue;
    for (int f = 0; f + k < num_frames; f += k) {
      const Vector3d& a = t[f];
      const Vector3d& b = t[f + k];
      if (a.z() - floor_height_m >= options.height_m || b.z() - floor_height_m >= options.height_m) continue;
      ++r.contact_steps;
      if ((b - a).head<2>().norm() > options.displacement_m) ++r.skating_steps;
    }
  }
  r.ratio = r.contact_steps > 0 ? static_cast<double>(r.skating_steps) / r.contact_steps : 0.0;
  return r;
}

Status ComputeKneeAngles(const Skeleton& skeleton, const BoneMap& map, const Motion& motion, KneeAngles* out,
                         bool inputs_checked) {
  return ComputeLegTracks(skeleton, map, motion, nullptr, nullptr, out, inputs_checked);
}

Status ComputeLegTracks(const Skeleton& skeleton, const BoneMap& map, const Motion& motion, const FootPoints feet[2],
                        SoleTracks* soles, KneeAngles* knees, bool inputs_checked) {
  std::vector<int> joints;
  if (soles) {
    if (Status st = SoleJoints(skeleton, feet, &joints); !st.ok()) return st;
  }
  if (knees) {
    if (Status st = KneeJoints(skeleton, map, &joints); !st.ok()) return st;
  }
  PoseTrack track;
  if (Status st = inputs_checked ? ForwardKinematicsSubsetUnchecked(skeleton, motion, joints, &track)
                                 : ForwardKinematicsSubset(skeleton, motion, joints, &track);
      !st.ok()) {
    return st;
  }
  if (soles) SolesFromTrack(track, feet, soles);
  if (knees) KneesFromTrack(track, map, knees);
  for (int s = 0; soles && s < 2; ++s) {
    soles->hips[s].clear();
    if (!knees) continue;
    soles->hips[s].resize(track.num_frames);
    for (int f = 0; f < track.num_frames; ++f) soles->hips[s][f] = track.position(f, map[kLegRoles[s][0]]);
  }
  return Status::Ok();
}

}  // namespace mimic
