#include "mimic/retarget.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "mimic/rotation.h"

namespace mimic {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

constexpr double kRadToDeg = 57.29577951308232;

bool Finite(const Quaterniond& q) { return q.coeffs().allFinite() && q.squaredNorm() > 1e-12; }

std::string GoalName(int i) { return "goal " + std::to_string(i); }

bool IsAncestorOrSelf(const Skeleton& s, int a, int j) {
  for (int p = j; p >= 0; p = s.parents[p]) {
    if (p == a) return true;
  }
  return false;
}

// The limb a goal's effector belongs to: the nearest hand / foot role at or above it.
struct Limb {
  ChainKind chain = ChainKind::kRoot;
  int upper = -1, lower = -1, end = -1, clavicle = -1;
  bool arm = false;
};

// How a goal is met: on a limb (two-bone), by moving the root (hips on a seat), or by DLS over
// the effector's own chain (a head or chest goal).
enum class Solver { kNone, kLimb, kRoot, kChain };

Limb LimbOf(const Skeleton& s, const BoneMap& map, int effector) {
  const Role ends[4] = {Role::kLeftHand, Role::kRightHand, Role::kLeftFoot, Role::kRightFoot};
  for (int k = 0; k < 4; ++k) {
    const int e = map[ends[k]];
    if (e < 0 || !IsAncestorOrSelf(s, e, effector)) continue;
    Limb l;
    l.arm = k < 2;
    l.end = e;
    if (k == 0) { l.upper = map[Role::kLeftUpperArm]; l.lower = map[Role::kLeftForearm]; l.clavicle = map[Role::kLeftClavicle]; l.chain = ChainKind::kLeftArm; }
    if (k == 1) { l.upper = map[Role::kRightUpperArm]; l.lower = map[Role::kRightForearm]; l.clavicle = map[Role::kRightClavicle]; l.chain = ChainKind::kRightArm; }
    if (k == 2) { l.upper = map[Role::kLeftThigh]; l.lower = map[Role::kLeftShin]; l.chain = ChainKind::kLeftLeg; }
    if (k == 3) { l.upper = map[Role::kRightThigh]; l.lower = map[Role::kRightShin]; l.chain = ChainKind::kRightLeg; }
    if (l.upper >= 0 && l.lower >= 0) return l;
  }
  return Limb{};
}

Status ValidateRequest(const RetargetRequest& r, const RetargetSettings& settings) {
  if (!r.source || !r.source_motion || !r.target) return Status::Invalid("retarget needs a source skeleton, its motion and a target skeleton");
  if (Status st = r.source->Validate(); !st.ok()) return Status::Invalid("source skeleton: " + st.message);
  if (Status st = r.target->Validate(); !st.ok()) return Status::Invalid("target skeleton: " + st.message);
  if (Status st = r.source_motion->Validate(*r.source); !st.ok()) return Status::Invalid("source motion: " + st.message);
  if (Status st = r.source_map.Validate(*r.source); !st.ok()) return Status::Invalid("source " + st.message);
  if (Status st = r.target_map.Validate(*r.target); !st.ok()) return Status::Invalid("target " + st.message);
  if (!(settings.reach_tolerance_m > 0.0) || !(settings.spine_limit_rad >= 0.0) || !(settings.clavicle_limit_rad >= 0.0) ||
      !(settings.neck_share >= 0.0 && settings.neck_share <= 1.0)) {
    return Status::Invalid("retarget settings out of range (tolerance > 0, limits >= 0, neck_share in [0, 1])");
  }
  if (settings.mode != InterpolationMode::kProfile && settings.mode != InterpolationMode::kWarp) {
    return Status::Invalid("unknown interpolation mode");
  }
  const int nf = r.source_motion->num_frames, nt = r.target->num_joints();
  auto bad_frame = [nf](int f) { return f < 0 || f >= nf; };
  for (size_t i = 0; i < r.goals.size(); ++i) {
    const EffectorGoal& g = r.goals[i];
    const std::string who = GoalName(static_cast<int>(i));
    if (g.effector < 0 || g.effector >= nt) return Status::Invalid(who + ": effector " + std::to_string(g.effector) + " is not a target joint");
    if (bad_frame(g.frame)) return Status::Invalid(who + ": frame " + std::to_string(g.frame) + " is outside the clip of " + std::to_string(nf) + " frames");
    if ((g.hold_start < 0) != (g.hold_end < 0)) return Status::Invalid(who + ": give both hold ends or neither");
    if (g.hold_start >= 0 && (bad_frame(g.hold_start) || bad_frame(g.hold_end) || g.hold_start > g.hold_end ||
                              g.frame < g.hold_start || g.frame > g.hold_end)) {
      return Status::Invalid(who + ": hold [" + std::to_string(g.hold_start) + ", " + std::to_string(g.hold_end) +
                             "] must lie in the clip, be ordered and contain frame " + std::to_string(g.frame));
    }
    if (!g.effector_offset_ls.allFinite() || !g.location_ms.allFinite() || !g.relative_offset_ls.allFinite()) {
      return Status::Invalid(who + ": non-finite offset or location");
    }
    if (g.kind != GoalLocationKind::kAbsolute && g.kind != GoalLocationKind::kRelative) return Status::Invalid(who + ": unknown location kind");
    if (g.kind == GoalLocationKind::kRelative && (g.relative_joint < 0 || g.relative_joint >= nt)) {
      return Status::Invalid(who + ": relative joint " + std::to_string(g.relative_joint) + " is not a target joint");
    }
    if (g.kind == GoalLocationKind::kRelative && IsAncestorOrSelf(*r.target, g.effector, g.relative_joint)) {
      return Status::Invalid(who + ": relative joint '" + r.target->names[g.relative_joint] + "' moves with the effector itself");
    }
    if (g.keep_orientation && !Finite(g.orientation_ms)) return Status::Invalid(who + ": orientation is not a rotation");
  }
  for (size_t i = 0; i < r.gaze.size(); ++i) {
    if (bad_frame(r.gaze[i].frame)) return Status::Invalid("gaze " + std::to_string(i) + ": frame " + std::to_string(r.gaze[i].frame) + " is outside the clip");
    if (!r.gaze[i].point_ms.allFinite()) return Status::Invalid("gaze " + std::to_string(i) + ": non-finite point");
  }
  for (size_t i = 0; i < r.obstacles.size(); ++i) {
    const Obstacle& o = r.obstacles[i];
    const std::string who = "obstacle " + std::to_string(i);
    if (!o.center_ms.allFinite() || !Finite(o.rotation_ms) || !o.half_extents_m.allFinite() || !(o.half_extents_m.minCoeff() > 0.0)) {
      return Status::Invalid(who + ": needs a finite centre and rotation and half extents > 0");
    }
    if (o.first_frame < 0 || (o.last_frame != -1 && o.last_frame < o.first_frame)) return Status::Invalid(who + ": frame range must be ordered, from frame 0 on");
  }
  for (size_t i = 0; i < r.goals.size(); ++i) {
    if (r.goals[i].obstacle < -1 || r.goals[i].obstacle >= static_cast<int>(r.obstacles.size())) {
      return Status::Invalid(GoalName(static_cast<int>(i)) + ": obstacle " + std::to_string(r.goals[i].obstacle) + " is not in the request");
    }
  }
  const FootPlantSettings& feet = settings.feet;
  if (feet.enabled) {
    if (Status st = ValidateFloorContactOptions(feet.contact); !st.ok()) return st;
    if (!(feet.max_extension > 0.5 && feet.max_extension <= 1.0) || !(feet.root_ease_s >= 0.0) || !(feet.max_root_drop_m >= 0.0) ||
        !(feet.touch_window_s >= 0.0 && feet.touch_window_s <= 1.0) || !(feet.slide_speed_mps >= 0.0 && std::isfinite(feet.slide_speed_mps))) {
      return Status::Invalid("foot planting settings out of range (max_extension in (0.5, 1], ease, drop, slide speed >= 0, "
                             "touch window in [0, 1] s)");
    }
  }
  if (settings.clearance.enabled && (!(settings.clearance.margin_m >= 0.0) || settings.clearance.max_iterations < 0)) {
    return Status::Invalid("clearance settings out of range (margin >= 0, iterations >= 0)");
  }
  for (size_t i = 0; i < r.carried.size(); ++i) {
    const CarriedObject& c = r.carried[i];
    const std::string who = "carried object " + std::to_string(i);
    if (c.effector < 0 || c.effector >= nt) return Status::Invalid(who + ": effector is not a target joint");
    if (bad_frame(c.grasp_frame)) return Status::Invalid(who + ": grasp frame outside the clip");
    if (c.release_frame != -1 && (bad_frame(c.release_frame) || c.release_frame < c.grasp_frame)) {
      return Status::Invalid(who + ": release frame must be -1 or in the clip, not before the grasp");
    }
    if (!c.offset_position_ls.allFinite() || !Finite(c.offset_rotation_ls)) return Status::Invalid(who + ": non-finite grasp offset");
  }
  return Status::Ok();
}

// Frame f's local values into `pose`; its model-space values are not updated.
void CopyFrame(const Motion& m, int f, FramePose* pose) {
  const size_t base = static_cast<size_t>(f) * m.num_joints;
  std::copy(m.rotations.begin() + base, m.rotations.begin() + base + m.num_joints, pose->rotations.begin());
  std::copy(m.translations.begin() + base, m.translations.begin() + base + m.num_joints, pose->translations.begin());
}

void LoadFrame(const Motion& m, int f, FramePose* pose, const Skeleton& s) {
  CopyFrame(m, f, pose);
  pose->Update(s);
}

// As LoadFrame, with the model-space values of `joints` only (JointsWithAncestors); the
// others keep stale values and must not be read.
void LoadFrameJoints(const Motion& m, int f, FramePose* pose, const Skeleton& s, const std::vector<int>& joints) {
  CopyFrame(m, f, pose);
  pose->UpdateJoints(s, joints);
}


void AddKey(ChainKeys* keys, int frame, const FramePose& pose) {
  keys->frames.push_back(frame);
  for (int j : keys->joints) keys->rotations.push_back(pose.rotations[j]);
}

// Turns `joint` by `fraction` of the rotation taking the line of sight (origin, dir) onto the
// point.
void TurnToward(const Skeleton& s, int joint, const Vector3d& origin, const Vector3d& dir, const Vector3d& point,
                double fraction, FramePose* pose) {
  const Vector3d want = point - origin;
  if (want.norm() < 1e-9 || dir.norm() < 1e-9) return;
  const Quaterniond full = Quaterniond::FromTwoVectors(dir, want);
  RotateJointMs(s, joint, Quaterniond::Identity().slerp(fraction, full), pose);
}

Vector3d SightOrigin(const GazeRig& rig, const FramePose& pose) {
  const int h = rig.line_of_sight.head;
  return pose.positions_ms[h] + pose.rotations_ms[h] * rig.line_of_sight.origin_ls;
}

Vector3d SightDirection(const GazeRig& rig, const FramePose& pose) {
  return pose.rotations_ms[rig.line_of_sight.head] * rig.line_of_sight.forward_ls;
}

void SolveGaze(const Skeleton& s, const GazeRig& rig, const Vector3d& point, double neck_share, FramePose* pose) {
  if (rig.neck >= 0 && neck_share > 0.0) {
    TurnToward(s, rig.neck, SightOrigin(rig, *pose), SightDirection(rig, *pose), point, neck_share, pose);
  }
  // The head takes the rest; repeated because turning the head moves the eye midpoint (each
  // pass shrinks the miss by about origin offset / distance to the point).
  for (int pass = 0; pass < 40; ++pass) {
    const Vector3d dir = SightDirection(rig, *pose), to = point - SightOrigin(rig, *pose);
    if (std::atan2(dir.cross(to).norm(), dir.dot(to)) < 1e-10) break;
    TurnToward(s, rig.line_of_sight.head, SightOrigin(rig, *pose), dir, point, 1.0, pose);
  }
  for (int k = 0; k < 2; ++k) {
    const int e = rig.eyes[k];
    if (e < 0) continue;
    TurnToward(s, e, pose->positions_ms[e], pose->rotations_ms[e] * rig.eye_forward_ls[k], point, 1.0, pose);
  }
}

// Where a planted sole point goes and how: one goal per foot per segment of constant contact
// state (heel, both, toe) of a stance.
struct PlantInput {
  const Skeleton* target = nullptr;
  const Motion* source_motion = nullptr;
  FootPoints feet[2];
  Limb legs[2];
  std::vector<int> leg_joints[2];  // what reading a leg's points needs in FK (LoadFrameJoints)
  double floor_m = 0.0;  // the target's floor
  const SoleTracks* source = nullptr;  // the source's sole points, model space
  double scale = 1.0;    // target / source leg length
  int min_segment = 1;   // frames
  int release_frames = 0;
  double release_speed_mps = 0.2;
  double fps = 0.0;
  // Touchdown and lift-off next to a stance (frames where the mapped point is below
  // touch_height_m, at most touch_frames of them): the point moves at most slide_step_m per
  // frame horizontally.
  double touch_height_m = 0.05;
  int touch_frames = 0;
  double slide_step_m = 0.0;
};

// Two-bone solve of one planted-foot goal on `pose` (already loaded).
Status SolvePlant(const PlantInput& in, int side, const EffectorGoal& g, const Vector3d& pole, FramePose* pose) {
  const Skeleton& tgt = *in.target;
  const Limb& l = in.legs[side];
  IkTarget t;
  t.effector = l.end;
  const Vector3d point = pose->positions_ms[g.effector] + pose->rotations_ms[g.effector] * g.effector_offset_ls;
  t.offset_ls = pose->rotations_ms[l.end].conjugate() * (point - pose->positions_ms[l.end]);
  t.position_ms = g.location_ms;
  if (g.keep_orientation) {
    t.has_orientation = true;
    t.orientation_ms = g.orientation_ms;
  }
  TwoBoneOptions tb;
  tb.fallback_pole_ms = pole;
  IkReport rep;
  return SolveTwoBone(tgt, {l.upper, l.lower, l.end}, t, tb, pose, &rep);
}

// Contacts of each foot -> planted goals (in frame order per foot).
Status MakePlantGoals(const PlantInput& in, const FootReport& report, const Motion& motion, const Vector3d& pole,
                      FramePose* pose, std::vector<EffectorGoal>* goals, std::vector<int>* sides,
                      std::vector<double>* mapped_share) {
  const Skeleton& tgt = *in.target;
  const int nf = motion.num_frames;
  for (int side = 0; side < 2; ++side) {
    const FootPoints& fp = in.feet[side];
    std::vector<int> state(nf, 0);
    for (int k = 0; k < 2; ++k) {
      if (k == 1 && fp.toe < 0) continue;
      for (const ContactInterval& c : report.contacts[2 * side + k]) {
        for (int f = c.start; f <= c.end; ++f) state[f] |= 1 << k;
      }
    }
    // A state that lasts only a few frames inside a stance (a toe that stays down one frame
    // after the heel lifts) keeps the state before it: switching the planted point for so
    // short a time only makes the knee jump.
    for (int s = 0, last_state = 0; s < nf;) {
      int e = s;
      while (e + 1 < nf && state[e + 1] == state[s]) ++e;
      if (state[s] != 0 && last_state != 0 && e - s + 1 < in.min_segment) {
        for (int f = s; f <= e; ++f) state[f] = last_state;
      }
      last_state = state[s];
      s = e + 1;
    }
    bool heel_set = false, toe_set = false;
    Vector3d heel_anchor = Vector3d::Zero(), toe_anchor = Vector3d::Zero();
    std::optional<EffectorGoal> prev;
    // Mapped sole point k (0 heel, 1 toe) at frame f.
    auto mapped_point = [&](int f, int k) {
      LoadFrameJoints(motion, f, pose, tgt, in.leg_joints[side]);
      const int j = k == 1 ? fp.toe : fp.foot;
      return Vector3d(pose->positions_ms[j] + pose->rotations_ms[j] * (k == 1 ? fp.toe_offset_ls : fp.heel_offset_ls));
    };
    auto point_goal = [&](int f, int k, const Vector3d& location) {
      EffectorGoal g;
      g.effector = k == 1 ? fp.toe : fp.foot;
      g.effector_offset_ls = k == 1 ? fp.toe_offset_ls : fp.heel_offset_ls;
      g.frame = g.hold_start = g.hold_end = f;
      g.kind = GoalLocationKind::kAbsolute;
      g.location_ms = location;
      goals->push_back(g);
      sides->push_back(side);
      mapped_share->push_back(1.0);
    };
    // The horizontal step from a toward b, at most slide_step long.
    auto capped = [&](const Vector3d& a, const Vector3d& b) {
      Vector3d d(b.x() - a.x(), b.y() - a.y(), 0.0);
      const double n = d.norm();
      return n > in.slide_step_m ? Vector3d(d * (in.slide_step_m / n)) : d;
    };
    int free_from = 0;  // first frame after this foot's last goal
    for (int s = 0; s < nf;) {
      if (state[s] == 0) {
        heel_set = toe_set = false;
        prev.reset();
        ++s;
        continue;
      }
      int e = s;
      while (e + 1 < nf && state[e + 1] == state[s]) ++e;
      // Touchdown: the frames before the stance where the mapped point is already near the
      // floor. The capture's foot often still slides there (a heel strike moving 1 m/s at
      // 3 cm); the point slows to slide_step per frame instead, and the stance holds where it
      // then lands (the rest of the distance is closed by the release, in the air).
      Vector3d landing_shift = Vector3d::Zero();
      if (!prev && in.touch_frames > 0 && in.slide_step_m > 0.0) {
        const int k = state[s] == 2 ? 1 : 0;
        int a = s;
        while (a - 1 >= std::max(free_from, s - in.touch_frames) && state[a - 1] == 0 &&
               mapped_point(a - 1, k).z() - in.floor_m < in.touch_height_m) {
          --a;
        }
        if (a < s) {
          std::vector<Vector3d> track;
          for (int f = a; f <= s; ++f) track.push_back(mapped_point(f, k));
          Vector3d q = track[0];
          std::vector<Vector3d> slowed{q};
          for (size_t i = 1; i < track.size(); ++i) {
            q += capped(q, track[i]);
            q.z() = track[i].z();
            slowed.push_back(q);
          }
          landing_shift = slowed.back() - track.back();
          landing_shift.z() = 0.0;
          if (landing_shift.norm() > 1e-6) {
            for (int f = a; f < s; ++f) point_goal(f, k, slowed[f - a]);
          } else {
            landing_shift.setZero();
          }
        }
      }
      LoadFrameJoints(motion, s, pose, tgt, in.leg_joints[side]);
      // Continue from where the previous segment's solve left the foot, so nothing jumps.
      if (prev) {
        if (Status st = SolvePlant(in, side, *prev, pole, pose); !st.ok()) return st;
      }
      const bool first = !prev.has_value();
      const Vector3d heel_p = pose->positions_ms[fp.foot] + pose->rotations_ms[fp.foot] * fp.heel_offset_ls;
      const Vector3d toe_p = fp.toe >= 0 ? Vector3d(pose->positions_ms[fp.toe] + pose->rotations_ms[fp.toe] * fp.toe_offset_ls) : heel_p;
      // A stance starts where the mapped foot touches, never below the target's floor.
      auto on_floor = [&](const Vector3d& p) {
        return first ? Vector3d(Vector3d(p.x(), p.y(), std::max(p.z(), in.floor_m)) + landing_shift) : p;
      };
      EffectorGoal g;
      g.frame = s;
      g.hold_start = s;
      g.hold_end = e;
      g.kind = GoalLocationKind::kAbsolute;
      // An anchor lasts while its point stays down: a heel that lifts while the foot pivots
      // on the toe lands again where the pivot put it, not where it first stood.
      if (state[s] == 2) heel_set = false;
      if (state[s] == 1) toe_set = false;
      if (state[s] == 2) {
        if (!toe_set) toe_anchor = on_floor(toe_p);
        toe_set = true;
        g.effector = fp.toe;
        g.effector_offset_ls = fp.toe_offset_ls;
        g.location_ms = toe_anchor;
      } else {
        g.effector = fp.foot;
        g.effector_offset_ls = fp.heel_offset_ls;
        if (state[s] == 3) {
          // Heel and toe down: the heel holds and the foot keeps the mapped foot's turn from
          // the shin. Holding its model-space frame fixed, or turning it so the toe stays on
          // its first spot (both tried), made the knee jump or the heel skate where the
          // capture pivots on the toe; the toe's own jitter is left as captured.
          if (!heel_set) {
            heel_anchor = on_floor(heel_p);
          }
          toe_set = false;  // a toe-only segment after this starts where this one leaves the toe
        } else if (!heel_set) {
          heel_anchor = on_floor(heel_p);
        }
        heel_set = true;
        g.location_ms = heel_anchor;
      }
      // One goal per frame: the planted point holds its place on the floor plane (x, y) and
      // follows only the source's own height change of that point since the segment began,
      // scaled to the target (a heel rising inside the contact rises on the target too).
      // Following the source's horizontal residual too (tried) copies its skating.
      const std::vector<Vector3d>& src_track = in.source->tracks[2 * side + (state[s] == 2 ? 1 : 0)];
      int stance_end = e;
      while (stance_end + 1 < nf && state[stance_end + 1] != 0) ++stance_end;
      // The release is as long as it takes to close the gap to the mapped foot at the stance's
      // end at release_speed (the smoothstep's peak is 1.5x its mean); none at the clip's end.
      int release = 0;
      if (stance_end < nf - 1) {
        LoadFrameJoints(motion, stance_end, pose, tgt, in.leg_joints[side]);
        const Vector3d mapped_end = pose->positions_ms[g.effector] + pose->rotations_ms[g.effector] * g.effector_offset_ls;
        const double gap = (mapped_end - g.location_ms).head<2>().norm();
        release = std::max(in.release_frames, static_cast<int>(std::ceil(1.5 * gap / in.release_speed_mps * in.fps)));
      }
      Vector3d held = g.location_ms;
      for (int f = s; f <= e; ++f) {
        EffectorGoal gf = g;
        gf.frame = gf.hold_start = gf.hold_end = f;
        held = g.location_ms + in.scale * Vector3d(0.0, 0.0, src_track[f].z() - src_track[s].z());
        gf.location_ms = held;
        double share = 0.0;
        // Over the stance's last frames the point eases back onto the mapped foot, so the
        // leg leaves the contact from where the swing continues (no knee snap at lift-off).
        const int to_end = stance_end - f;
        if (to_end < release) {
          LoadFrameJoints(motion, f, pose, tgt, in.leg_joints[side]);
          const Vector3d mapped = pose->positions_ms[gf.effector] + pose->rotations_ms[gf.effector] * gf.effector_offset_ls;
          double w = 1.0 - static_cast<double>(to_end + 1) / (release + 1);
          w = w * w * (3.0 - 2.0 * w);
          gf.location_ms = (1.0 - w) * held + w * mapped;
          share = w;
        }
        goals->push_back(gf);
        sides->push_back(side);
        mapped_share->push_back(share);
      }
      prev = goals->back();
      if (state[s] == 2) toe_anchor = held; else heel_anchor = held;
      free_from = e + 1;
      // Lift-off: while the mapped point is still near the floor after the stance, it leaves
      // at most slide_step per frame, then closes the lag in the air like a release.
      if (e == stance_end && e + 1 < nf && in.touch_frames > 0 && in.slide_step_m > 0.0) {
        const int k = state[e] == 2 ? 1 : 0;
        Vector3d q = goals->back().location_ms;
        std::vector<Vector3d> slowed;
        int f = e + 1;
        Vector3d p = Vector3d::Zero();
        double lag = 0.0;
        for (; f < nf && f <= e + in.touch_frames && state[f] == 0; ++f) {
          p = mapped_point(f, k);
          if (p.z() - in.floor_m >= in.touch_height_m) break;
          q += capped(q, p);
          q.z() = p.z();
          slowed.push_back(q);
          lag = std::max(lag, (p - q).norm());
        }
        if (lag > 1e-6) {
          for (size_t i = 0; i < slowed.size(); ++i) point_goal(e + 1 + static_cast<int>(i), k, slowed[i]);
          const Vector3d gap = slowed.back() - mapped_point(e + static_cast<int>(slowed.size()), k);
          const int catch_up = std::max(in.release_frames, static_cast<int>(std::ceil(1.5 * gap.norm() / in.release_speed_mps * in.fps)));
          int g = e + 1 + static_cast<int>(slowed.size());
          for (int i = 1; i <= catch_up && g < nf && state[g] == 0; ++i, ++g) {
            double w = static_cast<double>(i) / (catch_up + 1);
            w = w * w * (3.0 - 2.0 * w);
            point_goal(g, k, mapped_point(g, k) + (1.0 - w) * gap);
          }
          free_from = g;
        }
      }
      s = e + 1;
    }
  }
  return Status::Ok();
}

// Root lowering (model space metres, per frame) so no planted leg needs more than
// max_extension of its reach: per frame the drop each planted leg needs, then spread by a max
// filter of half-width w and a normalised Gaussian window of the same half-width (which keeps
// the result at or above the need at every frame).
void PlantRootDrop(const PlantInput& in, const std::vector<EffectorGoal>& goals, const std::vector<int>& sides,
                   const Motion& motion, const FootPlantSettings& settings, FramePose* pose, std::vector<double>* drop) {
  const Skeleton& tgt = *in.target;
  const int nf = motion.num_frames;
  std::vector<double> need(nf, 0.0);
  std::vector<Vector3d> heads;
  std::vector<Quaterniond> rests;
  RestPose(tgt, &heads, &rests);
  for (size_t i = 0; i < goals.size(); ++i) {
    const EffectorGoal& g = goals[i];
    const Limb& l = in.legs[sides[i]];
    const double reach = settings.max_extension * ((heads[l.lower] - heads[l.upper]).norm() + (heads[l.end] - heads[l.lower]).norm());
    for (int f = g.first(); f <= g.last(); ++f) {
      LoadFrameJoints(motion, f, pose, tgt, in.leg_joints[sides[i]]);
      const Vector3d point = pose->positions_ms[g.effector] + pose->rotations_ms[g.effector] * g.effector_offset_ls;
      const Quaterniond r_end = g.keep_orientation ? g.orientation_ms : pose->rotations_ms[l.end];
      const Vector3d offset_ls = pose->rotations_ms[l.end].conjugate() * (point - pose->positions_ms[l.end]);
      const Vector3d ankle = g.location_ms - r_end * offset_ls;
      const Vector3d d = ankle - pose->positions_ms[l.upper];
      // A leg the mapped pose already holds this straight (standing) may stay so.
      const double full = reach / settings.max_extension;
      const double mapped = (pose->positions_ms[l.end] - pose->positions_ms[l.upper]).norm();
      const double allowed = std::min(std::max(reach, mapped), 0.999 * full);
      if (d.norm() <= allowed) continue;
      const double h = d.head<2>().norm();
      const double dz = h < allowed ? -std::sqrt(allowed * allowed - h * h) - d.z() : -d.z();
      need[f] = std::max(need[f], std::clamp(dz, 0.0, settings.max_root_drop_m));
    }
  }
  drop->assign(nf, 0.0);
  if (std::all_of(need.begin(), need.end(), [](double n) { return n == 0.0; })) return;
  const int w = std::max(1, static_cast<int>(std::lround(settings.root_ease_s * motion.fps)));
  std::vector<double> wide(nf, 0.0);
  for (int f = 0; f < nf; ++f) {
    for (int k = std::max(0, f - w); k <= std::min(nf - 1, f + w); ++k) wide[f] = std::max(wide[f], need[k]);
  }
  const double sigma = 0.5 * w;
  std::vector<double> window(2 * w + 1);
  double weight = 0.0;
  for (int k = -w; k <= w; ++k) weight += window[k + w] = std::exp(-0.5 * k * k / (sigma * sigma));
  for (int f = 0; f < nf; ++f) {
    double sum = 0.0;
    for (int k = -w; k <= w; ++k) sum += window[k + w] * wide[std::clamp(f + k, 0, nf - 1)];
    (*drop)[f] = sum / weight;
  }
}

// Depth of `p` inside the box (> 0 inside) and the outward normal of the nearest face.
double BoxDepth(const Obstacle& o, const Vector3d& p, Vector3d* normal_ms) {
  const Vector3d q = o.rotation_ms.conjugate() * (p - o.center_ms);
  double depth = std::numeric_limits<double>::infinity();
  Vector3d n_ls = Vector3d::UnitZ();
  for (int a = 0; a < 3; ++a) {
    const double to_pos = o.half_extents_m[a] - q[a], to_neg = o.half_extents_m[a] + q[a];
    if (to_pos < depth) { depth = to_pos; n_ls = Vector3d::Unit(a); }
    if (to_neg < depth) { depth = to_neg; n_ls = -Vector3d::Unit(a); }
  }
  if (normal_ms) *normal_ms = o.rotation_ms * n_ls;
  return depth;
}

}  // namespace

Vector3d GoalLocation(const EffectorGoal& goal, const Vector3d* positions_ms, const Quaterniond* rotations_ms) {
  if (goal.kind == GoalLocationKind::kAbsolute) return goal.location_ms;
  return positions_ms[goal.relative_joint] + rotations_ms[goal.relative_joint] * goal.relative_offset_ls;
}

Result<GazeRig> MakeGazeRig(const Skeleton& skeleton, const BoneMap& map, const LineOfSight& given) {
  if (Status st = map.Validate(skeleton); !st.ok()) return st;
  GazeRig rig;
  rig.neck = map[Role::kNeck];
  rig.eyes[0] = map[Role::kLeftEye];
  rig.eyes[1] = map[Role::kRightEye];
  std::vector<Vector3d> heads;
  std::vector<Quaterniond> rest;
  RestPose(skeleton, &heads, &rest);
  if (given.head >= 0) {
    if (given.head >= skeleton.num_joints() || !given.origin_ls.allFinite() || !given.forward_ls.allFinite() ||
        given.forward_ls.norm() < 1e-9) {
      return Status::Invalid("line of sight: head joint, origin or forward is not usable");
    }
    rig.line_of_sight = given;
    rig.line_of_sight.forward_ls.normalize();
  } else {
    Result<LineOfSight> los = FindLineOfSight(skeleton);
    const int head = map[Role::kHead];
    if (los.ok() && (head < 0 || los.value.head == head)) {
      rig.line_of_sight = los.value;
    } else {
      // Names and roles disagree (or no name says head): the mapped head, forward = left x up.
      if (head < 0) return Status::Invalid("gaze needs the 'head' role mapped on the target (or a line of sight)");
      Vector3d lateral = Vector3d::Zero();
      for (auto pr : {std::make_pair(Role::kLeftUpperArm, Role::kRightUpperArm), std::make_pair(Role::kLeftThigh, Role::kRightThigh)}) {
        if (lateral.norm() < 1e-6 && map[pr.first] >= 0 && map[pr.second] >= 0) lateral = heads[map[pr.first]] - heads[map[pr.second]];
      }
      lateral.z() = 0.0;
      if (lateral.norm() < 1e-6) return Status::Invalid("gaze: cannot find the target's forward axis; give a line of sight");
      rig.line_of_sight.head = head;
      rig.line_of_sight.eyes.clear();
      Vector3d origin = Vector3d::Zero();
      int n = 0;
      for (int e : rig.eyes) {
        if (e >= 0) { origin += heads[e]; ++n; }
      }
      const Vector3d forward_ms = lateral.normalized().cross(Vector3d::UnitZ());
      rig.line_of_sight.origin_ls = n > 0 ? Vector3d(rest[head].conjugate() * (origin / n - heads[head]))
                                          : EstimatedEyeOrigin(skeleton, head, Vector3d::UnitZ(), forward_ms);
      rig.line_of_sight.forward_ls = rest[head].conjugate() * forward_ms;
    }
  }
  const int h = rig.line_of_sight.head;
  rig.forward_ms = rest[h] * rig.line_of_sight.forward_ls;
  for (int k = 0; k < 2; ++k) {
    if (rig.eyes[k] >= 0) rig.eye_forward_ls[k] = rest[rig.eyes[k]].conjugate() * rig.forward_ms;
  }
  return rig;
}

double GazeErrorDeg(const GazeRig& rig, const FramePose& pose, const Vector3d& point_ms) {
  auto angle = [](const Vector3d& a, const Vector3d& b) { return std::atan2(a.cross(b).norm(), a.dot(b)) * kRadToDeg; };
  double worst = angle(SightDirection(rig, pose), point_ms - SightOrigin(rig, pose));
  for (int k = 0; k < 2; ++k) {
    const int e = rig.eyes[k];
    if (e >= 0) worst = std::max(worst, angle(pose.rotations_ms[e] * rig.eye_forward_ls[k], point_ms - pose.positions_ms[e]));
  }
  return worst;
}

Status Retarget(const RetargetRequest& request, const RetargetSettings& settings, RetargetResult* result,
                RetargetContext* context) {
  if (Status st = ValidateRequest(request, settings); !st.ok()) return st;
  RetargetContext local;
  RetargetContext& ctx = context ? *context : local;
  const Skeleton& src = *request.source;
  const Skeleton& tgt = *request.target;
  const Motion& src_motion = *request.source_motion;
  const BoneMap& tmap = request.target_map;
  const int nf = src_motion.num_frames, nt = tgt.num_joints();
  RetargetResult& out = *result;
  out.warnings.clear();
  out.feet = FootReport();
  out.clearance = ClearanceReport();
  // The caller's goals, then the planted-foot goals of stage 0 (reported in out.feet).
  std::vector<EffectorGoal> goals = request.goals;
  const size_t nu = goals.size();

  // Soles and knees from one FK pass where the rig has both (else what it has).
  auto leg_tracks = [](const Skeleton& s, const BoneMap& map, const Motion& m, const FootPoints* feet, SoleTracks* soles,
                       KneeAngles* knees, bool* have_soles, bool* have_knees) {
    *have_soles = *have_knees = false;
    if (feet && ComputeLegTracks(s, map, m, feet, soles, knees, true).ok()) {
      *have_soles = *have_knees = true;
      return;
    }
    if (feet) *have_soles = ComputeSoleTracks(s, m, feet, soles, true).ok();
    *have_knees = ComputeKneeAngles(s, map, m, knees, true).ok();
  };
  // The source's soles and knees (floor contacts and the report), and its floor: the plane the
  // hips' height is measured from in the transfer.
  FootPoints source_feet[2];
  bool have_source_feet = true;
  for (int side = 0; side < 2; ++side) {
    Result<FootPoints> a = MakeFootPoints(src, request.source_map, side == 0);
    have_source_feet = have_source_feet && a.ok();
    if (a.ok()) source_feet[side] = a.value;
  }
  SoleTracks source_soles;
  KneeAngles source_knees;
  bool have_source_soles = false, have_source_knees = false;
  leg_tracks(src, request.source_map, src_motion, have_source_feet ? source_feet : nullptr, &source_soles, &source_knees,
             &have_source_soles, &have_source_knees);
  const bool floor_given = std::isfinite(settings.feet.floor_height_m);
  TransferOptions transfer_options = settings.transfer;
  if (floor_given) {
    transfer_options.floor_m = settings.feet.floor_height_m;
  } else if (have_source_soles) {
    transfer_options.floor_m = LowestSoleHeight(source_soles);
  }

  // 1. Transfer.
  if (Status st = PrepareTransfer(src, request.source_map, tgt, tmap, transfer_options, &ctx.setup); !st.ok()) return st;
  out.warnings = ctx.setup.warnings;
  // Inputs were validated above; the setup was made for these rigs.
  if (Status st = TransferMotionUnchecked(ctx.setup, src, src_motion, tgt, &out.motion, &ctx.transfer); !st.ok()) return st;
  if (settings.keep_mapped) {
    out.mapped = out.motion;
  } else {
    out.mapped = Motion();
  }
  // The naive copy's soles and knees, for planting and the report, taken now: out.mapped is
  // not kept unless asked for (it is as large as the result).
  SoleTracks naive_soles;
  KneeAngles naive_knees;
  bool have_naive_soles = false, have_naive_knees = false;
  {
    Result<FootPoints> left = MakeFootPoints(tgt, tmap, true), right = MakeFootPoints(tgt, tmap, false);
    const FootPoints feet[2] = {left.ok() ? left.value : FootPoints(), right.ok() ? right.value : FootPoints()};
    leg_tracks(tgt, tmap, out.motion, left.ok() && right.ok() ? feet : nullptr, &naive_soles, &naive_knees,
               &have_naive_soles, &have_naive_knees);
  }
  Result<ChainDecomposition> chains = DecomposeChains(tgt, tmap);
  if (!chains.ok()) return chains.status;
  out.chains = std::move(chains.value);

  auto chain_keys = [&](ChainKind kind) {
    ChainKeys k;
    k.joints = out.chains.joints[static_cast<int>(kind)];
    for (int j : k.joints) {
      if (ctx.setup.source_of_target[j] >= 0) k.source_joints.push_back(ctx.setup.source_of_target[j]);
    }
    return k;
  };

  ctx.pose.Resize(nt);
  FramePose& pose = ctx.pose;
  size_t ng = goals.size();
  out.goals.assign(ng, GoalReport());

  for (int f = 0; f < nf && out.warnings.size() < 64; ++f) {
    bool moved = false;
    for (int j = 1; j < src.num_joints(); ++j) moved |= src_motion.translation(f, j).squaredNorm() > 1e-12;
    if (moved) {
      out.warnings.push_back("source animates translations of joints other than the root; they are not transferred");
      break;
    }
  }

  // Frames with goals, in order, and which goals are active there (root goals apart: they are
  // met first, by moving the root).
  std::map<int, std::vector<int>> goals_at, root_goals_at;
  std::vector<Limb> limbs(ng);
  std::vector<Solver> solver(ng, Solver::kNone);
  std::vector<std::vector<DlsJoint>> chain_dls(ng);
  for (size_t i = 0; i < ng; ++i) {
    const EffectorGoal& g = goals[i];
    limbs[i] = LimbOf(tgt, tmap, g.effector);
    if (limbs[i].upper >= 0) {
      solver[i] = Solver::kLimb;
    } else if (g.effector == 0) {
      solver[i] = Solver::kRoot;
    } else {
      // Up to four ancestors within the effector's own chain, so other chains' keys stand.
      const int chain = out.chains.chain_of_joint[g.effector];
      for (int p = tgt.parents[g.effector]; p > 0 && chain_dls[i].size() < 4 && out.chains.chain_of_joint[p] == chain; p = tgt.parents[p]) {
        chain_dls[i].push_back({p, settings.spine_limit_rad * 2.0, 1.0});
      }
      if (!chain_dls[i].empty()) solver[i] = Solver::kChain;
      limbs[i].chain = static_cast<ChainKind>(chain);
    }
    if (solver[i] == Solver::kNone) {
      out.warnings.push_back(GoalName(static_cast<int>(i)) + ": effector '" + tgt.names[g.effector] +
                             "' has no joint above it to move; left as mapped");
      continue;
    }
    if (g.keep_orientation && solver[i] != Solver::kLimb) {
      out.warnings.push_back(GoalName(static_cast<int>(i)) + ": orientation is kept only for hands and feet");
    }
    for (int f = g.first(); f <= g.last(); ++f) {
      (solver[i] == Solver::kRoot ? root_goals_at : goals_at)[f].push_back(static_cast<int>(i));
    }
  }
  // Absolute goals first: a relative goal may hang on a limb another goal moves (hands meeting).
  for (auto& [f, active] : goals_at) {
    std::stable_sort(active.begin(), active.end(), [&](int a, int b) {
      return goals[a].kind < goals[b].kind;
    });
  }

  std::vector<Vector3d> heads;
  std::vector<Quaterniond> rests;
  RestPose(tgt, &heads, &rests);
  Vector3d forward(0.0, -1.0, 0.0);
  if (Result<GazeRig> gr = MakeGazeRig(tgt, tmap, request.line_of_sight); gr.ok()) forward = gr.value.forward_ms;

  // The wrist (ankle) point a goal asks for, and the limb's end-effector target.
  auto make_target = [&](int gi, const FramePose& p) {
    const EffectorGoal& g = goals[gi];
    const Limb& l = limbs[gi];
    IkTarget t;
    t.effector = l.end;
    // Effector below the hand (a finger, CMU's "lhand"): its point in the hand's frame is
    // fixed while the arm turns.
    const Vector3d point = p.positions_ms[g.effector] + p.rotations_ms[g.effector] * g.effector_offset_ls;
    t.offset_ls = p.rotations_ms[l.end].conjugate() * (point - p.positions_ms[l.end]);
    t.position_ms = GoalLocation(g, p.positions_ms.data(), p.rotations_ms.data());
    if (g.keep_orientation) {
      t.has_orientation = true;
      t.orientation_ms = (g.orientation_ms.normalized() * (p.rotations_ms[g.effector].conjugate() * p.rotations_ms[l.end])).normalized();
    }
    return t;
  };
  auto reach_of = [&](const Limb& l) {
    return (heads[l.lower] - heads[l.upper]).norm() + (heads[l.end] - heads[l.lower]).norm();
  };

  // 1b. Root goals: the root moves (translation only) so the effector point lands on the
  // location; the offsets are blended between key frames by the source root's travelled
  // distance (the translational analogue of s_hat) and eased out beyond the first / last key.
  if (!root_goals_at.empty()) {
    std::vector<int> frames;
    std::vector<Vector3d> deltas;
    for (const auto& [f, active] : root_goals_at) {
      if (active.size() > 1) out.warnings.push_back("several root goals at frame " + std::to_string(f) + "; the last wins");
      LoadFrame(out.motion, f, &pose, tgt);
      const EffectorGoal& g = goals[active.back()];
      const Vector3d point = pose.positions_ms[0] + pose.rotations_ms[0] * g.effector_offset_ls;
      frames.push_back(f);
      deltas.push_back(GoalLocation(g, pose.positions_ms.data(), pose.rotations_ms.data()) - point);
    }
    std::vector<double> travel(nf, 0.0);
    for (int f = 1; f < nf; ++f) travel[f] = travel[f - 1] + (src_motion.translation(f, 0) - src_motion.translation(f - 1, 0)).norm();
    const Quaterniond to_local = tgt.rest_rotations_ls[0].conjugate();
    size_t k = 0;
    for (int f = 0; f < nf; ++f) {
      while (k + 1 < frames.size() && frames[k + 1] <= f) ++k;
      Vector3d d;
      // Beyond the keys the offset eases out over one second: a held offset would leave a
      // standing character floating or sunk.
      const double ease = src_motion.fps;
      auto smooth = [](double x) { x = std::clamp(x, 0.0, 1.0); return x * x * (3.0 - 2.0 * x); };
      if (f <= frames.front()) {
        d = deltas.front() * smooth(1.0 - (frames.front() - f) / ease);
      } else if (k + 1 >= frames.size()) {
        d = deltas.back() * smooth(1.0 - (f - frames.back()) / ease);
      } else {
        const double span = travel[frames[k + 1]] - travel[frames[k]];
        const double s_hat = span > 1e-9 ? (travel[f] - travel[frames[k]]) / span
                                         : static_cast<double>(f - frames[k]) / (frames[k + 1] - frames[k]);
        d = (1.0 - s_hat) * deltas[k] + s_hat * deltas[k + 1];
      }
      out.motion.translations[static_cast<size_t>(f) * nt] += to_local * d;
    }
  }

  // 0. Floor contacts -> planted feet (after the root goals: they move the hips).
  PlantInput plant;
  plant.target = &tgt;
  plant.source_motion = &src_motion;
  plant.source = &source_soles;
  plant.min_segment = std::max(1, static_cast<int>(std::lround(settings.feet.min_segment_s * src_motion.fps)));
  plant.release_speed_mps = settings.feet.release_speed_mps;
  plant.fps = src_motion.fps;
  plant.release_frames = std::max(0, static_cast<int>(std::lround(settings.feet.release_s * src_motion.fps)));
  plant.touch_height_m = settings.feet.skate.height_m;
  plant.touch_frames = std::max(0, static_cast<int>(std::lround(settings.feet.touch_window_s * src_motion.fps)));
  plant.slide_step_m = settings.feet.slide_speed_mps / src_motion.fps;
  {
    bool ok = have_source_soles;
    for (int side = 0; side < 2 && ok; ++side) {
      Result<FootPoints> b = MakeFootPoints(tgt, tmap, side == 0);
      ok = b.ok();
      if (!ok) break;
      plant.feet[side] = b.value;
      plant.legs[side] = LimbOf(tgt, tmap, b.value.foot);
      ok = plant.legs[side].upper >= 0 && (b.value.toe < 0 || LimbOf(tgt, tmap, b.value.toe).end == b.value.foot);
      plant.leg_joints[side] = JointsWithAncestors(tgt, {b.value.foot, b.value.toe});
    }
    // Stride and drop scale: the transfer's root scale (leg-length ratio unless the caller set one).
    plant.scale = ctx.setup.root_scale;
    if (ok) ok = have_naive_soles;
    if (ok) {
      FootReport& fr = out.feet;
      fr.measured = true;
      // The mapped hips stand above the source's floor; the target's floor is the given plane,
      // else the same definition on the naive copy.
      fr.source_floor_m = ctx.transfer.floor_m;
      fr.target_floor_m = floor_given ? settings.feet.floor_height_m : LowestSoleHeight(naive_soles);
      plant.floor_m = fr.target_floor_m;
      for (int k = 0; k < 4; ++k) {
        if (source_soles.tracks[k].empty()) continue;
        if (Status st = DetectFloorContacts(source_soles.tracks[k].data(), nf, src_motion.fps, fr.source_floor_m,
                                            settings.feet.contact, &fr.contacts[k]); !st.ok()) return st;
      }
    } else if (settings.feet.enabled) {
      out.warnings.push_back("feet: the rigs do not map thighs, shins and feet on both sides; feet are not planted");
    }
  }
  std::vector<int> plant_side;
  if (settings.feet.enabled && out.feet.measured) {
    // Goals, then the root lowering they need; then once more on the lowered motion, so each
    // segment continues from the pose the limbs stage will actually solve (the lowering turns
    // the feet a little), and whatever lowering is still needed is added. The goals of that
    // last round move down with its lowering by their share taken from the mapped foot
    // (release, touchdown, lift-off; held points stay): a released leg then meets the swing
    // in the mapped pose, and no correction left at a stance's end bends the swing knee
    // between two stances (where the clip's largest knee jumps are).
    std::vector<EffectorGoal> kept;
    const Quaterniond to_local = tgt.rest_rotations_ls[0].conjugate();
    std::vector<double> total_drop(nf, 0.0), drop, applied(nf, 0.0);
    std::vector<double> kept_share;
    std::vector<EffectorGoal> planted;
    std::vector<int> sides;
    std::vector<double> share;
    for (int round = 0; round < 2; ++round) {
      planted.clear();
      sides.clear();
      share.clear();
      if (Status st = MakePlantGoals(plant, out.feet, out.motion, forward, &pose, &planted, &sides, &share); !st.ok()) return st;
      // A caller's goal on a leg wins over planting there (the others kept in order, in place:
      // a long clip has a goal per planted frame).
      size_t n = 0;
      for (size_t p = 0; p < planted.size(); ++p) {
        bool clash = false;
        for (size_t i = 0; i < nu; ++i) {
          if (limbs[i].chain != plant.legs[sides[p]].chain || solver[i] != Solver::kLimb) continue;
          clash |= goals[i].first() <= planted[p].last() && planted[p].first() <= goals[i].last();
        }
        if (clash) continue;
        if (n != p) {
          planted[n] = std::move(planted[p]);
          sides[n] = sides[p];
          share[n] = share[p];
        }
        ++n;
      }
      planted.erase(planted.begin() + static_cast<std::ptrdiff_t>(n), planted.end());
      sides.resize(n);
      share.resize(n);
      kept.swap(planted);
      plant_side.swap(sides);
      kept_share.swap(share);
      PlantRootDrop(plant, kept, plant_side, out.motion, settings.feet, &pose, &drop);
      for (int f = 0; f < nf; ++f) {
        applied[f] = std::min(drop[f], std::max(0.0, settings.feet.max_root_drop_m - total_drop[f]));
        out.motion.translations[static_cast<size_t>(f) * nt] += to_local * Vector3d(0.0, 0.0, -applied[f]);
        total_drop[f] += applied[f];
        out.feet.root_drop_m = std::max(out.feet.root_drop_m, total_drop[f]);
      }
    }
    for (size_t p = 0; p < kept.size(); ++p) kept[p].location_ms.z() -= kept_share[p] * applied[kept[p].frame];
    goals.reserve(goals.size() + kept.size());
    limbs.reserve(goals.capacity());
    solver.reserve(goals.capacity());
    chain_dls.reserve(goals.capacity());
    for (size_t p = 0; p < kept.size(); ++p) {
      const int gi = static_cast<int>(goals.size());
      goals.push_back(std::move(kept[p]));
      limbs.push_back(plant.legs[plant_side[p]]);
      solver.push_back(Solver::kLimb);
      chain_dls.emplace_back();
      for (int f = goals[gi].first(); f <= goals[gi].last(); ++f) goals_at[f].push_back(gi);
    }
    ng = goals.size();
    out.goals.assign(ng, GoalReport());
    out.feet.planted = true;
    out.feet.plant_goals = static_cast<int>(kept.size());
    for (auto& [f, active] : goals_at) {
      std::stable_sort(active.begin(), active.end(), [&](int a, int b) { return goals[a].kind < goals[b].kind; });
    }
  }

  // The joints whose model-space values a goal's solve and report read: its effector and the
  // joint a relative goal hangs on, with their ancestors (the limb and any DLS chain are
  // ancestors of the effector). Frames load those only: a planted foot reads one leg.
  auto reads_of_goal = [&](const EffectorGoal& g, std::vector<int>* joints) {
    joints->push_back(g.effector);
    if (g.kind == GoalLocationKind::kRelative) joints->push_back(g.relative_joint);
  };
  std::vector<int> frame_reads;
  std::vector<int> frame_joints;
  auto joints_read = [&](const std::vector<int>& active) -> const std::vector<int>& {
    frame_reads.clear();
    for (int gi : active) reads_of_goal(goals[gi], &frame_reads);
    frame_joints = JointsWithAncestors(tgt, frame_reads);
    return frame_joints;
  };

  // Frames each chain was keyed at by an earlier stage: later stages keep them as anchors.
  std::array<std::vector<int>, kChainCount> anchors;

  // 2. Spine pass.
  const std::vector<int>& spine_joints = out.chains.joints[static_cast<int>(ChainKind::kSpine)];
  if (settings.spine_assist && !spine_joints.empty() && !goals_at.empty()) {
    ChainKeys keys = chain_keys(ChainKind::kSpine);
    // Per arm: the spine joints the shoulder hangs from (not bones the spine chain merely
    // carries, e.g. breasts under the chest).
    std::vector<DlsJoint> arm_dls[2];
    for (int side = 0; side < 2; ++side) {
      const int upper = tmap[side == 0 ? Role::kLeftUpperArm : Role::kRightUpperArm];
      for (int j : spine_joints) {
        if (upper >= 0 && IsAncestorOrSelf(tgt, j, upper)) arm_dls[side].push_back({j, settings.spine_limit_rad, 2.0});
      }
    }
    for (const auto& [f, active] : goals_at) {
      if (std::none_of(active.begin(), active.end(), [&](int gi) { return limbs[gi].arm; })) continue;
      LoadFrameJoints(out.motion, f, &pose, tgt, joints_read(active));
      bool moved = false;
      for (int gi : active) {
        const Limb& l = limbs[gi];
        if (!l.arm) continue;
        const IkTarget t = make_target(gi, pose);
        const Vector3d wrist = t.position_ms - (t.has_orientation ? t.orientation_ms : pose.rotations_ms[l.end]) * t.offset_ls;
        const Vector3d shoulder = pose.positions_ms[l.upper];
        const double reach = reach_of(l);
        if ((wrist - shoulder).norm() <= 0.995 * reach) continue;
        // Bring the shoulder to where the arm, slightly bent, reaches the wrist target.
        IkTarget st;
        st.effector = l.upper;
        st.position_ms = wrist + (shoulder - wrist).normalized() * 0.97 * reach;
        const std::vector<DlsJoint>& dls = arm_dls[l.upper == tmap[Role::kLeftUpperArm] ? 0 : 1];
        if (dls.empty()) continue;
        IkReport rep;
        if (Status s = SolveDls(tgt, dls, st, DlsOptions(), &pose, &rep, &ctx.dls); !s.ok()) return s;
        moved = true;
        out.goals[gi].spine_used = true;
      }
      if (moved) AddKey(&keys, f, pose);
    }
    if (!keys.frames.empty()) {
      if (Status st = InterpolateChain(keys, src_motion, settings.mode, &out.motion, &ctx.interpolate); !st.ok()) return st;
      anchors[static_cast<int>(ChainKind::kSpine)] = keys.frames;
    }
  }

  // 3. Gaze.
  GazeRig gaze_rig;
  if (!request.gaze.empty()) {
    Result<GazeRig> gr = MakeGazeRig(tgt, tmap, request.line_of_sight);
    if (!gr.ok()) return gr.status;
    gaze_rig = gr.value;
    std::map<int, Vector3d> gaze_at;
    for (size_t i = 0; i < request.gaze.size(); ++i) {
      if (gaze_at.count(request.gaze[i].frame)) out.warnings.push_back("gaze " + std::to_string(i) + ": a second gaze point at the same frame wins");
      gaze_at[request.gaze[i].frame] = request.gaze[i].point_ms;
    }
    ChainKeys keys = chain_keys(ChainKind::kNeckHead);
    for (const auto& [f, point] : gaze_at) {
      LoadFrame(out.motion, f, &pose, tgt);
      SolveGaze(tgt, gaze_rig, point, settings.neck_share, &pose);
      AddKey(&keys, f, pose);
    }
    if (Status st = InterpolateChain(keys, src_motion, settings.mode, &out.motion, &ctx.interpolate); !st.ok()) return st;
    anchors[static_cast<int>(ChainKind::kNeckHead)] = keys.frames;
  }

  // 4. Limbs, in up to two passes, each solved and interpolated.
  // A relative goal waits for the second pass only when what it hangs on is moved by another
  // chain's goals here (a hand on the other, constrained, hand); otherwise it is solved with
  // the absolute goals, so its chain is warped once, not twice.
  std::vector<int> pass_of(ng, 0);
  {
    std::array<bool, kChainCount> driven{};
    for (size_t i = 0; i < ng; ++i) {
      if (solver[i] == Solver::kLimb || solver[i] == Solver::kChain) driven[static_cast<int>(limbs[i].chain)] = true;
    }
    for (size_t i = 0; i < ng; ++i) {
      const EffectorGoal& g = goals[i];
      if (g.kind != GoalLocationKind::kRelative) continue;
      for (int p = g.relative_joint; p >= 0; p = tgt.parents[p]) {
        const int c = out.chains.chain_of_joint[p];
        if (driven[c] && c != static_cast<int>(limbs[i].chain)) pass_of[i] = 1;
      }
    }
  }
  for (const int pass : {0, 1}) {
    std::array<ChainKeys, kChainCount> keys;
    for (int c = 0; c < kChainCount; ++c) {
      keys[c] = chain_keys(static_cast<ChainKind>(c));
      keys[c].frames.reserve(goals_at.size());  // untouched capacity costs no memory
      keys[c].rotations.reserve(goals_at.size() * keys[c].joints.size());
    }
    TwoBoneOptions tb;
    tb.tolerance_m = settings.reach_tolerance_m * 0.1;
    for (const auto& [f, all_active] : goals_at) {
      bool any = false;
      for (int gi : all_active) any |= pass_of[gi] == pass;
      if (!any) continue;
      LoadFrameJoints(out.motion, f, &pose, tgt, joints_read(all_active));
      std::array<bool, kChainCount> touched{};
      for (int gi : all_active) {
        if (pass_of[gi] != pass) continue;
        const Limb& l = limbs[gi];
        if (solver[gi] == Solver::kChain) {
          const EffectorGoal& g = goals[gi];
          IkTarget t;
          t.effector = g.effector;
          t.offset_ls = g.effector_offset_ls;
          t.position_ms = GoalLocation(g, pose.positions_ms.data(), pose.rotations_ms.data());
          IkReport rep;
          if (Status s = SolveDls(tgt, chain_dls[gi], t, DlsOptions(), &pose, &rep, &ctx.dls); !s.ok()) return s;
          touched[static_cast<int>(l.chain)] = true;
          out.goals[gi].remaining_m = std::max(out.goals[gi].remaining_m, rep.remaining_m);
          continue;
        }
        if (touched[static_cast<int>(l.chain)]) {
          out.warnings.push_back(GoalName(gi) + ": another goal drives the same limb at frame " + std::to_string(f) + "; the later one wins");
        }
        touched[static_cast<int>(l.chain)] = true;
        // Knees bend forward, elbows down and back, when the mapped limb is straight.
        tb.fallback_pole_ms = l.arm ? Vector3d(-Vector3d::UnitZ() - 0.5 * forward) : forward;
        IkTarget t = make_target(gi, pose);
        IkReport rep;
        if (Status s = SolveTwoBone(tgt, {l.upper, l.lower, l.end}, t, tb, &pose, &rep); !s.ok()) return s;
        if (!rep.reached && l.arm && l.clavicle >= 0) {
          // Out of reach: let the clavicle help (limited), then finish analytically.
          std::vector<DlsJoint> dls = {{l.clavicle, settings.clavicle_limit_rad, 2.0}, {l.upper, 3.2, 1.0}, {l.lower, 3.2, 1.0}};
          IkTarget wt = make_target(gi, pose);
          if (Status s = SolveDls(tgt, dls, wt, DlsOptions(), &pose, &rep, &ctx.dls); !s.ok()) return s;
          wt = make_target(gi, pose);
          if (Status s = SolveTwoBone(tgt, {l.upper, l.lower, l.end}, wt, tb, &pose, &rep); !s.ok()) return s;
        }
        out.goals[gi].remaining_m = std::max(out.goals[gi].remaining_m, rep.remaining_m);
      }
      for (int c = 0; c < kChainCount; ++c) {
        if (touched[c]) AddKey(&keys[c], f, pose);
      }
    }
    for (int c = 0; c < kChainCount; ++c) {
      if (keys[c].frames.empty()) continue;
      if (!anchors[c].empty()) {
        // Earlier keys of this chain (gaze, spine) stay as they are: merge them in as keys.
        ChainKeys merged = chain_keys(static_cast<ChainKind>(c));
        size_t a = 0, b = 0;
        while (a < anchors[c].size() || b < keys[c].frames.size()) {
          const bool take_key = a >= anchors[c].size() || (b < keys[c].frames.size() && keys[c].frames[b] <= anchors[c][a]);
          if (take_key) {
            if (a < anchors[c].size() && anchors[c][a] == keys[c].frames[b]) ++a;
            merged.frames.push_back(keys[c].frames[b]);
            const size_t row = b * keys[c].joints.size();
            merged.rotations.insert(merged.rotations.end(), keys[c].rotations.begin() + row,
                                    keys[c].rotations.begin() + row + keys[c].joints.size());
            ++b;
          } else {
            CopyFrame(out.motion, anchors[c][a], &pose);  // a key reads local values only
            AddKey(&merged, anchors[c][a], pose);
            ++a;
          }
        }
        keys[c] = std::move(merged);
      }
      if (Status st = InterpolateChain(keys[c], src_motion, settings.mode, &out.motion, &ctx.interpolate); !st.ok()) return st;
      anchors[c] = keys[c].frames;
    }
  }

  // 4b. Clearance: hands out of the obstacle boxes, by waypoints between the arm's keys.
  if (settings.clearance.enabled && !request.obstacles.empty()) {
    ClearanceReport& cr = out.clearance;
    cr.checked = true;
    struct Hand { int joint; Limb limb; };
    std::vector<Hand> hands;
    for (Role r : {Role::kLeftHand, Role::kRightHand}) {
      const int j = tmap[r];
      if (j < 0) continue;
      const Limb l = LimbOf(tgt, tmap, j);
      if (l.upper >= 0) hands.push_back({j, l});
    }
    PoseTrack track;
    // (hand, obstacle) frames that do not count: the goal touching that figure, during its hold.
    auto excused = [&](const Hand& h, int o, int f) {
      for (size_t i = 0; i < nu; ++i) {
        if (goals[i].obstacle == o && limbs[i].chain == h.limb.chain && f >= goals[i].first() && f <= goals[i].last()) return true;
      }
      return false;
    };
    struct Run { int hand, obstacle, deepest; double depth; Vector3d normal, point; };
    std::vector<int> hand_joints;
    for (const Hand& h : hands) hand_joints.push_back(h.joint);
    auto scan = [&](std::vector<Run>* runs, int* frames_inside, double* deepest) -> Status {
      // Only the hands are read: FK of their chains, a subset track.
      if (Status st = ForwardKinematicsSubsetUnchecked(tgt, out.motion, hand_joints, &track); !st.ok()) return st;
      *frames_inside = 0;
      *deepest = 0.0;
      runs->clear();
      for (size_t h = 0; h < hands.size(); ++h) {
        for (size_t o = 0; o < request.obstacles.size(); ++o) {
          const Obstacle& ob = request.obstacles[o];
          const int last = ob.last_frame < 0 ? nf - 1 : std::min(ob.last_frame, nf - 1);
          const double outside2 = ob.half_extents_m.squaredNorm();  // beyond the corners: outside
          bool open = false;
          for (int f = ob.first_frame; f <= last + 1; ++f) {
            Vector3d n;
            const Vector3d p = f <= last ? track.position(f, hands[h].joint) : Vector3d::Zero();
            double d = -1.0;
            if (f <= last && (p - ob.center_ms).squaredNorm() < outside2) {
              d = BoxDepth(ob, p, &n);
              if (d > 0.0 && excused(hands[h], static_cast<int>(o), f)) d = -1.0;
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
      return Status::Ok();
    };
    std::vector<Run> runs;
    if (Status st = scan(&runs, &cr.frames_inside_before, &cr.depth_before_m); !st.ok()) return st;
    cr.frames_inside_after = cr.frames_inside_before;
    cr.depth_after_m = cr.depth_before_m;
    TwoBoneOptions tb;
    tb.tolerance_m = settings.reach_tolerance_m * 0.1;
    for (int it = 0; it < settings.clearance.max_iterations && !runs.empty(); ++it) {
      cr.iterations = it + 1;
      for (size_t h = 0; h < hands.size(); ++h) {
        const int c = static_cast<int>(hands[h].limb.chain);
        const std::vector<int>& old = anchors[c];
        ChainKeys keys = chain_keys(hands[h].limb.chain);
        std::vector<std::pair<int, Vector3d>> points;
        for (const Run& r : runs) {
          if (r.hand == static_cast<int>(h) && !std::binary_search(old.begin(), old.end(), r.deepest)) {
            points.emplace_back(r.deepest, r.point + r.normal * (r.depth + settings.clearance.margin_m));
          }
        }
        if (points.empty()) continue;
        std::sort(points.begin(), points.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
        size_t a = 0, b = 0;
        std::vector<int> frames;
        while (a < old.size() || b < points.size()) {
          if (b >= points.size() || (a < old.size() && old[a] < points[b].first)) {
            CopyFrame(out.motion, old[a], &pose);
            AddKey(&keys, old[a], pose);
            frames.push_back(old[a++]);
            continue;
          }
          if (!frames.empty() && frames.back() == points[b].first) { ++b; continue; }
          LoadFrame(out.motion, points[b].first, &pose, tgt);
          const Limb& l = hands[h].limb;
          IkTarget t;
          t.effector = l.end;
          t.offset_ls = pose.rotations_ms[l.end].conjugate() * (pose.positions_ms[hands[h].joint] - pose.positions_ms[l.end]);
          t.position_ms = points[b].second;
          tb.fallback_pole_ms = Vector3d(-Vector3d::UnitZ() - 0.5 * forward);
          IkReport rep;
          if (Status st = SolveTwoBone(tgt, {l.upper, l.lower, l.end}, t, tb, &pose, &rep); !st.ok()) return st;
          AddKey(&keys, points[b].first, pose);
          frames.push_back(points[b].first);
          ++cr.waypoints;
          ++b;
        }
        // The current motion is the base: existing keys carry no new correction, so the
        // constraint frames stay exactly where they were.
        if (Status st = InterpolateChain(keys, src_motion, settings.mode, &out.motion, &ctx.interpolate); !st.ok()) return st;
        anchors[c] = keys.frames;
      }
      if (Status st = scan(&runs, &cr.frames_inside_after, &cr.depth_after_m); !st.ok()) return st;
    }
    if (cr.frames_inside_after > 0) {
      out.warnings.push_back("clearance: a hand is still inside a tagged figure on " + std::to_string(cr.frames_inside_after) +
                             " frames (deepest " + std::to_string(cr.depth_after_m) + " m)");
    }
  }

  // 5. Report, through forward kinematics of the result and of the naive copy.
  FramePose naive;
  naive.Resize(nt);
  auto naive_frame = [&](int f) {
    NaiveCopyFrame(ctx.setup, src_motion, tgt, &ctx.transfer, f, naive.rotations.data(), naive.translations.data());
    naive.Update(tgt);
  };
  std::vector<int> goal_reads;
  for (size_t i = 0; i < ng; ++i) {
    const EffectorGoal& g = goals[i];
    GoalReport& rep = out.goals[i];
    if (i == 0 || g.effector != goals[i - 1].effector || g.kind != goals[i - 1].kind ||
        g.relative_joint != goals[i - 1].relative_joint) {
      goal_reads = joints_read({static_cast<int>(i)});  // planted goals come in runs of one foot
    }
    for (int f = g.first(); f <= g.last(); ++f) {
      LoadFrameJoints(out.motion, f, &pose, tgt, goal_reads);
      const Vector3d p = pose.positions_ms[g.effector] + pose.rotations_ms[g.effector] * g.effector_offset_ls;
      rep.error_after_m = std::max(rep.error_after_m, (p - GoalLocation(g, pose.positions_ms.data(), pose.rotations_ms.data())).norm());
      if (i >= nu) continue;  // a planted-foot goal: only its error after is reported (plant_error)
      naive_frame(f);
      const Vector3d q = naive.positions_ms[g.effector] + naive.rotations_ms[g.effector] * g.effector_offset_ls;
      rep.error_before_m = std::max(rep.error_before_m, (q - GoalLocation(g, naive.positions_ms.data(), naive.rotations_ms.data())).norm());
    }
    rep.reached = rep.error_after_m <= settings.reach_tolerance_m;
    if (i >= nu) {
      out.feet.plant_error_m = std::max(out.feet.plant_error_m, rep.error_after_m);
      continue;
    }
    if (!rep.reached && solver[i] != Solver::kNone) {
      out.warnings.push_back(GoalName(static_cast<int>(i)) + " ('" + tgt.names[g.effector] + "' at frame " + std::to_string(g.frame) +
                             "): out of reach, " + std::to_string(rep.error_after_m) + " m short");
    }
  }
  out.goals.resize(nu);
  if (out.feet.measured) {
    FootReport& fr = out.feet;
    SoleTracks result_soles;
    KneeAngles result_knees;
    bool have_result_soles = false, have_result_knees = false;
    leg_tracks(tgt, tmap, out.motion, plant.feet, &result_soles, &result_knees, &have_result_soles, &have_result_knees);
    if (!have_result_soles) return Status::Invalid("feet: the result's sole points could not be computed");
    FootSkateOptions at_clip = settings.feet.skate;
    at_clip.eval_fps = 0.0;
    fr.skate_source = FootSkateRatio(source_soles, nf, src_motion.fps, fr.source_floor_m, settings.feet.skate);
    fr.skate_naive = FootSkateRatio(naive_soles, nf, src_motion.fps, fr.target_floor_m, settings.feet.skate);
    fr.skate_result = FootSkateRatio(result_soles, nf, src_motion.fps, fr.target_floor_m, settings.feet.skate);
    fr.skate_source_clip = FootSkateRatio(source_soles, nf, src_motion.fps, fr.source_floor_m, at_clip);
    fr.skate_naive_clip = FootSkateRatio(naive_soles, nf, src_motion.fps, fr.target_floor_m, at_clip);
    fr.skate_result_clip = FootSkateRatio(result_soles, nf, src_motion.fps, fr.target_floor_m, at_clip);
    if (have_source_knees) fr.knee_jump_source_rad = source_knees.max_jump_rad;
    if (have_naive_knees) fr.knee_jump_naive_rad = naive_knees.max_jump_rad;
    if (have_result_knees) fr.knee_jump_result_rad = result_knees.max_jump_rad;
  }
  out.gaze.assign(request.gaze.size(), GazeReport());
  for (size_t i = 0; i < request.gaze.size(); ++i) {
    LoadFrame(out.motion, request.gaze[i].frame, &pose, tgt);
    out.gaze[i].error_after_deg = GazeErrorDeg(gaze_rig, pose, request.gaze[i].point_ms);
    naive_frame(request.gaze[i].frame);
    out.gaze[i].error_before_deg = GazeErrorDeg(gaze_rig, naive, request.gaze[i].point_ms);
  }
  out.carried.assign(request.carried.size(), CarriedTrack());
  if (!request.carried.empty()) {
    for (CarriedTrack& c : out.carried) {
      c.positions_ms.resize(nf);
      c.rotations_ms.resize(nf);
    }
    // Only the carrying hands are read: FK of their chains, a subset track.
    std::vector<int> effectors;
    for (const CarriedObject& o : request.carried) effectors.push_back(o.effector);
    PoseTrack track;
    if (Status st = ForwardKinematicsSubsetUnchecked(tgt, out.motion, effectors, &track); !st.ok()) return st;
    for (int f = 0; f < nf; ++f) {
      for (size_t i = 0; i < request.carried.size(); ++i) {
        const CarriedObject& o = request.carried[i];
        const Vector3d p = track.position(f, o.effector);
        const Quaterniond r = track.rotation(f, o.effector);
        out.carried[i].positions_ms[f] = p + r * o.offset_position_ls;
        out.carried[i].rotations_ms[f] = (r * o.offset_rotation_ls.normalized()).normalized();
      }
    }
    for (size_t i = 0; i < request.carried.size(); ++i) {
      const CarriedObject& o = request.carried[i];
      CarriedTrack& c = out.carried[i];
      // Waits where it will be grasped; stays where it was put down.
      for (int f = 0; f < o.grasp_frame; ++f) {
        c.positions_ms[f] = c.positions_ms[o.grasp_frame];
        c.rotations_ms[f] = c.rotations_ms[o.grasp_frame];
      }
      if (o.release_frame >= 0) {
        for (int f = o.release_frame + 1; f < nf; ++f) {
          c.positions_ms[f] = c.positions_ms[o.release_frame];
          c.rotations_ms[f] = c.rotations_ms[o.release_frame];
        }
      }
    }
  }
  return Status::Ok();
}

}  // namespace mimic
