#include "mimic/retarget/transfer.h"

#include "mimic/base/enum_names.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mimic/abstraction/foot_contacts.h"
#include "mimic/base/parallel.h"
#include "mimic/base/rotation.h"
#include "mimic/base/signal.h"
#include "mimic/rig/kinematics.h"

namespace mimic {
namespace {

// Long clips are split between the cores (a thread costs tens of microseconds).
constexpr int kFramesPerThread = 2048;

using Eigen::Quaterniond;
using Eigen::Vector3d;

// The role a bone points at, so the primary rest direction is the anatomical one
// (chest -> neck, not chest -> collar).
Role AimRole(Role r) {
  switch (r) {
    case Role::kSpine:
      return Role::kChest;
    case Role::kChest:
      return Role::kUpperChest;
    case Role::kUpperChest:
      return Role::kNeck;
    case Role::kNeck:
      return Role::kHead;
    case Role::kLeftClavicle:
      return Role::kLeftUpperArm;
    case Role::kLeftUpperArm:
      return Role::kLeftForearm;
    case Role::kLeftForearm:
      return Role::kLeftHand;
    case Role::kLeftHand:
      return FingerRole(true, 2, 0);
    case Role::kRightClavicle:
      return Role::kRightUpperArm;
    case Role::kRightUpperArm:
      return Role::kRightForearm;
    case Role::kRightForearm:
      return Role::kRightHand;
    case Role::kRightHand:
      return FingerRole(false, 2, 0);
    case Role::kLeftThigh:
      return Role::kLeftShin;
    case Role::kLeftShin:
      return Role::kLeftFoot;
    case Role::kLeftFoot:
      return Role::kLeftToes;
    case Role::kRightThigh:
      return Role::kRightShin;
    case Role::kRightShin:
      return Role::kRightFoot;
    case Role::kRightFoot:
      return Role::kRightToes;
    default:
      return Role::kCount;
  }
}

bool IsDescendant(const Skeleton& s, int ancestor, int j) {
  for (int p = s.parents[j]; p >= 0; p = s.parents[p]) {
    if (p == ancestor) return true;
  }
  return false;
}

// Orthonormal frame with first axis along a and second in the plane of a and b.
Eigen::Matrix3d Frame(const Vector3d& a, const Vector3d& b) {
  Eigen::Matrix3d m;
  const Vector3d x = a.normalized();
  const Vector3d y = (b - b.dot(x) * x).normalized();
  m.col(0) = x;
  m.col(1) = y;
  m.col(2) = x.cross(y);
  return m;
}

double Sin(const Vector3d& a, const Vector3d& b) { return a.normalized().cross(b.normalized()).norm(); }

struct DirPair {
  Vector3d target, source;
};

// Root .. joint, root first.
std::vector<int> PathFromRoot(const Skeleton& s, int joint) {
  std::vector<int> path;
  for (int p = joint; p >= 0; p = s.parents[p]) path.push_back(p);
  std::reverse(path.begin(), path.end());
  return path;
}

// Model-space head of the path's last joint from one frame's local pose values (arrays of
// s.num_joints(), read on the path only); heads / frames are scratch of s.num_joints().
Vector3d PathHead(const Skeleton& s, const std::vector<int>& path, const Quaterniond* rotations,
                  const Vector3d* translations, Vector3d* heads, Quaterniond* frames) {
  for (int j : path) ForwardKinematicsJoint(s, j, rotations[j], translations[j], heads, frames);
  return heads[path.back()];
}

// The lowest sole point of a motion (the lowest joint head when the map has no feet), metres.
double LowestSolePoint(const Skeleton& s, const BoneMap& map, const Motion& m) {
  Result<FootPoints> left = MakeFootPoints(s, map, true), right = MakeFootPoints(s, map, false);
  if (left.ok() && right.ok()) {
    const FootPoints feet[2] = {left.value, right.value};
    SoleTracks soles;
    if (ComputeSoleTracks(s, m, feet, &soles, true).ok()) return LowestSoleHeight(soles);
  }
  std::vector<int> all(s.num_joints());
  for (int j = 0; j < s.num_joints(); ++j) all[j] = j;
  PoseTrack track;
  double lowest = std::numeric_limits<double>::infinity();
  if (!ForwardKinematicsSubsetUnchecked(s, m, all, &track).ok()) return 0.0;
  for (const Vector3d& p : track.positions_ms) lowest = std::min(lowest, p.z());
  return lowest;
}

// Where the target's hips go on every frame (TransferScratch::hips_track_ms).
Status MakeHipsTrack(const TransferSetup& setup, const Skeleton& source, const Motion& m, TransferScratch* scratch) {
  const int nf = m.num_frames, ns = source.num_joints();
  std::vector<Vector3d> heads(ns);
  std::vector<Quaterniond> frames(ns);
  std::vector<Vector3d>& track = scratch->hips_track_ms;
  track.resize(nf);
  for (int f = 0; f < nf; ++f) {
    const size_t at = static_cast<size_t>(f) * ns;
    track[f] =
        PathHead(source, setup.source_hips_path, &m.rotations[at], &m.translations[at], heads.data(), frames.data());
  }
  double floor = setup.floor_m;
  if (!std::isfinite(floor)) floor = LowestSolePoint(source, setup.source_map, m);
  scratch->floor_m = floor;
  const double k = setup.root_scale;
  const Vector3d p0 = track[0];
  std::vector<Vector3d> path;
  if (setup.root_motion == RootMotion::kInPlace && nf >= 2) {
    GaussianKernels kernels;
    SignalScratch signal;
    FilteredTrajectory smooth;
    if (Status st = MakeGaussianKernels(kInPlaceSigmaS, m.fps, &kernels); !st.ok()) return st;
    if (Status st = FilterTrajectory(track.data(), nf, kernels, &signal, &smooth); !st.ok()) return st;
    path = std::move(smooth.position);
  }
  for (int f = 0; f < nf; ++f) {
    const Vector3d p = track[f];
    Vector3d out = p;
    switch (setup.root_motion) {
      case RootMotion::kScaled:
        out = p0 + k * (p - p0);
        break;
      case RootMotion::kSource:
        break;
      case RootMotion::kInPlace:
        out = path.empty() ? p0 : Vector3d(path[0] + k * (p - path[f]));
        break;
    }
    out.z() = floor + setup.target_standing_m + k * (p.z() - floor - setup.source_standing_m);
    track[f] = out;
  }
  return Status::Ok();
}

// The target root joint's translation that puts its hips at `hips_ms`, given the frame's local
// rotations (the root translation moves the whole rig rigidly along the root's rest frame).
Vector3d RootTranslationFor(const TransferSetup& setup, const Skeleton& target, const Quaterniond* rotations,
                            const Vector3d& hips_ms, Vector3d* heads, Quaterniond* frames) {
  static const Vector3d kZero = Vector3d::Zero();
  for (int j : setup.target_hips_path) {
    ForwardKinematicsJoint(target, j, rotations[j], kZero, heads, frames);
  }
  return target.rest_rotations_ls[0].conjugate() * (hips_ms - heads[setup.target_hips_path.back()]);
}

}  // namespace

constexpr EnumNames<RootMotion, 3> kRootMotionNames = {
    {{RootMotion::kScaled, "scaled"}, {RootMotion::kInPlace, "in-place"}, {RootMotion::kSource, "source"}}};

const char* RootMotionName(RootMotion mode) { return EnumName(kRootMotionNames, mode); }
std::vector<std::string> RootMotionNames() { return EnumNameList(kRootMotionNames); }

Status ParseRootMotion(const std::string& name, RootMotion* out) {
  return ParseEnum(kRootMotionNames, name, "root motion", out);
}

double LegLength(const Skeleton& skeleton, const BoneMap& map) {
  std::vector<Vector3d> heads;
  std::vector<Quaterniond> rots;
  RestPose(skeleton, &heads, &rots);
  double total = 0.0;
  int sides = 0;
  for (int side = 0; side < 2; ++side) {
    const int thigh = map[side == 0 ? Role::kLeftThigh : Role::kRightThigh];
    const int shin = map[side == 0 ? Role::kLeftShin : Role::kRightShin];
    const int foot = map[side == 0 ? Role::kLeftFoot : Role::kRightFoot];
    if (thigh < 0 || shin < 0 || foot < 0) continue;
    total += (heads[shin] - heads[thigh]).norm() + (heads[foot] - heads[shin]).norm();
    ++sides;
  }
  if (sides > 0) return total / sides;
  double lowest = heads[0].z();
  for (const Vector3d& h : heads) lowest = std::min(lowest, h.z());
  return heads[0].z() - lowest;
}

double StandingHipHeight(const Skeleton& skeleton, const BoneMap& map) {
  std::vector<Vector3d> heads;
  std::vector<Quaterniond> rots;
  RestPose(skeleton, &heads, &rots);
  const int hips = std::max(0, map[Role::kHips]);
  double lowest = std::numeric_limits<double>::infinity();
  for (bool left : {true, false}) {
    Result<FootPoints> feet = MakeFootPoints(skeleton, map, left);
    if (!feet.ok()) continue;
    const FootPoints& p = feet.value;
    lowest = std::min(lowest, (heads[p.foot] + rots[p.foot] * p.heel_offset_ls).z());
    if (p.toe >= 0) lowest = std::min(lowest, (heads[p.toe] + rots[p.toe] * p.toe_offset_ls).z());
  }
  if (!std::isfinite(lowest)) {
    for (const Vector3d& h : heads) lowest = std::min(lowest, h.z());
  }
  return heads[hips].z() - lowest;
}

Status PrepareTransfer(const Skeleton& source, const BoneMap& source_map, const Skeleton& target,
                       const BoneMap& target_map, const TransferOptions& options, TransferSetup* out) {
  Result<std::vector<int>> paired = PairJoints(source, source_map, target, target_map);
  if (!paired.ok()) return paired.status;
  if (!std::isfinite(options.root_scale)) return Status::Invalid("root_scale must be finite");
  if (std::isinf(options.floor_m)) return Status::Invalid("floor height must be finite");
  TransferSetup& t = *out;
  t = TransferSetup();
  t.source_joints = source.num_joints();
  t.target_joints = target.num_joints();
  t.source_of_target = std::move(paired.value);
  RestPose(source, &t.source_rest_heads_ms, &t.source_rest_ms);
  RestPose(target, &t.target_rest_heads_ms, &t.target_rest_ms);
  t.root_motion = options.root_motion;
  t.floor_m = options.floor_m;
  t.source_hips_path = PathFromRoot(source, std::max(0, source_map[Role::kHips]));
  t.target_hips_path = PathFromRoot(target, std::max(0, target_map[Role::kHips]));
  t.source_map = source_map;
  t.source_standing_m = StandingHipHeight(source, source_map);
  t.target_standing_m = StandingHipHeight(target, target_map);

  if (options.root_scale > 0.0) {
    t.root_scale = options.root_scale;
  } else {
    const double ls = LegLength(source, source_map), lt = LegLength(target, target_map);
    t.root_scale = (ls > 1e-6 && lt > 1e-6) ? lt / ls : 1.0;
    if (!(ls > 1e-6 && lt > 1e-6)) t.warnings.push_back("no leg length on one rig; root motion not scaled");
  }

  std::vector<Role> role_of_target(target.num_joints(), Role::kCount);
  for (int r = 0; r < kRoleCount; ++r) {
    if (target_map.joints[r] >= 0) role_of_target[target_map.joints[r]] = static_cast<Role>(r);
  }
  const auto children = target.Children();
  const auto source_kids = source.Children();
  const int nt = target.num_joints();
  t.align_ms.assign(nt, Quaterniond::Identity());
  t.rest_change.assign(nt, Quaterniond::Identity());
  t.segment_scale.assign(nt, t.root_scale);
  t.aim_source.assign(nt, -1);
  t.aim_target_ls.assign(nt, Vector3d::Zero());
  std::vector<DirPair> dirs;
  std::vector<int> dir_source;
  std::vector<int> stack;
  for (int j = 0; j < nt; ++j) {
    const int s = t.source_of_target[j];
    if (s < 0) continue;
    if (options.align_rest_directions && j != 0) {
      // Nearest paired descendants of j whose partners hang below s.
      dirs.clear();
      dir_source.clear();
      int primary = -1;
      const Role aim = role_of_target[j] == Role::kCount ? Role::kCount : AimRole(role_of_target[j]);
      const int aim_joint = aim == Role::kCount ? -1 : target_map[aim];
      stack.assign(children[j].rbegin(), children[j].rend());
      while (!stack.empty()) {
        const int c = stack.back();
        stack.pop_back();
        const int sc = t.source_of_target[c];
        if (sc < 0) {
          stack.insert(stack.end(), children[c].rbegin(), children[c].rend());
          continue;
        }
        if (!IsDescendant(source, s, sc)) continue;
        const Vector3d dt = t.target_rest_heads_ms[c] - t.target_rest_heads_ms[j];
        const Vector3d ds = t.source_rest_heads_ms[sc] - t.source_rest_heads_ms[s];
        if (dt.norm() < 1e-6 || ds.norm() < 1e-6) continue;
        if (c == aim_joint) primary = static_cast<int>(dirs.size());
        dirs.push_back({dt, ds});
        dir_source.push_back(sc);
      }
      // A target leaf (a finger tip, the end of a head) points where the source bone points:
      // along the source's end site, or to the source joint's first child.
      const std::vector<int>& source_children = source_kids[s];
      if (dirs.empty() && target.has_end_site[j] && (source.has_end_site[s] || !source_children.empty())) {
        const Vector3d dt = t.target_rest_ms[j] * target.end_sites_ls[j];
        const Vector3d ds = source.has_end_site[s]
                                ? Vector3d(t.source_rest_ms[s] * source.end_sites_ls[s])
                                : Vector3d(t.source_rest_heads_ms[source_children.front()] - t.source_rest_heads_ms[s]);
        if (dt.norm() > 1e-6 && ds.norm() > 1e-6) {
          dirs.push_back({dt, ds});
          dir_source.push_back(-1);
        }
      }
      if (!dirs.empty()) {
        if (primary < 0) primary = 0;
        const DirPair a = dirs[primary];
        t.segment_scale[j] = a.target.norm() / a.source.norm();
        const int sc = dir_source[primary];
        if (sc >= 0 && source.parents[sc] != s) {
          t.aim_source[j] = sc;
          t.aim_target_ls[j] = t.target_rest_ms[j].conjugate() * a.target.normalized();
          t.needs_source_positions = true;
        }
        // A second direction pins the roll about the first: the child bone furthest from it,
        // else the bone leading into j.
        int second = -1;
        double best = 0.25;
        for (int k = 0; k < static_cast<int>(dirs.size()); ++k) {
          const double sn = std::min(Sin(dirs[k].target, a.target), Sin(dirs[k].source, a.source));
          if (k != primary && sn > best) {
            best = sn;
            second = k;
          }
        }
        DirPair b{Vector3d::Zero(), Vector3d::Zero()};
        if (second >= 0) {
          b = dirs[second];
        } else {
          const int p = target.parents[j];
          const int sp = source.parents[s];
          if (p >= 0 && sp >= 0) {
            b = {t.target_rest_heads_ms[j] - t.target_rest_heads_ms[p],
                 t.source_rest_heads_ms[s] - t.source_rest_heads_ms[sp]};
          }
        }
        const bool two = b.target.norm() > 1e-6 && b.source.norm() > 1e-6 && Sin(b.target, a.target) > 0.25 &&
                         Sin(b.source, a.source) > 0.25;
        if (two) {
          const Eigen::Matrix3d c = Frame(a.source, b.source) * Frame(a.target, b.target).transpose();
          t.align_ms[j] = Quaterniond(c).normalized();
        } else {
          t.align_ms[j] = Quaterniond::FromTwoVectors(a.target, a.source).normalized();
        }
      }
    }
    t.rest_change[j] = (t.source_rest_ms[s].conjugate() * t.align_ms[j] * t.target_rest_ms[j]).normalized();
  }
  return Status::Ok();
}

Result<Vector3d> MapOffsetToTarget(const TransferSetup& setup, int target_joint, const Vector3d& source_offset_ls) {
  if (target_joint < 0 || target_joint >= setup.target_joints) {
    return Status::Invalid("joint " + std::to_string(target_joint) + " is not a target joint");
  }
  const int s = setup.source_of_target[target_joint];
  if (s < 0) return Status::NotFound("target joint " + std::to_string(target_joint) + " has no source partner");
  if (!source_offset_ls.allFinite()) return Status::Invalid("offset is not finite");
  // World at rest on the source, turned as the transfer turns the bone, into the target frame.
  const Quaterniond target_frame = setup.align_ms[target_joint] * setup.target_rest_ms[target_joint];
  return Vector3d(setup.segment_scale[target_joint] *
                  (target_frame.conjugate() * (setup.source_rest_ms[s] * source_offset_ls)));
}

Status TransferMotion(const TransferSetup& setup, const Skeleton& source, const Motion& source_motion,
                      const Skeleton& target, Motion* out, TransferScratch* scratch) {
  if (Status st = source_motion.Validate(source); !st.ok()) return Status::Invalid("source motion: " + st.message);
  if (Status st = target.Validate(); !st.ok()) return Status::Invalid("target: " + st.message);
  if (setup.source_joints != source.num_joints() || setup.target_joints != target.num_joints()) {
    return Status::Invalid("transfer setup was prepared for other skeletons");
  }
  return TransferMotionUnchecked(setup, source, source_motion, target, out, scratch);
}

Status TransferMotionUnchecked(const TransferSetup& setup, const Skeleton& source, const Motion& source_motion,
                               const Skeleton& target, Motion* out, TransferScratch* scratch) {
  const int ns = source.num_joints(), nt = target.num_joints(), nf = source_motion.num_frames;
  if (Status st = MakeHipsTrack(setup, source, source_motion, scratch); !st.ok()) return st;
  scratch->target_heads.resize(nt);
  scratch->target_frames.resize(nt);
  out->fps = source_motion.fps;
  out->num_frames = nf;
  out->num_joints = nt;
  out->rotations.resize(static_cast<size_t>(nf) * nt);
  out->translations.assign(static_cast<size_t>(nf) * nt, Vector3d::Zero());
  const int* sp = source.parents.data();
  const int* tp = target.parents.data();
  const int* pair = setup.source_of_target.data();
  // Frames are independent but for the hemisphere each rotation keeps (the previous frame's):
  // the rotations are made on all cores, their hemispheres chained in one serial pass (a sign
  // each), then the root translations, which read them, on all cores again.
  ParallelRanges(nf, kFramesPerThread, [&](int begin, int end) {
    // The calling thread's range (the first) uses the caller's scratch, the others their own.
    std::vector<Quaterniond> own_source_world, own_target_world;
    std::vector<Vector3d> own_source_heads;
    std::vector<Quaterniond>& source_world = begin == 0 ? scratch->source_world : own_source_world;
    std::vector<Quaterniond>& target_world = begin == 0 ? scratch->target_world : own_target_world;
    std::vector<Vector3d>& source_heads = begin == 0 ? scratch->source_heads : own_source_heads;
    source_world.resize(ns);
    target_world.resize(nt);
    source_heads.resize(setup.needs_source_positions ? ns : 0);
    Vector3d* heads = source_heads.data();
    Quaterniond* ws = source_world.data();
    Quaterniond* wt = target_world.data();
    for (int f = begin; f < end; ++f) {
      const Quaterniond* qs = &source_motion.rotations[static_cast<size_t>(f) * ns];
      if (setup.needs_source_positions) {
        ForwardKinematicsFrame(source, qs, &source_motion.translations[static_cast<size_t>(f) * ns], heads, ws);
      } else {
        for (int s = 0; s < ns; ++s) {
          ws[s] = (sp[s] < 0 ? source.rest_rotations_ls[s] : ws[sp[s]] * source.rest_rotations_ls[s]) * qs[s];
        }
      }
      Quaterniond* qt = &out->rotations[static_cast<size_t>(f) * nt];
      for (int j = 0; j < nt; ++j) {
        const Quaterniond parent = tp[j] < 0 ? target.rest_rotations_ls[j] : wt[tp[j]] * target.rest_rotations_ls[j];
        if (pair[j] < 0) {
          qt[j] = Quaterniond::Identity();
          wt[j] = parent;
          continue;
        }
        Quaterniond w = ws[pair[j]] * setup.rest_change[j];
        if (setup.aim_source[j] >= 0) {
          const Vector3d want = heads[setup.aim_source[j]] - heads[pair[j]];
          if (want.squaredNorm() > 1e-12)
            w = (Quaterniond::FromTwoVectors(w * setup.aim_target_ls[j], want) * w).normalized();
        }
        qt[j] = (parent.conjugate() * w).normalized();
        wt[j] = w;
      }
    }
  });
  for (int f = 0; f < nf; ++f) {
    Quaterniond* qt = &out->rotations[static_cast<size_t>(f) * nt];
    const Quaterniond* prev = f > 0 ? qt - nt : nullptr;
    for (int j = 0; j < nt; ++j) {
      if (pair[j] >= 0) qt[j] = prev ? SameHemisphere(qt[j], prev[j]) : SameHemisphere(qt[j], Quaterniond::Identity());
    }
  }
  ParallelRanges(nf, kFramesPerThread, [&](int begin, int end) {
    std::vector<Vector3d> target_heads(nt);
    std::vector<Quaterniond> target_frames(nt);
    for (int f = begin; f < end; ++f) {
      out->translations[static_cast<size_t>(f) * nt] =
          RootTranslationFor(setup, target, &out->rotations[static_cast<size_t>(f) * nt], scratch->hips_track_ms[f],
                             target_heads.data(), target_frames.data());
    }
  });
  return Status::Ok();
}

void NaiveCopyFrame(const TransferSetup& setup, const Motion& source_motion, const Skeleton& target,
                    TransferScratch* scratch, int frame, Quaterniond* rotations, Vector3d* translations) {
  const int nt = target.num_joints();
  for (int j = 0; j < nt; ++j) {
    const int s = setup.source_of_target[j];
    rotations[j] = s < 0 ? Quaterniond::Identity() : source_motion.rotation(frame, s);
    translations[j] = Vector3d::Zero();
  }
  scratch->target_heads.resize(nt);
  scratch->target_frames.resize(nt);
  translations[0] = RootTranslationFor(setup, target, rotations, scratch->hips_track_ms[frame],
                                       scratch->target_heads.data(), scratch->target_frames.data());
}

}  // namespace mimic
