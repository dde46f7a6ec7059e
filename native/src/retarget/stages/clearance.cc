#include "stages/clearance.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include "mimic/rig/kinematics.h"

namespace mimic {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

struct Hand {
  int joint;
  Limb limb;
};

// A run of frames with a hand inside a box, at its deepest frame.
struct Run {
  int hand, obstacle, deepest;
  double depth;
  Vector3d normal, point;
};

// (hand, obstacle) frames that do not count: the goal touching that figure, during its hold.
bool Excused(const std::vector<PlannedGoal>& plan, const Hand& h, int o, int f) {
  for (const PlannedGoal& pg : plan) {
    if (pg.planted) break;  // planted goals come after the caller's and touch no figure
    if (pg.goal.obstacle == o && pg.limb.chain == h.limb.chain && f >= pg.goal.first() && f <= pg.goal.last())
      return true;
  }
  return false;
}

// The runs inside each box of the hands in `track` (their FK), their count and the deepest point.
void Scan(const PoseTrack& track, const std::vector<Hand>& hands, const std::vector<Obstacle>& obstacles,
          const std::vector<PlannedGoal>& plan, std::vector<Run>* runs, int* frames_inside, double* deepest) {
  const int nf = track.num_frames;
  *frames_inside = 0;
  *deepest = 0.0;
  runs->clear();
  for (size_t h = 0; h < hands.size(); ++h) {
    for (size_t o = 0; o < obstacles.size(); ++o) {
      const Obstacle& ob = obstacles[o];
      const int last = ob.last_frame < 0 ? nf - 1 : std::min(ob.last_frame, nf - 1);
      const double outside2 = ob.box_ms.half_extents.squaredNorm();  // beyond the corners: outside
      bool open = false;
      for (int f = ob.first_frame; f <= last + 1; ++f) {
        Vector3d n;
        const Vector3d p = f <= last ? track.position(f, hands[h].joint) : Vector3d::Zero();
        double d = -1.0;
        if (f <= last && (p - ob.box_ms.center).squaredNorm() < outside2) {
          d = BoxDepth(ob.box_ms, p, &n);
          if (d > 0.0 && Excused(plan, hands[h], static_cast<int>(o), f)) d = -1.0;
        }
        if (d > 0.0) {
          ++*frames_inside;
          *deepest = std::max(*deepest, d);
          if (!open || d > runs->back().depth) {
            if (!open) runs->push_back(Run{0, 0, 0, 0.0, Vector3d::Zero(), Vector3d::Zero()});
            runs->back() = Run{static_cast<int>(h), static_cast<int>(o), f, d, n, p};
          }
          open = true;
        } else {
          open = false;
        }
      }
    }
  }
}

// The local rotations of `joints` at every frame of `motion`, frame-major.
void CopyRotations(const Motion& motion, const std::vector<int>& joints, std::vector<Quaterniond>* out) {
  out->resize(static_cast<size_t>(motion.num_frames) * joints.size());
  Quaterniond* q = out->data();
  for (int f = 0; f < motion.num_frames; ++f) {
    const Quaterniond* row = &motion.rotations[static_cast<size_t>(f) * motion.num_joints];
    for (int j : joints) *q++ = row[j];
  }
}

// The frames where a rotation of `joints` differs, bit for bit, from `before` (CopyRotations).
void ChangedFrames(const Motion& motion, const std::vector<int>& joints, const std::vector<Quaterniond>& before,
                   std::vector<char>* changed) {
  changed->assign(motion.num_frames, 0);
  const Quaterniond* q = before.data();
  for (int f = 0; f < motion.num_frames; ++f) {
    const Quaterniond* row = &motion.rotations[static_cast<size_t>(f) * motion.num_joints];
    for (int j : joints) (*changed)[f] |= std::memcmp(q++, &row[j], sizeof(Quaterniond)) != 0;
  }
}

// One arm's waypoints of `runs` (not at its existing key frames), solved on `motion`, merged
// with those keys and interpolated.
Status AddWaypoints(const LimbRig& rig, const LimbSolveSettings& limb_settings, const ClearanceSettings& settings,
                    const std::vector<Run>& runs, int h, const Hand& hand, Motion* motion, std::vector<int>* anchors,
                    LimbScratch* scratch, int* waypoints) {
  const Skeleton& tgt = *rig.target;
  std::vector<std::pair<int, Vector3d>> points;
  for (const Run& r : runs) {
    if (r.hand == h && !std::binary_search(anchors->begin(), anchors->end(), r.deepest)) {
      points.emplace_back(r.deepest, r.point + r.normal * (r.depth + settings.margin_m));
    }
  }
  if (points.empty()) return Status::Ok();
  std::sort(points.begin(), points.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  ChainKeys keys = KeysOf(rig, hand.limb.chain);
  TwoBoneOptions tb;
  tb.tolerance_m = limb_settings.reach_tolerance_m * 0.1;
  tb.fallback_pole_ms = LimbPole(true, rig.forward_ms);
  FramePose& pose = *scratch->pose;
  const Limb& l = hand.limb;
  for (const auto& [frame, where] : points) {
    if (!keys.frames.empty() && keys.frames.back() == frame) continue;
    LoadFrame(*motion, frame, &pose, tgt);
    IkTarget t;
    t.effector = l.end;
    t.offset_ls = pose.rotations_ms[l.end].conjugate() * (pose.positions_ms[hand.joint] - pose.positions_ms[l.end]);
    t.position_ms = where;
    IkReport rep;
    if (Status st = SolveTwoBone(tgt, {l.upper, l.lower, l.end}, t, tb, &pose, &rep); !st.ok()) return st;
    AddKey(&keys, frame, pose.rotations.data());
    ++*waypoints;
  }
  // The current motion is the base: existing keys carry no new correction, so the constraint
  // frames stay exactly where they were.
  MergeKeys(*anchors, *motion, &keys);
  if (Status st = InterpolateChain(keys, *rig.source, limb_settings.mode, motion, scratch->interpolate); !st.ok())
    return st;
  *anchors = keys.frames;
  return Status::Ok();
}

}  // namespace

Status ValidateObstacle(const Obstacle& o, int index) {
  const std::string who = "obstacle " + std::to_string(index);
  const OrientedBox& b = o.box_ms;
  if (!b.center.allFinite() || !b.rotation.coeffs().allFinite() || !(b.rotation.squaredNorm() > 1e-12) ||
      !b.half_extents.allFinite() || !(b.half_extents.minCoeff() > 0.0)) {
    return Status::Invalid(who + ": needs a finite centre and rotation and half extents > 0");
  }
  if (o.first_frame < 0 || (o.last_frame != -1 && o.last_frame < o.first_frame)) {
    return Status::Invalid(who + ": frame range must be ordered, from frame 0 on");
  }
  return Status::Ok();
}

Status ValidateClearanceSettings(const ClearanceSettings& settings) {
  if (!(settings.margin_m >= 0.0) || settings.max_iterations < 0) {
    return Status::Invalid("clearance settings out of range (margin >= 0, iterations >= 0)");
  }
  return Status::Ok();
}

double BoxDepth(const OrientedBox& o, const Vector3d& p, Vector3d* normal_ms) {
  const Vector3d q = o.rotation.conjugate() * (p - o.center);
  double depth = std::numeric_limits<double>::infinity();
  Vector3d n_ls = Vector3d::UnitZ();
  for (int a = 0; a < 3; ++a) {
    const double to_pos = o.half_extents[a] - q[a], to_neg = o.half_extents[a] + q[a];
    if (to_pos < depth) {
      depth = to_pos;
      n_ls = Vector3d::Unit(a);
    }
    if (to_neg < depth) {
      depth = to_neg;
      n_ls = -Vector3d::Unit(a);
    }
  }
  if (normal_ms) *normal_ms = o.rotation * n_ls;
  return depth;
}

Status KeepClear(const ClearanceModel& model, ClearanceData data) {
  const LimbRig& rig = model.rig;
  const LimbSolveSettings& limb_settings = model.limb_settings;
  const ClearanceSettings& settings = model.settings;
  const std::vector<Obstacle>& obstacles = model.obstacles;
  const std::vector<PlannedGoal>& plan = model.plan;
  Motion* motion = data.motion;
  ChainAnchors* anchors = data.anchors;
  LimbScratch* scratch = data.scratch;
  ClearanceReport* cr = data.report;
  std::vector<std::string>* warnings = data.warnings;
  const Skeleton& tgt = *rig.target;
  cr->checked = true;
  std::vector<Hand> hands;
  std::vector<int> hand_joints;
  for (Role r : {Role::kLeftHand, Role::kRightHand}) {
    const int j = (*rig.target_map)[r];
    if (j < 0) continue;
    const Limb l = LimbOf(tgt, *rig.target_map, j);
    if (l.upper < 0) continue;
    hands.push_back({j, l});
    hand_joints.push_back(j);
  }
  // Only the hands are read: FK of their chains, a subset track. A pass changes only the arms'
  // chains' rotations (AddWaypoints interpolates those), and only in the spans beside its
  // waypoints: after it FK is redone at the frames where one of them changed.
  std::vector<int> arm_joints;
  for (const Hand& h : hands) {
    const std::vector<int>& chain = rig.chains->joints[static_cast<int>(h.limb.chain)];
    arm_joints.insert(arm_joints.end(), chain.begin(), chain.end());
  }
  PoseTrack track;
  if (Status st = ForwardKinematicsSubsetUnchecked(tgt, *motion, hand_joints, &track); !st.ok()) return st;
  std::vector<Run> runs;
  Scan(track, hands, obstacles, plan, &runs, &cr->frames_inside_before, &cr->depth_before_m);
  cr->frames_inside_after = cr->frames_inside_before;
  cr->depth_after_m = cr->depth_before_m;
  std::vector<Quaterniond> before;
  std::vector<char> changed;
  for (int it = 0; it < settings.max_iterations && !runs.empty(); ++it) {
    cr->iterations = it + 1;
    CopyRotations(*motion, arm_joints, &before);
    for (size_t h = 0; h < hands.size(); ++h) {
      std::vector<int>* arm_anchors = &(*anchors)[static_cast<int>(hands[h].limb.chain)];
      if (Status st = AddWaypoints(rig, limb_settings, settings, runs, static_cast<int>(h), hands[h], motion,
                                   arm_anchors, scratch, &cr->waypoints);
          !st.ok()) {
        return st;
      }
    }
    ChangedFrames(*motion, arm_joints, before, &changed);
    UpdateForwardKinematicsSubset(tgt, *motion, changed, &track);
    Scan(track, hands, obstacles, plan, &runs, &cr->frames_inside_after, &cr->depth_after_m);
  }
  if (cr->frames_inside_after > 0) {
    warnings->push_back("clearance: a hand is still inside a tagged figure on " +
                        std::to_string(cr->frames_inside_after) + " frames (deepest " +
                        std::to_string(cr->depth_after_m) + " m)");
  }
  return Status::Ok();
}

}  // namespace mimic
