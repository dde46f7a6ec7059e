// Floor contacts of the feet, and the measures that say whether feet stay planted.
//
// Beyond the paper: Bindiganavale & Badler leave foot sliding open (§1). Mimic treats each
// foot's heel and toe as tracking sensors against a FIXED floor (a horizontal plane at
// `floor_height_m`, model space Z up): a contact is a run of frames where the point is near
// the floor (or on a raised support: still in height too) AND nearly still, trimmed to the
// frames at its support's level, on the Gaussian-smoothed trajectory (signal.h, the same filters
// as the paper's zero-crossings). Each contact is a hold interval; retarget.h turns them into
// planted-foot goals.
//
// Sole points: the heel point is the foot joint's head (the ankle) dropped, in the rest pose,
// to the sole height; the toe point is the toe joint's head (the ball of the foot) dropped the
// same way. The sole height is the lowest rest height of the toe joint's head and its end site
// (the toe tip); a foot without a toe bone uses its own end site. Both offsets are fixed in
// their joint's frame, so they move rigidly with the foot and toe bones on any rig convention.
//
// Foot-skate ratio (the measure of motion-generation research, e.g. GMD, Karunratanakul et
// al. 2023, there at 20 fps): over the clip resampled to `eval_fps` (every k-th frame, k =
// round(fps / eval_fps); eval_fps <= 0 = the clip's own rate), for each sole point and each
// step (f, f + k): the step is a contact step when the point is below `height_m` above the
// floor at both ends; it skates when its horizontal (XY) displacement over the step exceeds
// `displacement_m`. ratio = skating steps / contact steps, over all sole points of both feet.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "mimic/base/status.h"
#include "mimic/rig/bone_map.h"
#include "mimic/rig/motion.h"
#include "mimic/rig/skeleton.h"

namespace mimic {

// One foot's sole points on a rig.
struct FootPoints {
  int foot = -1;  // joint carrying the heel point (the foot role)
  int toe = -1;   // joint carrying the toe point (the toes role); -1: the rig has no toe bone
  Eigen::Vector3d heel_offset_ls = Eigen::Vector3d::Zero();  // foot's frame, metres
  Eigen::Vector3d toe_offset_ls = Eigen::Vector3d::Zero();   // toe's frame, metres
  // Rest-pose toe point in the foot's frame (metres): where the toe point sits on a rigid foot.
  Eigen::Vector3d toe_in_foot_ls = Eigen::Vector3d::Zero();
  // The toe tip: the end of the toe chain (from the toe joint along single children to its
  // end site, else the last joint's head: a Toe_End bone), in the toe joint's frame; without
  // a toe bone the foot's end site in the foot's frame. tip_rest_m: its rest height above the
  // sole (>= 0 where the sole is the tip's). has_tip false: neither exists.
  bool has_tip = false;
  Eigen::Vector3d tip_ls = Eigen::Vector3d::Zero();
  double tip_rest_m = 0.0;
  int tip_joint() const { return toe >= 0 ? toe : foot; }
  // The foot joint's rest frame (model space) and the foot's rest forward: the horizontal
  // direction from the heel point to the toe point (the tip without a toe bone; the foot's
  // own axis without either), unit.
  Eigen::Quaterniond foot_rest_ms = Eigen::Quaterniond::Identity();
  Eigen::Vector3d forward_rest_ms = Eigen::Vector3d::UnitY();
};

// The foot's tilt in a frame `foot_ms` of its joint: where the foot's rest "up" (model Z) has
// turned to since the rest pose (flat on the floor), in the foot's own heading: (along its
// forward, along its left, up), unit. Both rigs' feet stand flat at rest, so equal tilts are the
// same lean on the floor whatever their bones' rest directions.
Eigen::Vector3d FootTilt(const FootPoints& feet, const Eigen::Quaterniond& foot_ms);

// Sole points of the left (left = true) or right foot from the bone map. Refuses a map without
// the foot role. Without a toe role the sole height is the foot's end site (its toe tip), and
// without that either the foot's head.
Result<FootPoints> MakeFootPoints(const Skeleton& skeleton, const BoneMap& map, bool left);

struct FloorContactOptions {
  double height_tolerance_m = 0.10;   // smoothed point at most this far above the floor (metres; captures
                                      // rarely keep a standing foot level: 5-9 cm seen on CMU 131_01)
  double speed_tolerance_mps = 0.30;  // smoothed horizontal speed at most this, m/s
  double smoothing_sigma_s = 0.025;   // Gaussian width of the trajectory filter, seconds
  double min_duration_s = 0.08;       // shorter contacts are dropped
  double max_gap_s = 0.15;            // gaps at most this long are closed (toe-joint jitter; a swing is longer)
  // A contact is trimmed at both ends to the frames within this of its own lowest smoothed
  // height (the support it stands on): a heel still 8 cm up while it comes down about the toe
  // is not yet planted, whatever the floor tolerance lets in (metres, > 0).
  double level_tolerance_m = 0.015;
  // Also count a point still in all three axes (vertical speed too at most
  // speed_tolerance_mps) above the floor tolerance: a step, a stair, a stool's rung. A raised
  // support bears the body's weight, so where the limb's root is given (DetectFloorContacts'
  // roots_ms: the hip of a foot) the point must be below it on that frame: a still foot above
  // its hip (a handstand, a leg swung up and held) stands on nothing.
  bool raised_supports = true;
};

struct ContactInterval {
  int start = -1;  // first frame, inclusive
  int end = -1;    // last frame, inclusive
};

Status ValidateFloorContactOptions(const FloorContactOptions& options);

// Contacts of one point track (num_frames model-space points at `fps`) with the floor plane
// z = floor_height_m. roots_ms (optional, num_frames points): the limb's root per frame (a foot's
// hip), for the raised-support rule; null: a still point is a raised support at any height.
// Refuses fewer than 2 frames, non-finite points or bad options. `out` is cleared and filled in
// frame order, non-overlapping.
Status DetectFloorContacts(const Eigen::Vector3d* points_ms, int num_frames, double fps, double floor_height_m,
                           const FloorContactOptions& options, std::vector<ContactInterval>* out,
                           const Eigen::Vector3d* roots_ms = nullptr);

// Sole point tracks of both feet over a clip: tracks[2 * side + (0 heel | 1 toe)], side 0 left;
// the toe track is empty when the rig has no toe bone. FK of the given motion.
struct SoleTracks {
  std::vector<Eigen::Vector3d> tracks[4];
  std::vector<Eigen::Vector3d> tips[2];   // the toe tips (FootPoints::tip_ls) per side; empty without one
  double tip_rest_m[2] = {0.0, 0.0};      // their FootPoints::tip_rest_m
  std::vector<Eigen::Vector3d> tilts[2];  // FootTilt of each foot per frame
  // The hips (thigh joints' heads: the legs' roots) per side; filled only by ComputeLegTracks
  // measuring soles and knees in one pass (empty otherwise).
  std::vector<Eigen::Vector3d> hips[2];
};
// inputs_checked: the caller validated skeleton and motion (retarget): skip the whole-clip checks.
Status ComputeSoleTracks(const Skeleton& skeleton, const Motion& motion, const FootPoints feet[2], SoleTracks* out,
                         bool inputs_checked = false);

// Lowest height (metres, model space z) of any heel or toe sole point over the clip (not the
// tips): the default floor.
double LowestSoleHeight(const SoleTracks& tracks);

struct FootSkateOptions {
  double height_m = 0.05;         // a contact step: point below this above the floor at both ends
  double displacement_m = 0.025;  // a skating step: horizontal displacement above this
  double eval_fps = 20.0;         // resample rate; <= 0 = the clip's own rate
};

struct FootSkate {
  int contact_steps = 0;
  int skating_steps = 0;
  double ratio = 0.0;     // skating / contact steps; 0 when there are no contact steps
  double eval_fps = 0.0;  // the rate actually used (fps / k)
};

// Frames per step of the measure at `fps`: round(fps / eval_fps), 1 at or below eval_fps.
int SkateStep(double fps, const FootSkateOptions& options);

FootSkate FootSkateRatio(const SoleTracks& tracks, int num_frames, double fps, double floor_height_m,
                         const FootSkateOptions& options);

// Knee angles (radians, 0 = straight) per frame: angle between thigh (hip -> knee) and shin
// (knee -> ankle) directions, from FK of `motion`; and the largest frame-to-frame change.
struct KneeAngles {
  std::vector<double> angles[2];  // [side][frame], side 0 left
  double max_jump_rad = 0.0;      // over both knees
};
Status ComputeKneeAngles(const Skeleton& skeleton, const BoneMap& map, const Motion& motion, KneeAngles* out,
                         bool inputs_checked = false);  // inputs_checked: as for ComputeSoleTracks

// Both of the above from one forward kinematics pass over the legs (the retarget measures
// three motions this way); soles (with feet) or knees (with map) may be null to skip them.
Status ComputeLegTracks(const Skeleton& skeleton, const BoneMap& map, const Motion& motion, const FootPoints feet[2],
                        SoleTracks* soles, KneeAngles* knees, bool inputs_checked = false);

}  // namespace mimic
