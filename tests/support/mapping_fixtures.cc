#include "support/mapping_fixtures.h"

#include <cmath>
#include <fstream>

#include "mimic/base/rotation.h"
#include "mimic/retarget/interpolate.h"
#include "mimic/rig/anthropometry.h"

namespace mimic::mapping_fixtures {

bool FileExists(const std::string& path) { return std::ifstream(path).good(); }

std::string LoadClipOnChild(const std::string& path, double age_years, ClipOnChild* out) {
  if (!FileExists(path)) return "missing test clip " + path;
  Result<BvhClip> c = ReadBvhFile(path);
  if (!c.ok()) return path + ": " + c.status.message;
  out->clip = c.value;
  Result<BoneMapDetection> m = DetectBoneMap(out->clip.skeleton);
  if (!m.ok()) return path + ": " + m.status.message;
  out->map = m.value.map;
  Result<BodyScaleResult> ch = DeriveScaledSkeleton(out->clip.skeleton, out->map, {age_years, -1.0});
  if (!ch.ok()) return path + ": " + ch.status.message;
  out->child = ch.value.skeleton;
  Result<BoneMapDetection> cm = DetectBoneMap(out->child);
  if (!cm.ok()) return "child of " + path + ": " + cm.status.message;
  out->child_map = cm.value.map;
  return "";
}

std::string LoadMappedClip(const std::string& path, double age_years, MappedClip* out, const TransferOptions& options) {
  if (std::string error = LoadClipOnChild(path, age_years, out); !error.empty()) return error;
  if (Status st = PrepareTransfer(out->clip.skeleton, out->map, out->child, out->child_map, options, &out->setup);
      !st.ok()) {
    return path + ": transfer: " + st.message;
  }
  if (Status st =
          TransferMotion(out->setup, out->clip.skeleton, out->clip.motion, out->child, &out->mapped, &out->scratch);
      !st.ok()) {
    return path + ": transfer: " + st.message;
  }
  Result<ChainDecomposition> chains = DecomposeChains(out->child, out->child_map);
  if (!chains.ok()) return path + ": chains: " + chains.status.message;
  out->chains = chains.value;
  return "";
}

RetargetRequest BareRequest(const ClipOnChild& c) {
  RetargetRequest r;
  r.source = &c.clip.skeleton;
  r.source_motion = &c.clip.motion;
  r.target = &c.child;
  r.source_map = c.map;
  r.target_map = c.child_map;
  return r;
}

Skeleton NamesOnly(const std::vector<std::pair<std::string, std::string>>& name_parent) {
  Skeleton s;
  for (const auto& [name, parent] : name_parent) {
    s.AddJoint(name, parent.empty() ? -1 : s.Find(parent), Eigen::Vector3d(0.1, 0.0, 0.0));
  }
  return s;
}

Skeleton APoseRolled(const Skeleton& skeleton, const BoneMap& map) {
  Skeleton s = skeleton;
  // Bake a pose into the rest: rest_ls * q keeps offsets in the (now turned) parent frames.
  const double a = M_PI / 4.0;
  if (map[Role::kLeftUpperArm] >= 0) {
    const int j = map[Role::kLeftUpperArm];
    s.rest_rotations_ls[j] =
        (s.rest_rotations_ls[j] * Eigen::Quaterniond(Eigen::AngleAxisd(-a, Eigen::Vector3d::UnitY()))).normalized();
  }
  if (map[Role::kRightUpperArm] >= 0) {
    const int j = map[Role::kRightUpperArm];
    s.rest_rotations_ls[j] =
        (s.rest_rotations_ls[j] * Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()))).normalized();
  }
  // Roll every bone's rest frame about its own direction (as Blender bone rolls do).
  std::vector<Eigen::Vector3d> heads;
  std::vector<Eigen::Quaterniond> rest;
  RestPose(s, &heads, &rest);
  const auto children = s.Children();
  std::vector<Eigen::Quaterniond> rolled(rest);
  for (int j = 0; j < s.num_joints(); ++j) {
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
    if (!children[j].empty()) {
      const Eigen::Vector3d d = heads[children[j][0]] - heads[j];
      if (d.norm() > 1e-6) axis = d.normalized();
    }
    const double roll = 0.3 + 0.7 * std::sin(1.7 * j);  // different per bone, up to ~57 degrees
    rolled[j] = (Eigen::Quaterniond(Eigen::AngleAxisd(roll, axis)) * rest[j]).normalized();
  }
  Skeleton out;
  Motion m = Motion::Rest(1, s.num_joints(), 30.0), m2;
  ReorientRest(s, m, rolled, &out, &m2);
  return out;
}

double MaxBoneDirectionErrorDeg(const Skeleton& a, const PoseTrack& ta, const Skeleton& b, const PoseTrack& tb,
                                const std::vector<int>& b_of_a) {
  double worst = 0.0;
  for (int f = 0; f < ta.num_frames; ++f) {
    for (int j = 1; j < a.num_joints(); ++j) {
      const int p = a.parents[j];
      const int bj = b_of_a[j], bp = b_of_a[p];
      if (bj < 0 || bp < 0 || bj >= b.num_joints() || bp >= b.num_joints()) continue;
      const Eigen::Vector3d da = ta.position(f, j) - ta.position(f, p);
      const Eigen::Vector3d db = tb.position(f, bj) - tb.position(f, bp);
      if (da.norm() < 1e-6 || db.norm() < 1e-6) continue;
      const double ang = std::atan2(da.cross(db).norm(), da.dot(db)) * 180.0 / M_PI;
      worst = std::max(worst, ang);
    }
  }
  return worst;
}

int SlowestFrame(const PoseTrack& track, int joint, int lo, int hi) {
  int best = lo;
  double best_v = 1e300;
  for (int f = std::max(lo, 1); f <= hi && f + 1 < track.num_frames; ++f) {
    const double v = (track.position(f + 1, joint) - track.position(f - 1, joint)).norm();
    if (v < best_v) {
      best_v = v;
      best = f;
    }
  }
  return best;
}

double MaxAngularAcceleration(const Motion& m, int lo, int hi, const std::vector<int>& joints) {
  lo = std::max(lo, 1);
  hi = std::min(hi, m.num_frames - 2);
  double worst = 0.0;
  const double fps2 = m.fps * m.fps;
  for (int j : joints) {
    for (int f = lo; f <= hi; ++f) {
      // Second difference of the rotation, as rotation vectors of the two steps.
      const Eigen::Quaterniond a = m.rotation(f - 1, j).conjugate() * m.rotation(f, j);
      const Eigen::Quaterniond b = m.rotation(f, j).conjugate() * m.rotation(f + 1, j);
      const Eigen::AngleAxisd aa(SameHemisphere(a, Eigen::Quaterniond::Identity()));
      const Eigen::AngleAxisd bb(SameHemisphere(b, Eigen::Quaterniond::Identity()));
      // Both steps as rotation vectors in the parent's frame (an axis is fixed by its rotation).
      const Eigen::Vector3d va = m.rotation(f, j) * (aa.axis() * aa.angle());
      const Eigen::Vector3d vb = m.rotation(f, j) * (bb.axis() * bb.angle());
      worst = std::max(worst, (vb - va).norm() * fps2);
    }
  }
  return worst;
}

bool AllFinite(const Motion& m) {
  for (size_t i = 0; i < m.rotations.size(); ++i) {
    if (!m.rotations[i].coeffs().allFinite() || !m.translations[i].allFinite()) return false;
  }
  return true;
}

bool NoHemisphereFlips(const Motion& m) {
  for (int f = 1; f < m.num_frames; ++f) {
    for (int j = 0; j < m.num_joints; ++j) {
      if (m.rotation(f, j).dot(m.rotation(f - 1, j)) < 0.0) return false;
    }
  }
  return true;
}

}  // namespace mimic::mapping_fixtures
