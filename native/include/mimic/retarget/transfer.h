// Rest-pose-aware rotation transfer between two rigs (docs/spec.md §4.2).
//
// A source joint's motion is taken as its world-space delta from its own rest frame,
//   D_s(f) = source_world(f) * source_rest_ws^-1,
// and applied to the paired target joint's rest frame:
//   target_world(f) = D_s(f) * C_j * target_rest_ws,
// where C_j (computed once from the two rest poses) turns the target bone's rest direction
// onto the source bone's, so a T-pose source drives an A-pose target with the same world bone
// directions, and bone rolls / axis conventions drop out (they live in the rest frames).
// Local pose values follow from the target's own parent chain. Target joints without a
// source partner keep their rest pose relative to their parent.
//
// Root motion: the hips (the hips role; the root joint when the map has none) follow the
// source's hips, wherever either rig's root bone and rest pose put them (Mixamo's Hips at 1 m,
// a `root` bone at the origin with the pelvis above it, a BVH whose rest root sits at 0).
// Vertically the hips stand at the target's standing hip height (hips above the lowest sole
// point in the rest pose) above the source's floor, plus the source's own rise or drop from
// its standing height scaled by `root_scale` (default: target leg length / source leg
// length), so the feet stand on that floor whatever either rig's proportions;
// horizontally as RootMotion says (scaled from the first frame by default: the character starts
// where the source started, so absolute constraints stay nearby). The motion is written as the
// translation of the target's root joint (the hips themselves, or the root bone above them).
// Non-root translation channels are dropped (mocap rigs animate only the root; a warning says
// so when they are not zero).
#pragma once

#include <Eigen/Geometry>
#include <limits>
#include <string>
#include <vector>

#include "mimic/base/status.h"
#include "mimic/rig/bone_map.h"
#include "mimic/rig/motion.h"
#include "mimic/rig/skeleton.h"

namespace mimic {

// How the hips travel horizontally (vertically they always keep the scaled height above the floor).
enum class RootMotion : int {
  kScaled = 0,   // travel scaled by root_scale from the first frame (the default)
  kInPlace = 1,  // travel removed: the hips sway about the first frame's place (the path smoothed
                 // by a Gaussian of kInPlaceSigmaS is taken out), the sway scaled
  kSource = 2,   // the source's own travel, unscaled
};
constexpr double kInPlaceSigmaS = 0.5;
// "scaled", "in-place", "source"; ParseRootMotion refuses anything else (naming it).
const char* RootMotionName(RootMotion mode);
Status ParseRootMotion(const std::string& name, RootMotion* out);
std::vector<std::string> RootMotionNames();  // every RootMotionName, in order

struct TransferOptions {
  // Target / source root-motion scale; <= 0 means the leg-length ratio (thigh + shin + foot
  // heights, averaged over both sides; hip height above the lowest rest joint when the map
  // has no legs).
  double root_scale = 0.0;
  // Turn each target rest bone onto the source rest bone (C_j above). Off: C_j = identity,
  // i.e. pure world-space deltas (same as the naive copy when rest frames coincide).
  bool align_rest_directions = true;
  RootMotion root_motion = RootMotion::kScaled;
  // The source's floor (model-space z, metres) that the hips' height is measured from; NaN =
  // the source's lowest sole point over the clip (foot_contacts.h), or its lowest joint head
  // when the map has no feet.
  double floor_m = std::numeric_limits<double>::quiet_NaN();
};

// Everything the per-frame transfer needs, computed once from the two rigs.
struct TransferSetup {
  int source_joints = 0;
  int target_joints = 0;
  std::vector<int> source_of_target;  // per target joint, -1 unpaired
  std::vector<Eigen::Quaterniond> source_rest_ms;
  std::vector<Eigen::Quaterniond> target_rest_ms;
  std::vector<Eigen::Vector3d> source_rest_heads_ms;  // metres
  std::vector<Eigen::Vector3d> target_rest_heads_ms;  // metres
  // source_rest_ms[s]^-1 * C_j * target_rest_ms[j] per paired target joint j.
  std::vector<Eigen::Quaterniond> rest_change;
  std::vector<Eigen::Quaterniond> align_ms;  // C_j (identity where unpaired/no direction)
  // Where the source bone passes through unpaired joints (CMU 3dsMax lowerneck -> Neck ->
  // Head onto one DAZ neck), its direction is not fixed in the source joint's frame: per
  // frame the target bone is swung onto the source's actual world direction. aim_source[j] is
  // that source descendant (-1: not needed), aim_target_ls[j] the target bone in j's frame.
  std::vector<int> aim_source;
  std::vector<Eigen::Vector3d> aim_target_ls;
  bool needs_source_positions = false;
  // Size ratio target / source of each paired target joint's bone (its rest aim direction's
  // length); root_scale where the joint has no bone to measure.
  std::vector<double> segment_scale;
  double root_scale = 1.0;
  RootMotion root_motion = RootMotion::kScaled;
  double floor_m = std::numeric_limits<double>::quiet_NaN();  // as given in TransferOptions
  // Root joint .. hips on each rig, root first (one entry when the hips are the root).
  std::vector<int> source_hips_path, target_hips_path;
  BoneMap source_map;                                       // for the floor when floor_m is NaN
  double source_standing_m = 0.0, target_standing_m = 0.0;  // StandingHipHeight of each rig
  std::vector<std::string> warnings;
};

// Validates both rigs and maps; pairs joints (PairJoints) and computes C_j and the scale.
Status PrepareTransfer(const Skeleton& source, const BoneMap& source_map, const Skeleton& target,
                       const BoneMap& target_map, const TransferOptions& options, TransferSetup* out);

// A point fixed to source joint `pair(target_joint)` (offset in that joint's frame, metres),
// carried over to the target joint: same direction relative to the mapped bone, length scaled
// by the bone's size ratio (paper §4, SELF sites). Returns the offset in the target joint's
// frame, metres. Refuses unpaired or out-of-range joints and non-finite offsets.
Result<Eigen::Vector3d> MapOffsetToTarget(const TransferSetup& setup, int target_joint,
                                          const Eigen::Vector3d& source_offset_ls);

// Leg length of a rig in metres (see TransferOptions::root_scale).
double LegLength(const Skeleton& skeleton, const BoneMap& map);
// Height of the hips above the lowest sole point in the rest pose (metres); above the lowest
// joint when the map has no feet.
double StandingHipHeight(const Skeleton& skeleton, const BoneMap& map);

// Caller-owned scratch so whole-clip transfers do not allocate per frame.
struct TransferScratch {
  std::vector<Eigen::Quaterniond> source_world;
  std::vector<Eigen::Quaterniond> target_world;
  std::vector<Eigen::Vector3d> source_heads;  // metres, only when needs_source_positions
  // Where the target's hips go on each frame (model space, metres): filled by TransferMotion,
  // read by NaiveCopyFrame.
  std::vector<Eigen::Vector3d> hips_track_ms;
  double floor_m = 0.0;                       // the source floor the track was measured from
  std::vector<Eigen::Vector3d> target_heads;  // FK of the target's root .. hips
  std::vector<Eigen::Quaterniond> target_frames;
};

// Maps the whole source motion onto the target (same frames and fps). `out` is resized.
// Quaternions are kept in the hemisphere of the previous frame (no sign flips in curves).
Status TransferMotion(const TransferSetup& setup, const Skeleton& source, const Motion& source_motion,
                      const Skeleton& target, Motion* out, TransferScratch* scratch);

// TransferMotion without re-validating (for callers that validated the same inputs already,
// e.g. Retarget; saves a pass over the clip). Sizes must agree with the setup.
Status TransferMotionUnchecked(const TransferSetup& setup, const Skeleton& source, const Motion& source_motion,
                               const Skeleton& target, Motion* out, TransferScratch* scratch);

// The naive mapping the report compares against: local rotations copied joint for joint,
// root translation as above (the hips track of the TransferMotion that filled `scratch`). One
// frame into caller arrays of target.num_joints().
void NaiveCopyFrame(const TransferSetup& setup, const Motion& source_motion, const Skeleton& target,
                    TransferScratch* scratch, int frame, Eigen::Quaterniond* rotations, Eigen::Vector3d* translations);

}  // namespace mimic
