// Rest-pose-aware rotation transfer between two rigs (SPEC §4.2).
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
// Root translation: the root's world position is scaled by `root_scale` (default: target leg
// length / source leg length): horizontally relative to the first frame (the character starts
// where the source started, so absolute constraints stay nearby), vertically relative to the
// rest pose (feet stay on the floor). Non-root translation channels are dropped (mocap rigs
// animate only the root; a warning says so when they are not zero).
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "mimic/bone_map.h"
#include "mimic/motion.h"
#include "mimic/skeleton.h"
#include "mimic/status.h"

namespace mimic {

struct TransferOptions {
  // Target / source root-motion scale; <= 0 means the leg-length ratio (thigh + shin + foot
  // heights, averaged over both sides; hip height above the lowest rest joint when the map
  // has no legs).
  double root_scale = 0.0;
  // Turn each target rest bone onto the source rest bone (C_j above). Off: C_j = identity,
  // i.e. pure world-space deltas (same as the naive copy when rest frames coincide).
  bool align_rest_directions = true;
};

// Everything the per-frame transfer needs, computed once from the two rigs.
struct TransferSetup {
  int source_joints = 0;
  int target_joints = 0;
  std::vector<int> source_of_target;             // per target joint, -1 unpaired
  std::vector<Eigen::Quaterniond> source_rest_ms;
  std::vector<Eigen::Quaterniond> target_rest_ms;
  std::vector<Eigen::Vector3d> source_rest_heads_ms;  // metres
  std::vector<Eigen::Vector3d> target_rest_heads_ms;  // metres
  // source_rest_ms[s]^-1 * C_j * target_rest_ms[j] per paired target joint j.
  std::vector<Eigen::Quaterniond> rest_change;
  std::vector<Eigen::Quaterniond> align_ms;       // C_j (identity where unpaired/no direction)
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

// Caller-owned scratch so whole-clip transfers do not allocate per frame.
struct TransferScratch {
  std::vector<Eigen::Quaterniond> source_world;
  std::vector<Eigen::Quaterniond> target_world;
  std::vector<Eigen::Vector3d> source_heads;  // metres, only when needs_source_positions
};

// Maps the whole source motion onto the target (same frames and fps). `out` is resized.
// Quaternions are kept in the hemisphere of the previous frame (no sign flips in curves).
Status TransferMotion(const TransferSetup& setup, const Skeleton& source, const Motion& source_motion,
                      const Skeleton& target, Motion* out, TransferScratch* scratch);

// TransferMotion without re-validating (for callers that validated the same inputs already,
// e.g. Retarget; saves a pass over the clip). Sizes must agree with the setup.
void TransferMotionUnchecked(const TransferSetup& setup, const Skeleton& source, const Motion& source_motion,
                             const Skeleton& target, Motion* out, TransferScratch* scratch);

// The naive mapping the report compares against: local rotations copied joint for joint,
// root translation scaled as above. One frame into caller arrays of target.num_joints().
void NaiveCopyFrame(const TransferSetup& setup, const Skeleton& source, const Motion& source_motion,
                    const Skeleton& target, int frame, Eigen::Quaterniond* rotations,
                    Eigen::Vector3d* translations);

}  // namespace mimic
