// Interpolation between constraint frames (paper §5, equations (1)-(2)).
//
// The progress factor of a time period [k0, k1] is the source's normalised joint-space arc
// length:  s(t) = integral_k0^t |theta'(tau)| dtau,   s_hat(t) = s(t) / s(k1),
// where theta is the stacked rotation of the source joints of the chain (per frame, the joint
// space step is the Euclidean norm of the joints' relative rotation angles). s_hat keeps the
// source's angular velocity profile and timing whatever distance the target covers.
//
// Two modes rewrite a chain's local rotations from its key poses (IK solutions at the keys):
// * kProfile: slerp in joint space between successive key poses with factor s_hat — the
//   paper's method; the source's detail between keys is replaced by its speed profile.
// * kWarp: the mapped motion times a correction that is slerped between the keys' corrections
//   (mapped^-1 * solved) with factor s_hat — keeps the mapped motion's detail (a smooth
//   displacement curve in the sense of motion warping).
// Both hit the key poses exactly. The clip's first and last frames act as keys holding the
// mapped pose (when no constraint is there), so before the first constraint the chain moves
// from the mapped motion to the first key, and after the last it returns to the mapped
// motion, each with the source's s_hat: no jump, and no correction carried to the ends.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "mimic/base/status.h"
#include "mimic/rig/motion.h"

namespace mimic {

enum class InterpolationMode : int { kProfile = 0, kWarp = 1 };
const char* InterpolationModeName(InterpolationMode mode);                       // "profile", "warp"
Status ParseInterpolationMode(const std::string& name, InterpolationMode* out);  // refuses others, naming them
std::vector<std::string> InterpolationModeNames();  // every InterpolationModeName, in order

// s_hat for frames k0..k1 of `source` (0 <= k0 < k1 < frames) into out[0 .. k1-k0]:
// out[0] = 0, out[k1-k0] = 1, non-decreasing. When the joints do not move over the period
// (arc length < 1e-9 rad), falls back to linear time. No allocation.
Status ComputeProgress(const Motion& source, const std::vector<int>& source_joints, int k0, int k1, double* out);

struct ChainKeys {
  std::vector<int> joints;         // target joints rewritten (local rotations)
  std::vector<int> source_joints;  // source joints whose joint-space path gives s_hat
  std::vector<int> frames;         // key frames, strictly increasing, inside the clip
  // Solved local rotations, frames.size() x joints.size(), row per key.
  std::vector<Eigen::Quaterniond> rotations;
};

// A chain's keys with no frames yet: `joints` and the source joints paired with them
// (source_of_target: per target joint, -1 unpaired, e.g. TransferSetup's).
ChainKeys ChainKeysFor(const std::vector<int>& joints, const std::vector<int>& source_of_target);

// Appends a key at `frame` (after the last one) with the chain joints' values of
// `local_rotations` (indexed by target joint, e.g. FramePose::rotations).
void AddKey(ChainKeys* keys, int frame, const Eigen::Quaterniond* local_rotations);

// Key merging, the one place later stages keep earlier stages' keys: `anchors` (strictly
// increasing frames keyed before) join `keys` (strictly increasing) with their current values
// in `motion`; at a frame in both, `keys` wins. No anchors: `keys` unchanged.
void MergeKeys(const std::vector<int>& anchors, const Motion& motion, ChainKeys* keys);

struct InterpolateScratch {
  std::vector<double> progress;
  std::vector<int> frames;                        // keys plus the clip's ends
  std::vector<Eigen::Quaterniond> key_rotations;  // their poses, keys x joints
  std::vector<Eigen::Quaterniond> corrections;    // keys x joints
};

// `motion` holds the mapped target motion on entry; the chain's joints are rewritten in place
// (other joints untouched). Validates keys against both motions.
Status InterpolateChain(const ChainKeys& keys, const Motion& source, InterpolationMode mode, Motion* motion,
                        InterpolateScratch* scratch);

// Angle (radians, 0..pi) of the rotation between two unit quaternions.
double AngleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

}  // namespace mimic
