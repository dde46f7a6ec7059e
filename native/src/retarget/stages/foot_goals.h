// The parts of the feet stage (foot_plant.h), shared by its files: foot_plant.cc (the
// stage: settings, legs, PlantFeet, MeasureFeet), foot_stance.cc (the planted goals of each
// contact, the toes), foot_swing.cc (the swings between contacts and their lift) and
// foot_root_drop.cc (the root lowering planted legs need). Private to the stage.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "mimic/base/math.h"
#include "mimic/rig/kinematics.h"
#include "stages/foot_plant.h"

namespace mimic::foot_plant_detail {

using Eigen::Quaterniond;
using Eigen::Vector3d;

// Heel above toe by this much (metres), the foot pivots on the toe alone; the toe above by as
// much, on the heel; in between the two share.
constexpr double kPivotBand = 0.04;

// Per-frame contact state of one foot: bit 0 heel down, bit 1 toe down (foot_stance.cc).
std::vector<int> ContactStates(const PlantInput& in, const FootReport& report, int side, int nf);

// Two-bone solve of one planted-foot goal on `pose` (already loaded).
Status SolvePlant(const PlantInput& in, const PlannedGoal& pg, const Vector3d& pole, FramePose* pose);

// How much a swinging foot is lifted per frame (metres; `lift` sized like the tracks) so that it
// does not skate by the measure reported: where its heel or toe moves horizontally more than
// 0.8 of skate.displacement_m over a skate step (centred), it is kept kLiftMargin above
// skate.height_m; the need is widened by a max filter of kLiftSpreadS either way. The lift
// is zero at the swing's ends (`from`, `to`: the stance frames, indices into the tracks,
// possibly outside them at the clip's ends), where the foot is on the floor, and its step
// into frame i stays within [lo[i], hi[i]] (metres; FootGoals::LiftRates): the lowest such
// curve at or above the need where it may be; where it could not leave or reach the floor in
// time the foot passes lower (it skates rather than pops). A step the bounds force (lo > 0,
// hi < 0: the swing's own goals would pop the knee) lifts the foot even where it would not
// skate; forced steps are dropped when they cannot all be met.
constexpr double kLiftMargin = 0.005;   // metres
constexpr double kLiftSpreadS = 0.025;  // seconds either way: half a skate step at 20 fps, whatever the clip's rate
constexpr double kLiftSpeed = 0.5;      // metres per second: a brisk toe-off
constexpr double kEaseShare = 0.7;      // a swing's horizontal slowing at lift-off and touchdown (FootGoals::Swing)
void FootClearance(const PlantInput& in, const std::vector<Vector3d>& heel, const std::vector<Vector3d>& toe,
                   std::vector<double> lo, std::vector<double> hi, int from, int to, std::vector<double>* lift);

// Frame f of `track` (LegTrack) into the model-space values of its joints in `pose`; the
// pose's other values are left as they were (what LoadFrameJoints leaves readable).
inline void LoadTrackFrame(const PoseTrack& track, int f, FramePose* pose) {
  for (int c = 0; c < track.columns(); ++c) {
    const int j = track.joint_of_column(c);
    pose->positions_ms[j] = track.position(f, j);
    pose->rotations_ms[j] = track.rotation(f, j);
  }
}

// Root lowering (metres per frame) so no planted leg of `goals` needs more than max_extension
// of its reach on `motion` (`legs`: its LegTrack): per frame the drop each planted leg needs,
// spread by a max filter and a normalised Gaussian window of half-width root_ease_s (at or
// above the need everywhere).
void PlantRootDrop(const PlantInput& in, const std::vector<PlannedGoal>& goals, const Motion& motion,
                   const PoseTrack& legs, const FootPlantSettings& settings, FramePose* pose,
                   std::vector<double>* drop);

// One foot's goal making, carried from segment to segment of its contact states.
//
// While the source foot is in contact, the planted points do not move on the floor: the heel
// holds where it touched while the heel is down, the toe where it touched while the toe is
// down, and while both are down the foot turns (a minimal rotation from the mapped foot's) so
// that both hold. Only the source's own height change of a point is followed. Every
// correction is left to the swing (Swing): the foot's correction where it left the floor is
// blended into the one where it lands, lift-off and touchdown are slowed over the floor and a
// foot that would skate is lifted clear, as footskate cleanup does it (Kovar, Schreiner and
// Gleicher 2002). After a two-point hold the foot's turn eases back onto the mapped foot's
// over `release_frames`, pivoting on the point still down.
struct FootGoals {
  FootGoals(const PlantInput& plant, const Motion& m, const PoseTrack& legs, const std::vector<double>& lowering,
            const std::vector<int>& states, int foot, const Vector3d& knee_pole, FramePose* scratch,
            std::vector<PlannedGoal>* out)
      : in(plant), motion(m), lowered(lowering), state(states), side(foot), pole(knee_pole), pose(scratch), goals(out) {
    // The mapped foot, read once per frame (`legs`: one FK pass over the legs): its sole points
    // and the model-space frames of the foot and toe joints.
    const int n = m.num_frames;
    for (int k = 0; k < 2; ++k) {
      mapped_points[k].resize(n);
      mapped_frames[k].resize(n);
    }
    hips.resize(n);
    for (int f = 0; f < n; ++f) {
      LoadTrackFrame(legs, f, pose);
      for (int k = 0; k < 2; ++k) {
        const int j = Joint(k) >= 0 ? Joint(k) : Joint(0);
        mapped_points[k][f] =
            PointOnJoint(*pose, j, Joint(k) >= 0 ? Offset(k) : Offset(0)) + Vector3d(0.0, 0.0, Lowered(f));
        mapped_frames[k][f] = pose->rotations_ms[j];
      }
      FloorTrue(f);
      const Limb& l = in.legs[side];
      hips[f] = pose->positions_ms[l.upper];
      if (f == 0) {
        thigh_m = (pose->positions_ms[l.lower] - hips[f]).norm();
        shin_m = (pose->positions_ms[l.end] - pose->positions_ms[l.lower]).norm();
      }
    }
  }
  const PlantInput& in;
  const Motion& motion;
  const std::vector<double>& lowered;  // the root lowering `motion` carries, per frame (empty: none)
  const std::vector<int>& state;
  int side;
  Vector3d pole;
  FramePose* pose;
  std::vector<PlannedGoal>* goals;
  std::vector<Vector3d>
      mapped_points[2];  // [heel | toe][frame], heights as mapped (MappedPoint); no toe bone: the heel's
  std::vector<Quaterniond> mapped_frames[2];  // [foot | toe joint][frame], model space
  std::vector<Vector3d> hips;                 // the mapped thigh joint per frame (model space)
  double thigh_m = 0.0, shin_m = 0.0;
  bool heel_set = false, toe_set = false;
  Vector3d heel_anchor = Vector3d::Zero(), toe_anchor = Vector3d::Zero();
  int heel_since = 0, toe_since = 0;  // the frames the anchors were set: their heights follow the source's since
  std::optional<PlannedGoal> prev;    // the last goal of the previous segment of this stance
  Quaterniond turn_exit = Quaterniond::Identity();  // the foot's turn when its two-point hold ended
  int turn_frames_left = 0;                         // frames of that turn's easing still to come

  // The mapped foot's lean on the floor made the source's (FootTilt, relative to each rig's
  // flat-footed rest): the foot and toe turn (minimally, about the heel point) from where the
  // mapping put them to where their "up" leans as the source's does in the foot's own heading.
  // A mapping that aligns bone directions pitches a foot of another shape (a higher ankle, a
  // longer toe) by the difference of their rest slopes: its ball or tip would stand up or dig
  // in while the source's is flat on the floor.
  void FloorTrue(int f) {
    const std::vector<Vector3d>& tilts = in.source->tilts[side];
    if (static_cast<int>(tilts.size()) != motion.num_frames) return;
    const FootPoints& fp = in.feet[side];
    const Quaterniond delta = mapped_frames[0][f] * fp.foot_rest_ms.conjugate();
    Vector3d ahead = delta * fp.forward_rest_ms;
    ahead.z() = 0.0;
    if (ahead.norm() < 1e-9) return;
    ahead.normalize();
    const Vector3d& s = tilts[f];
    const Vector3d want = s.x() * ahead + s.y() * Vector3d::UnitZ().cross(ahead) + s.z() * Vector3d::UnitZ();
    const Quaterniond c = Quaterniond::FromTwoVectors(delta * Vector3d::UnitZ(), want);
    for (int k = 0; k < 2; ++k) mapped_frames[k][f] = (c * mapped_frames[k][f]).normalized();
    mapped_points[1][f] = mapped_points[0][f] + c * (mapped_points[1][f] - mapped_points[0][f]);
  }
  int nf() const { return motion.num_frames; }
  int Joint(int k) const { return k == 1 ? in.feet[side].toe : in.feet[side].foot; }
  const Vector3d& Offset(int k) const { return k == 1 ? in.feet[side].toe_offset_ls : in.feet[side].heel_offset_ls; }
  void Load(int f) { LoadFrameJoints(motion, f, pose, *in.target, in.leg_joints[side]); }
  // The root lowering carried at frame f: whether a foot is near the floor is the mapped
  // motion's, not a consequence of planting.
  double Lowered(int f) const { return lowered.empty() ? 0.0 : lowered[f]; }
  // Mapped sole point k (0 heel, 1 toe) at frame f, at its height as mapped (before any root
  // lowering): goal heights are absolute, so lowering the root gives planted legs reach.
  const Vector3d& MappedPoint(int f, int k) const { return mapped_points[k][f]; }
  // A goal on sole point k at frame f.
  PlannedGoal Goal(int f, int k, const Vector3d& location) const {
    PlannedGoal pg;
    EffectorGoal& g = pg.goal;
    g.effector = Joint(k);
    g.effector_offset_ls = Offset(k);
    g.frame = g.hold_start = g.hold_end = f;
    g.kind = GoalLocationKind::kAbsolute;
    g.location_ms = location;
    pg.limb = in.legs[side];
    pg.solver = GoalSolver::kLimb;
    pg.planted = true;
    pg.side = side;
    return pg;
  }
  // Sets the goal's orientation: `turn` times the mapped foot's (model space). A planted foot
  // keeps the mapped foot's turn on the floor; a foot that turned with the shin instead (its
  // local rotation kept) would dig its toe in wherever the knee bends more than mapped.
  void Orient(const Quaterniond& turn, PlannedGoal* pg) {
    pg->goal.keep_orientation = true;
    pg->goal.orientation_ms =
        (turn * mapped_frames[pg->goal.effector == Joint(0) ? 0 : 1][pg->goal.frame]).normalized();
  }
  // Pushes a goal outside a two-point hold, with the mapped foot's turn; what is left of a
  // two-point hold's turn eases out.
  void Push(PlannedGoal pg) {
    Quaterniond turn = Quaterniond::Identity();
    if (turn_frames_left > 0) {
      const double w = Smoothstep(1.0 - static_cast<double>(turn_frames_left) / (in.release_frames + 1));
      --turn_frames_left;
      turn = turn_exit.slerp(w, Quaterniond::Identity());
    }
    Orient(turn, &pg);
    goals->push_back(std::move(pg));
  }
  // A goal's correction of the mapped foot: the heel point's offset (model space, metres) and
  // the foot's turn.
  struct Correction {
    Vector3d offset = Vector3d::Zero();
    Quaterniond turn = Quaterniond::Identity();
  };
  Status CorrectionAt(const PlannedGoal& pg, Correction* out);
  void Swing(int from, const Correction& at_from, int to, const Correction& at_to);
  void LiftRates(int first, const std::vector<Vector3d>& heel, const std::vector<Quaterniond>& turned,
                 std::vector<double>* lo, std::vector<double>* hi) const;
  Vector3d Centring(int s, int stance_end);
  Status Stance(int s, int e, const Vector3d& centring);
  void ClearFreePoint(int s, int e, size_t first_goal);
};

}  // namespace mimic::foot_plant_detail
