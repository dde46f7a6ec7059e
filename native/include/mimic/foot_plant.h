// Planted feet (retarget stage 3, after the root goals: they move the hips; beyond the paper,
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
//
// Spaces: "ms" = the target's model space (Z up, metres). Frames are 0-based clip indices.
#pragma once

#include <Eigen/Geometry>
#include <limits>
#include <string>
#include <vector>

#include "mimic/bone_map.h"
#include "mimic/foot_contacts.h"
#include "mimic/goal_plan.h"
#include "mimic/ik.h"
#include "mimic/motion.h"
#include "mimic/skeleton.h"
#include "mimic/status.h"

namespace mimic {

struct FootPlantSettings {
  bool enabled = false;  // the add-on's default is on (pipeline.Settings.plant_feet)
  // Source floor height (model space z, metres); NaN = the source's lowest sole point over the
  // clip. The target's floor is this same plane when given, else the naive copy's lowest sole
  // point (the same definition on the target).
  double floor_height_m = std::numeric_limits<double>::quiet_NaN();
  FloorContactOptions contact;
  // A planted leg uses at most this fraction of its straight length; beyond, the root is
  // lowered by a smooth offset rather than snapping the knee straight. In (0.5, 1].
  double max_extension = 0.97;
  double root_ease_s = 0.2;      // the lowering is spread over about this much either side, seconds, >= 0
  double max_root_drop_m = 0.1;  // >= 0
  double min_segment_s = 0.05;   // heel / both / toe states shorter than this keep the state before
  double release_s = 0.1;  // after a two-point hold the foot's turn eases onto the mapped foot's over this, seconds
  // Touchdown and lift-off: over a swing's first and last touch_window_s (at most half the
  // swing each) the foot's way over the floor is retimed to leave and land at 0.3 of the
  // mapped foot's speed (the same path, the same frames). 0 = off.
  double touch_window_s = 0.3;  // in [0, 1]; a walking swing lasts 0.3-0.5 s: its halves are retimed whole
  // A swing's correction (where the foot left its last stance, where it lands on the next)
  // blends over the whole swing, but over at most this long from either end (seconds, > 0).
  double swing_blend_s = 0.5;
  FootSkateOptions skate;  // the measure reported (at skate.eval_fps and at the clip's rate)
};

// Checked when planting is enabled; the message names the ranges.
Status ValidateFootPlantSettings(const FootPlantSettings& settings);

// Feet, measured on the source (its own scale and floor), the naive copy and the result (the
// target's floor). Filled whenever both rigs map feet, planting on or off.
struct FootReport {
  bool measured = false;
  bool planted = false;
  double source_floor_m = 0.0, target_floor_m = 0.0;
  std::vector<ContactInterval> contacts[4];  // source contacts: [2 * side + (0 heel | 1 toe)], side 0 left
  int plant_goals = 0;
  double plant_error_m = 0.0;                         // largest miss of a planted sole point over its hold, result FK
  FootSkate skate_source, skate_naive, skate_result;  // at skate.eval_fps
  FootSkate skate_source_clip, skate_naive_clip, skate_result_clip;  // at the clip's rate
  double knee_jump_source_rad = 0.0, knee_jump_naive_rad = 0.0, knee_jump_result_rad = 0.0;
  double root_drop_m = 0.0;  // largest root lowering applied
};

// Sole points and knee angles of a motion, from one FK pass where the rig has both (else what
// it has). feet == nullptr: knees only. Inputs are valid (checked by the caller).
struct LegTracks {
  SoleTracks soles;
  KneeAngles knees;
  bool have_soles = false, have_knees = false;
};
void ComputeLegs(const Skeleton& skeleton, const BoneMap& map, const Motion& motion, const FootPoints* feet,
                 LegTracks* out);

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
// source's floor contacts into `report` (report->measured). `root_scale`: TransferSetup's.
// Without legs on both rigs nothing is measured (a warning when planting is enabled).
Status PrepareFootPlant(const Skeleton& target, const BoneMap& target_map, const Motion& source_motion,
                        const LegTracks& source_legs, const LegTracks& naive_legs, double root_scale,
                        double source_floor_m, const FootPlantSettings& settings, PlantInput* in, FootReport* report,
                        std::vector<std::string>* warnings);

// Contacts of each foot -> planted goals on `motion` (in frame order per foot), appended to
// `goals` as planted PlannedGoals with their side (stances and swings). `pole_ms`: the knees'
// fallback pole (LimbPole). `pose` is scratch.
// `lowered`: the root lowering `motion` already carries per frame (empty: none), so nearness to
// the floor is judged on the motion as mapped.
Status MakePlantGoals(const PlantInput& in, const FootReport& report, const Motion& motion,
                      const std::vector<double>& lowered, const Eigen::Vector3d& pole_ms, FramePose* pose,
                      std::vector<PlannedGoal>* goals);

// Root lowering (metres per frame) so no planted leg of `goals` needs more than max_extension
// of its reach on `motion`: per frame the drop each planted leg needs, spread by a max filter
// and a normalised Gaussian window of half-width root_ease_s (at or above the need everywhere).
void PlantRootDrop(const PlantInput& in, const std::vector<PlannedGoal>& goals, const Motion& motion,
                   const FootPlantSettings& settings, FramePose* pose, std::vector<double>* drop);

// The stage: planted goals (two rounds: goals, the lowering they need, then again on the
// lowered motion), minus those that overlap a caller's limb goal on the same leg; lowers the
// root of `motion`; appends the goals to `plan` (after the caller's, which it reads) and fills
// report->planted, plant_goals and root_drop_m. Needs report->measured.
Status PlantFeet(const PlantInput& in, const FootPlantSettings& settings, const Eigen::Vector3d& forward_ms,
                 Motion* motion, FramePose* pose, std::vector<PlannedGoal>* plan, FootReport* report);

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
Status MeasureFeet(const Skeleton& target, const BoneMap& target_map, const PlantInput& in, const Motion& result,
                   const Motion& source_motion, const LegTracks& source_legs, const LegTracks& naive_legs,
                   const FootPlantSettings& settings, FootReport* report);

}  // namespace mimic
