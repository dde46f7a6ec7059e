// Tracking sensors and tag objects (paper §3.2-3.3, docs/spec.md §2-3).
//
// World space ("ws") is Blender's: Z up, metres; with the armature at the origin it is the
// model space of kinematics.h, so PoseTrack positions are world positions here.
//
// A tag object is a SITE (the point whose distance to a sensor is measured; it has a frame,
// the "site space", "ss"), a FIGURE (an oriented box in site space, used for gaze hits and
// moved with carried objects), a TYPE, an EPSILON and, for MOBILE tags, a STATUS.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "mimic/base/status.h"
#include "mimic/rig/kinematics.h"
#include "mimic/rig/skeleton.h"

namespace mimic {

// A tracked point on the rig: joint `joint`'s head plus `offset_ls` in the joint's frame.
struct Sensor {
  std::string name;  // for messages and reports; defaults to the joint's name when empty
  int joint = -1;    // index into the skeleton; must exist
  Eigen::Vector3d offset_ls = Eigen::Vector3d::Zero();  // metres, joint frame; finite
};

enum class TagType : int { kSelf = 0, kFixed = 1, kMobile = 2 };
enum class MobileStatus : int { kFree = 0, kConstrained = 1 };

// Enum <-> string tables (the names the tags JSON, the add-on and the bindings use).
const char* TagTypeName(TagType type);                       // "SELF", "FIXED", "MOBILE"
Status ParseTagType(const std::string& name, TagType* out);  // refuses others, naming them
const char* MobileStatusName(MobileStatus status);           // "FREE", "CONSTRAINED"
Status ParseMobileStatus(const std::string& name, MobileStatus* out);
std::vector<std::string> TagTypeNames();       // every TagTypeName, in order
std::vector<std::string> MobileStatusNames();  // every MobileStatusName, in order

// A box: centre, orientation and half sizes, in the frame its owner names.
struct OrientedBox {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();              // metres
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();  // box axes; unit
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();        // metres, each >= 0

  bool empty() const { return !(half_extents.array() > 0.0).any(); }
};

struct TagSite {
  std::string name;  // non-empty, unique among the tags
  TagType type = TagType::kFixed;

  // SELF only: the joint that carries the site and the site's offset in that joint's frame
  // (metres). Site space is the joint's frame moved to the site point. Use
  // SelfOffsetFromRestAxes for offsets given in world axes at the rest pose (tags JSON).
  int bone = -1;
  Eigen::Vector3d offset_ls = Eigen::Vector3d::Zero();

  // FIXED / MOBILE: the site's pose in the world at frame 0 (metres). FIXED sites never move;
  // MOBILE sites stay there until carried. rotation_ws orients the figure (default identity:
  // a box with world-aligned sides).
  Eigen::Vector3d location_ws = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation_ws = Eigen::Quaterniond::Identity();

  // The tag figure in site space. Empty (all half extents 0): no figure, so gaze never hits
  // this tag and a carried object has no box.
  OrientedBox figure_ss;

  // Proximity threshold, metres. 0 = use the abstraction's default; negative is refused.
  double epsilon = 0.0;

  // MOBILE only: status at frame 0. CONSTRAINED = already in hand, carried by `initial_carrier`
  // (index into the sensors) or, when that is -1, by the sensor nearest the site at frame 0.
  MobileStatus initial_status = MobileStatus::kFree;
  int initial_carrier = -1;
};

// Checks names (non-empty, unique), SELF bones (existing joints), finite values, unit
// rotations, non-negative half extents and epsilons, initial carriers (< num_sensors).
// The message names the tag.
Status ValidateTags(const Skeleton& skeleton, const std::vector<TagSite>& tags, int num_sensors);
// Checks joints exist and offsets are finite. The message names the sensor.
Status ValidateSensors(const Skeleton& skeleton, const std::vector<Sensor>& sensors);

// SELF offset given relative to the bone's head in world axes at the rig's rest pose (as the
// tags JSON and Blender's bone-parented empties give it) -> the offset in the bone's frame.
Eigen::Vector3d SelfOffsetFromRestAxes(const Skeleton& skeleton, int bone, const Eigen::Vector3d& offset_rest_ws);

// Sensor point and frame at `frame` (world; metres). No validation (hot path).
inline Eigen::Vector3d SensorPoint(const PoseTrack& track, const Sensor& s, int frame) {
  return track.position(frame, s.joint) + track.rotation(frame, s.joint) * s.offset_ls;
}

// A MOBILE tag carried by a sensor over frames [start, end] (inclusive): its site pose is the
// sensor's frame times the grasp offset. After `end` it stays where it was put down.
struct CarryInterval {
  int tag = -1;     // index into tags
  int sensor = -1;  // index into sensors
  int start = 0;    // frame of the grasp (0 for tags CONSTRAINED from the start)
  int end = 0;      // frame of the release; the clip's last frame if never released
  // Site pose in the sensor's frame (sensor point as origin, joint axes), metres. Found at the
  // grasp (the position offset averaged over the hold before the lift).
  Eigen::Vector3d grasp_offset_ls = Eigen::Vector3d::Zero();
  Eigen::Quaterniond grasp_rotation_ls = Eigen::Quaterniond::Identity();
};

// Grasp offset that makes the site keep its pose `site_ws`/`site_rot_ws` relative to the sensor
// at `frame`.
void GraspOffset(const PoseTrack& track, const Sensor& sensor, int frame, const Eigen::Vector3d& site_ws,
                 const Eigen::Quaterniond& site_rot_ws, CarryInterval* carry);

// Per-frame world pose of every tag site, indexed [frame * num_tags + tag].
struct TagTrack {
  int num_frames = 0;
  int num_tags = 0;
  std::vector<Eigen::Vector3d> sites_ws;         // metres
  std::vector<Eigen::Quaterniond> rotations_ws;  // site frames
  std::vector<int> carrier;                      // sensor index carrying the tag at that frame, -1 if none (FREE)

  const Eigen::Vector3d& site(int frame, int tag) const {
    return sites_ws[static_cast<size_t>(frame) * num_tags + tag];
  }
  const Eigen::Quaterniond& rotation(int frame, int tag) const {
    return rotations_ws[static_cast<size_t>(frame) * num_tags + tag];
  }
};

// Pose of a tag that is not carried at `frame`: SELF from its bone, FIXED and FREE MOBILE from
// `rest_ws`/`rest_rot_ws` (the tag's current resting place). No validation.
void UncarriedSitePose(const PoseTrack& track, const TagSite& tag, int frame, const Eigen::Vector3d& rest_ws,
                       const Eigen::Quaterniond& rest_rot_ws, Eigen::Vector3d* site_ws, Eigen::Quaterniond* rot_ws);

// Fills `out` for every frame of `track` from the tags and the carry intervals (which must not
// overlap for one tag; sorted by start per tag). Inputs are assumed validated.
void BuildTagTrack(const PoseTrack& track, const std::vector<Sensor>& sensors, const std::vector<TagSite>& tags,
                   const std::vector<CarryInterval>& carries, TagTrack* out);

// The tag's figure at `frame` in world space (empty box if the tag has no figure).
OrientedBox WorldFigure(const TagSite& tag, const TagTrack& track, int frame, int tag_index);

// The tag's figure in world space with its site at `site_ws` / `rot_ws` (empty if it has none).
OrientedBox FigureAt(const TagSite& tag, const Eigen::Vector3d& site_ws, const Eigen::Quaterniond& rot_ws);

// The point of a box's surface nearest `p` (on a face, an edge or a corner), the outward normal
// there (outside: towards `p`, so p = point + signed_distance * normal; inside, or on the
// surface: the nearest face's normal) and p's signed distance to the box (metres; negative
// inside: minus the depth below the nearest face). The box must have a figure (not empty);
// a zero half extent is a flat box (a wall, a plank).
struct SurfacePoint {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double signed_distance = 0.0;
};
SurfacePoint NearestSurfacePoint(const OrientedBox& box, const Eigen::Vector3d& p);

}  // namespace mimic
