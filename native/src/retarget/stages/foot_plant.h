// Planted feet (the retarget stage after the root goals: they move the hips; beyond the paper,
// §1 leaves it open). Steps, in the order Retarget runs them:
//  1. ComputeLegs: the sole points and knee angles of a motion (the source's, the naive
//     copy's, later the result's), one FK pass over the legs;
//  2. PrepareFootPlant: the target's sole points and legs, the floors, and the source's floor
//     contacts (foot_contacts.h) into FootReport; nothing planted when the rigs lack legs;
//  3. PlantFeet: each contact becomes planted-foot goals on the target, one per frame: the
//     heel holds while the heel is down, the toe while the toe is down (both down: the foot
//     turns so both hold), each where the mapped point first touches, at the height above
//     the target's floor the source's point has above its own (scaled; never below the floor;
//     then only the source's own height change since it came down is followed; the foot leans
//     on the floor as the source's does, relative to each rig's flat rest; a foot held by one
//     point pitches about it to lift the other clear where that one would skate; the toes
//     bend so their tips stand where the source's do: BendToes). Nothing
//     planted moves on the floor during a contact: every correction happens in the swing
//     (swing goals blend the correction at lift-off into the one at touchdown, lift-off and
//     touchdown are slowed over the floor, a foot that would skate is lifted clear, never
//     faster than keeps the knee within the source's largest change per frame; as footskate
//     cleanup does it: Kovar, Schreiner and Gleicher 2002). Where a planted leg would need
//     more than `max_extension` of its reach (and more than the mapped pose uses), the root
//     is lowered by a smooth offset. The goals are solved with the limbs (limb_solve.h);
//  4. MeasureFeet: skate ratios and knee jumps of source, naive copy and result.
// Files: foot_plant.cc (settings, legs, PrepareFootPlant, PlantFeet, MeasureFeet),
// foot_stance.cc (each contact's planted goals, MakePlantGoals, BendToes), foot_swing.cc (the
// swings between contacts and their lift), foot_root_drop.cc (the root lowering); foot_goals.h
// is what they share.
//
// Spaces: "ms" = the target's model space (Z up, metres). Frames are 0-based clip indices.
#pragma once

#include <Eigen/Geometry>
#include <limits>
#include <string>
#include <vector>

#include "mimic/abstraction/foot_contacts.h"
#include "mimic/base/status.h"
#include "mimic/retarget/retarget.h"
#include "mimic/rig/bone_map.h"
#include "mimic/rig/ik.h"
#include "mimic/rig/kinematics.h"
#include "mimic/rig/motion.h"
#include "mimic/rig/skeleton.h"
#include "stages/goal_plan.h"

namespace mimic {

// Checked when planting is enabled; the message names the ranges.
Status ValidateFootPlantSettings(const FootPlantSettings& settings);

// Sole points and knee angles of a motion, from one FK pass where the rig has both (else what
// it has). feet == nullptr: knees only. Inputs are valid (checked by the caller).
struct LegTracks {
  SoleTracks soles;
  KneeAngles knees;
  bool have_soles = false, have_knees = false;
};
LegTracks ComputeLegs(const Skeleton& skeleton, const BoneMap& map, const Motion& motion, const FootPoints* feet);

// What the feet stage reads: the target, the source and both rigs' legs, constant over the stage.
struct FootPlantModel {
  const Skeleton& target;
  const BoneMap& target_map;
  const Motion& source_motion;
  const LegTracks& source_legs;  // ComputeLegs of the source
  const LegTracks& naive_legs;   // ... and of the naive copy
  double root_scale;             // TransferSetup's
  double source_floor_m;         // the transfer's
  const FootPlantSettings& settings;
};

// Where a planted sole point goes and how (PrepareFootPlant fills it).
struct PlantInput {
  const Skeleton* target = nullptr;
  FootPoints feet[2];  // the target's sole points, side 0 left
  Limb legs[2];
  std::vector<int> leg_joints[2];      // what reading a leg's points needs in FK (LoadFrameJoints)
  double floor_m = 0.0;                // the target's floor
  double source_floor_m = 0.0;         // the source's floor (FootReport::source_floor_m)
  const SoleTracks* source = nullptr;  // the source's sole points, model space
  double scale = 1.0;      // the transfer's root scale (target / source leg length unless the caller set one)
  int min_segment = 1;     // frames
  int release_frames = 0;  // the turn's easing after a two-point hold
  int swing_frames = 1;    // a swing's correction blends over at most this many frames from either end
  int skate_step = 1;      // frames of a step of the skate measure
  double skate_displacement_m = 0.025;  // ... and its skating displacement
  double fps = 0.0;
  double touch_height_m = 0.05;    // the skate measure's height: swinging feet pass above it
  int touch_frames = 0;            // the lift-off and touchdown retiming (FootPlantSettings::touch_window_s)
  double knee_jump_max_rad = 0.0;  // the source's largest knee change per frame (0: unknown)
};

// The target's feet and legs, the floors (source: `source_floor_m`, the transfer's; target:
// settings.floor_height_m when given, else the naive copy's lowest sole point) and the
// source's floor contacts into `report` (report->measured). Without legs on both rigs nothing
// is measured (a warning when planting is enabled).
struct FootPlantPrepared {
  PlantInput* in;
  FootReport* report;
  std::vector<std::string>* warnings;
};
Status PrepareFootPlant(const FootPlantModel& model, FootPlantPrepared out);

// Contacts of each foot -> planted goals on `motion` (in frame order per foot), appended to
// `goals` as planted PlannedGoals with their side (stances and swings). `pole_ms`: the knees'
// fallback pole (LimbPole). `lowered`: the root lowering `motion` already carries per frame
// (empty: none), so nearness to the floor is judged on the motion as mapped. `legs`: LegTrack
// of `motion` when the caller has it (null: made here).
struct PlantRound {
  const FootReport& report;
  const Motion& motion;
  const std::vector<double>& lowered;
  const Eigen::Vector3d& pole_ms;
  const PoseTrack* legs = nullptr;
};
Status MakePlantGoals(const PlantInput& in, const PlantRound& round, FramePose* pose, std::vector<PlannedGoal>* goals);

// Both legs' joints (in.leg_joints) over `motion`: one FK pass, split between the cores, that
// every read of the mapped legs on that motion shares (each frame's values are LoadFrameJoints').
Status LegTrack(const PlantInput& in, const Motion& motion, PoseTrack* track);

// The stage: planted goals (two rounds: goals, the lowering they need, then again on the
// lowered motion), minus those that overlap a caller's limb goal on the same leg; lowers the
// root of `motion`; appends the goals to `plan` (after the caller's, which it reads) and fills
// report->planted, plant_goals and root_drop_m. Needs report->measured. `forward_ms`: the
// character's forward (GazeRig::forward_ms).
struct PlantData {
  Motion* motion;
  FramePose* pose;
  std::vector<PlannedGoal>* plan;
  FootReport* report;
};
Status PlantFeet(const PlantInput& in, const FootPlantSettings& settings, const Eigen::Vector3d& forward_ms,
                 PlantData data);

// The toes bend rather than dig in: on every frame of `goals` (planted goals, as PlantFeet
// makes them) where the foot's toe tip is known, the toe joint turns about the foot's
// crosswise axis (through the ball point where the toe's own point is held, else through the
// toe joint) so that its tip stands at the source's tip height above the floor (relative to
// each rig's rest height of the tip, scaled like every planted height) while the source's
// tip is on the floor, blending back to the mapped toe as the source's tip rises to the skate
// height, and never below the target's floor. The toe's local rotation in `motion` and a
// toe-point goal's orientation change together, so the foot's frame and every held point
// stay as the goals have them.
void BendToes(const PlantInput& in, Motion* motion, FramePose* pose, std::vector<PlannedGoal>* goals);

// Skate ratios (at the skate rate and at the clip's) and knee jumps of source, naive copy and
// `result` into `report` (report->measured). Refuses a result whose sole points cannot be
// computed.
Status MeasureFeet(const FootPlantModel& model, const PlantInput& in, const Motion& result, FootReport* report);

}  // namespace mimic
