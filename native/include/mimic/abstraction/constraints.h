// Spatial constraint recognition (paper §3.4, §4; docs/spec.md §3.3-3.5).
//
// For each tracked sensor: its trajectory is smoothed (signal.h) and its stops found
// (zero_crossings.h: speed minima with the span [first, last] of their zero-crossings). At each
// stop, the distance from the (smoothed) sensor point to every tag site is measured over the
// stop's frames; the first frame below the tag's epsilon makes a constraint. A stop too short
// to hold anything (under 4 smoothing sigmas) is a touch, timed at its speed minimum. The hold
// extends either way while the sensor stays within epsilon and nearly still, and a contact that
// lasts (the sensor stays within epsilon across several stops) is ONE constraint whose hold
// interval covers them all. A SELF site on the sensor's own joint is never a contact for it.
//
// Only speed MINIMA make contacts by default: the paper's rule applied at speed maxima too
// would turn every tag the hand sweeps past into a contact (decoys), while real contacts are
// where a hand starts, stops or reverses.
//
// Surfaces (beyond the paper; docs/surfaces.md): a tag with a figure (FIXED, or MOBILE while
// no one carries it) is touched anywhere on it, not only at its site. At a stop where the
// sensor touches no site (the site rule above finds nothing for it), the sensor's distance to
// each such figure's box (0 inside) is tested the same way against the smaller of the tag's
// epsilon (sized for its site) and `surface_epsilon`, and the nearest figure within it makes ONE contact: its location
// is the held point, moved out to the figure's surface if it was inside; `surface_point` is the point of the surface
// touched. A sensor carrying an object keeps the site rule (the object, not the hand, meets the table).
//
// Near misses: for every tag that got no constraint, and every sensor that could touch it, the
// closest approach the rule saw (distance over the frames of the sensor's stops; over every
// frame, `stopped` false, when the sensor never stops) against the threshold of the rule that
// came closest (the site's epsilon, or the surface's).
//
// Mobile objects (§3.3): a contact with a FREE MOBILE tag grasps it (CONSTRAINED to that
// sensor, grasp offset = site pose in the sensor frame); the same sensor's next FIXED contact
// puts it down there (FREE). While carried, its site moves with the sensor and is not a contact
// for its carrier.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "mimic/abstraction/tags.h"
#include "mimic/abstraction/zero_crossings.h"
#include "mimic/base/signal.h"
#include "mimic/base/status.h"
#include "mimic/rig/kinematics.h"
#include "mimic/rig/skeleton.h"

namespace mimic {

struct ConstraintSettings {
  // Gaussian smoothing width of sensor trajectories, seconds (> 0). 0.055 s (6.6 samples at
  // 120 Hz) keeps a resting hand with 3 mm jitter to one stop and still times arrivals within
  // +-4 frames at 120 Hz (measured on the synthetic reach fixture: 0.03-0.06 s were tried).
  double smoothing_sigma_s = 0.055;
  ZeroCrossingSettings zero_crossings;  // m/s
  // Epsilon of tags that leave theirs at 0, metres (> 0).
  double default_epsilon = 0.05;
  // A stop whose lowest speed is above this (m/s) is a turn, not a stop: no contact there.
  // 0.15 m/s: a hand arriving on the chin bottoms out near 0.15 m/s, a hand swinging past the
  // face while walking near 0.25 m/s (measured on the CMU clips in ../shared/data).
  double max_contact_speed = 0.15;
  // "Nearly still" for hold intervals, m/s: a hold spans the stop and extends either way while
  // the sensor stays within epsilon and slower than this (a hand holding a bottle to the mouth
  // drifts at 0.01-0.05 m/s).
  double hold_max_speed = 0.06;
  // Also test speed maxima (the paper's literal rule); off by default, see above.
  bool contacts_at_speed_maxima = false;
  // Contacts anywhere on a tag's figure (see above); off: every tag by its site only.
  bool surface_contacts = true;
  // The gap (metres, > 0) a sensor resting on a figure's surface leaves: at most a tag's
  // epsilon. 0.07 m: a wrist above its palm on a table 3.3 cm, an ankle above its sole 6 cm,
  // while a hand hanging beside the demo's table stops 7.3-8 cm from it (docs/surfaces.md).
  double surface_epsilon = 0.07;
};

Status ValidateConstraintSettings(const ConstraintSettings& settings);

enum class ConstraintAction : int {
  kContact = 0,  // plain contact (SELF, FIXED, or MOBILE already carried by another sensor)
  kGrasp = 1,    // picked up a FREE MOBILE tag (see CarryInterval)
  kRelease = 2,  // FIXED contact that put down the MOBILE tag `released_tag`
};

const char* ConstraintActionName(ConstraintAction action);                     // "CONTACT", "GRASP", "RELEASE"
Status ParseConstraintAction(const std::string& name, ConstraintAction* out);  // refuses others, naming them

struct SpatialConstraint {
  int id = 0;     // 0-based, in frame order
  int frame = 0;  // first zero-crossing of the stop within epsilon: arrival
  // Hold interval, frames inclusive: hold_start <= frame <= hold_end; the frames where the
  // sensor stayed within epsilon and still (see hold_max_speed). Equal for a brief touch.
  int hold_start = 0;
  int hold_end = 0;
  int event_frame = 0;  // the zero-crossing (speed extremum) the contact was found at
  int sensor = -1;      // index into the sensors
  int tag = -1;         // index into the tags
  TagType type = TagType::kFixed;
  ConstraintAction action = ConstraintAction::kContact;
  int released_tag = -1;  // kRelease: the MOBILE tag put down; else -1
  // Smoothed sensor point, world, metres: averaged over [frame, hold_end] (the held position;
  // the point at `frame` itself for a brief touch).
  Eigen::Vector3d location_ws = Eigen::Vector3d::Zero();
  // The constraint location to map (§4). SELF: the sensor point in the site bone's frame
  // (relative to the bone's head, metres; scale it by the target's bone size ratio).
  // FIXED / MOBILE: equal to location_ws (absolute).
  Eigen::Vector3d location = Eigen::Vector3d::Zero();
  int bone = -1;          // SELF: the joint `location` is relative to; else -1
  double distance = 0.0;  // sensor-site (on_surface: sensor-figure) distance at `frame`, metres (< epsilon)
  // A contact with the tag's figure away from its site: `surface_point` is the point of the
  // figure's surface nearest the held point and `surface_normal` the outward normal there
  // (world); `location` and `location_ws` = surface_point + max(standoff, 0) * surface_normal,
  // where standoff is the held point's signed distance to the figure (the held point itself
  // unless it was inside the figure).
  bool on_surface = false;
  Eigen::Vector3d surface_point = Eigen::Vector3d::Zero();
  Eigen::Vector3d surface_normal = Eigen::Vector3d::UnitZ();
};

// The closest a sensor came to a tag that got no constraint (see the top of this file).
struct NearMiss {
  int sensor = -1;        // index into the sensors
  int tag = -1;           // index into the tags
  double distance = 0.0;  // metres: to the site, or to the figure for a tag with one (surface contacts on)
  int frame = 0;
  double threshold = 0.0;   // the rule's: the tag's epsilon (to_surface: at most surface_epsilon), metres
  bool stopped = true;      // the frame is in one of the sensor's stops (else: it never stops)
  bool to_surface = false;  // distance to the tag's figure (else to its site)
};

// Per-sensor signals and stops, kept for plots and reports.
struct SensorAnalysis {
  FilteredTrajectory filtered;  // world, metres
  std::vector<SpeedExtremum> extrema;
};

// Caller-owned scratch: reuse across clips so steady-state calls do not allocate.
struct ConstraintContext {
  GaussianKernels kernels;
  SignalScratch signal;
  std::vector<Eigen::Vector3d> points;
  struct Stop {
    int sensor;
    int index;
  };
  std::vector<Stop> stops;
};

struct ConstraintResult {
  std::vector<SpatialConstraint> constraints;  // frame order
  std::vector<CarryInterval> carries;          // grasp order
  std::vector<SensorAnalysis> sensors;         // one per sensor
  TagTrack tags;                               // every tag's site per frame, carries applied
  std::vector<NearMiss> near_misses;           // closest first
};

// `track` holds every frame's joint transforms (ForwardKinematics) of a clip at `fps`.
// Validates everything first (skeleton/track sizes, fps, sensors, tags, settings) and says why.
Status FindSpatialConstraints(const Skeleton& skeleton, const PoseTrack& track, double fps,
                              const std::vector<Sensor>& sensors, const std::vector<TagSite>& tags,
                              const ConstraintSettings& settings, ConstraintContext* context, ConstraintResult* out);

// Shared input checks: skeleton valid, track sized for it with >= 2 frames and finite, fps > 0.
Status ValidateTrack(const Skeleton& skeleton, const PoseTrack& track, double fps);

}  // namespace mimic
