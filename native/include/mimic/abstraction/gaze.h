// Visual attention (paper §6, docs/spec.md §3.6): the line of sight, its zero-crossings (angular speed
// extrema of the gaze direction) and ray casts against the tag figures' oriented boxes.
//
// The gaze direction is a unit vector per frame; smoothing and differentiating it as a 3D
// trajectory (signal.h) gives its angular velocity (rad/s) directly, so the same stop finder
// (zero_crossings.h) finds fixations: angular speed minima.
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

// Line of sight in the head joint's frame.
struct LineOfSight {
  int head = -1;                                                 // joint whose frame carries the line of sight
  std::vector<int> eyes;                                         // eye joints found (may be empty)
  Eigen::Vector3d origin_ls = Eigen::Vector3d::Zero();           // metres, head frame (eye midpoint)
  Eigen::Vector3d forward_ls = Eigen::Vector3d(0.0, -1.0, 0.0);  // unit, head frame
};

// Derives the line of sight from the rig's rest pose. Head: the joint named "head"
// (case-insensitive), else the first whose name contains "head". Eyes: joints whose name
// contains "eye" below the head. Forward (in the rest pose, perpendicular to up = root->head):
// from the head towards the eye midpoint when eyes exist, else left x up, where left is the
// widest left/right-named joint pair ("Left"/"Right", "l"/"r" prefixes, ".L"/".R" and
// "_l"/"_r" suffixes). Origin: the eye midpoint, else EstimatedEyeOrigin. NotFound when there
// is no head, Invalid when no forward can be found (pass one explicitly then).
Result<LineOfSight> FindLineOfSight(const Skeleton& skeleton);

// Where the eyes of a rig without eye joints are, in the head joint's frame (metres): the head
// joint of a game or capture rig sits at the skull's base, 8-12 cm below and behind the eyes.
// From the head's extent h above its joint (its end site, else its farthest descendant such
// as HeadTop_End or the face bones, measured along up; without any, 0.11 of the rig's height,
// head over lowest joint): kEyeHeightOfHead * h up and kEyeForwardOfHead * h forward
// (adult head proportions: eyes at mid-height of a 23 cm head, 9-10 cm in front of the atlas).
// up_ms and forward_ms are the rest pose's unit axes.
constexpr double kEyeHeightOfHead = 0.45;
constexpr double kEyeForwardOfHead = 0.5;
Eigen::Vector3d EstimatedEyeOrigin(const Skeleton& skeleton, int head, const Eigen::Vector3d& up_ms,
                                   const Eigen::Vector3d& forward_ms);

struct GazeSettings {
  // Gaussian smoothing width of the gaze direction, seconds (> 0).
  double smoothing_sigma_s = 0.05;
  // Fixations: angular speed extrema in rad/s. A head turn is 1-5 rad/s; 0.3 rad/s of
  // prominence ignores head bob.
  ZeroCrossingSettings zero_crossings{0.3, 0.2, 0.05};
  // A fixation whose lowest angular speed is above this (rad/s) is a sweep: no gaze there.
  double max_fixation_speed = 0.5;
  double max_distance = 20.0;  // metres; hits farther away are ignored
  // Visual cone, degrees (0 <= cone < 90): a figure counts as looked at when it lies within
  // this angle of the line of sight. People turn the head only part of the way to what they
  // look at; the eyes do the rest, commonly 10-15 degrees. 0: the line of sight must hit it.
  double cone_deg = 12.0;
};

Status ValidateGazeSettings(const GazeSettings& settings);

struct GazeConstraint {
  int id = 0;
  int frame = 0;        // first frame of the fixation whose ray hits the tag's figure
  int event_frame = 0;  // the angular-speed minimum the fixation was found at
  int tag = -1;         // index into the tags
  // The point of the line of sight nearest the figure (on it when the line hits), world,
  // metres: what the target keeps looking at.
  Eigen::Vector3d point_ws = Eigen::Vector3d::Zero();
  double distance = 0.0;    // of that point from the eye origin, metres
  double offset_rad = 0.0;  // angular offset of the figure from the line of sight (0: hit)
};

// Ray (origin, unit direction) against a box; returns the entry distance along the ray or -1
// when it misses (or the box is empty, or the origin is inside it: a head inside its own
// figure does not look at it).
double RayBoxDistance(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, const OrientedBox& box);

// Angular offset (radians) of a box from a ray: the smallest angle between the ray and a
// direction from its origin into the box (0 when the ray hits it), searched along the ray up
// to max_distance; *along: the distance along the ray of the point nearest the box. Returns
// -1 for an empty box or one holding the origin.
double RayBoxAngle(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, const OrientedBox& box,
                   double max_distance, double* along);

// The figure looked at, at `frame`: among those within `cone_rad` of the ray, the smallest
// angular offset, the nearer on a tie. Returns the tag index (or -1); *offset_rad and *along
// (distance along the ray of its nearest point) when found.
int FixatedFigure(const std::vector<TagSite>& tags, const TagTrack& tag_track, int frame,
                  const Eigen::Vector3d& origin_ws, const Eigen::Vector3d& direction_ws, double max_distance,
                  double cone_rad, double* offset_rad, double* along);

// Nearest figure hit at `frame`: returns the tag index (or -1) and its distance.
int NearestFigureHit(const std::vector<TagSite>& tags, const TagTrack& tag_track, int frame,
                     const Eigen::Vector3d& origin_ws, const Eigen::Vector3d& direction_ws, double max_distance,
                     double* distance);

struct GazeContext {
  GaussianKernels kernels;
  SignalScratch signal;
  std::vector<Eigen::Vector3d> directions;
};

struct GazeResult {
  std::vector<GazeConstraint> constraints;
  FilteredTrajectory direction;        // smoothed gaze direction; velocity in rad/s
  std::vector<SpeedExtremum> extrema;  // angular speed extrema, rad/s
};

// Validates everything first. `tag_track` must cover every frame (FindSpatialConstraints makes
// one with carried objects moved); consecutive fixations on the same tag whose rays hit it at
// every frame between them are one gaze constraint.
Status FindGazeConstraints(const Skeleton& skeleton, const PoseTrack& track, double fps, const LineOfSight& sight,
                           const std::vector<TagSite>& tags, const TagTrack& tag_track, const GazeSettings& settings,
                           GazeContext* context, GazeResult* out);

}  // namespace mimic
