// Procedural clips with known ground truth for the abstraction tests (and anyone else's).
//
// The rig is minimal but real (a Skeleton + Motion run through the library's FK): hips at
// 1 m, chest, head with two eyes looking along -Y (Blender's front), and two hands that are
// translated directly in the chest frame so their world paths are exactly what the fixture
// draws. World space: Z up, metres.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "mimic/abstraction/constraints.h"
#include "mimic/abstraction/tags.h"
#include "mimic/rig/motion.h"
#include "mimic/rig/skeleton.h"

namespace mimic::testing {

// 10 t^3 - 15 t^4 + 6 t^5: minimum-jerk progress for t in [0, 1] (clamped outside).
double MinimumJerk(double t);

struct SyntheticContact {
  int tag = -1;                                           // index into the clip's tags
  int sensor = 0;                                         // index into the clip's sensors
  int arrive = 0;                                         // frame the hand comes to rest at the target
  int depart = 0;                                         // frame it starts back (== arrive for a tap)
  Eigen::Vector3d location_ws = Eigen::Vector3d::Zero();  // hand point during the contact
};

struct ReachOptions {
  double fps = 120.0;
  double noise_m = 0.002;  // per-axis Gaussian sensor noise (std dev), metres, on both hands
  uint32_t seed = 1;
  int num_reaches = 8;      // distinct FIXED targets, one reach each
  int num_decoys = 4;       // FIXED tags on reach paths at mid-reach (hand at full speed)
  double epsilon = 0.08;    // every tag's epsilon, metres
  bool include_tap = true;  // one reach returns immediately (zero hold)
};

struct SyntheticClip {
  Skeleton skeleton;
  Motion motion;
  std::vector<Sensor> sensors;             // right hand (moves), left hand (rests, noise only)
  std::vector<TagSite> tags;               // targets first, then decoys
  std::vector<SyntheticContact> contacts;  // ground truth, in time order
  int head = -1;
  int right_hand = -1;
  int left_hand = -1;
};

// Reach - hold - return to a resting pose, once per target, with minimum-jerk timing and
// random (seeded) durations: reach 0.6-1.1 s, hold 0.4-1.0 s, rest 0.3-0.7 s.
SyntheticClip MakeReachHoldReturn(const ReachOptions& options);

// Pick up a bottle (MOBILE, FREE), bring it to the mouth (SELF site on the head, which is
// turned 30 degrees to the left the whole clip), put it down on a table spot (FIXED), go home.
// Tags: 0 bottle, 1 mouth, 2 table. Ground truth contacts in that order.
struct CarryClip {
  SyntheticClip clip;
  Eigen::Vector3d bottle_grasp_offset_ws = Eigen::Vector3d::Zero();  // site - hand at the grasp
  Eigen::Vector3d mouth_location_ls = Eigen::Vector3d::Zero();       // hand in the head frame at the mouth
  Eigen::Quaterniond head_rotation_ws = Eigen::Quaterniond::Identity();
};
CarryClip MakeCarryClip(double fps, double noise_m, uint32_t seed);

// The same rig with no reaches: hands and head at rest for `seconds`, with sensor noise.
SyntheticClip MakeRestingClip(double fps, double seconds, double noise_m, uint32_t seed);

// Head turning (minimum-jerk yaw/pitch) to fixate three boxes in turn, holding each ~0.8 s.
struct GazeClip {
  SyntheticClip clip;
  std::vector<int> fixated_tags;    // tag fixated in each fixation, in order
  std::vector<int> fixation_start;  // first frame of each fixation
  std::vector<int> fixation_end;
};
GazeClip MakeGazeClip(double fps, double noise_deg, uint32_t seed);

// Greedy one-to-one matching of detections to ground truth: same tag and sensor, |frame -
// arrive| <= tolerance_s (seconds). Location error is |location_ws - truth| of the matches.
struct DetectionScore {
  int true_positives = 0;
  int false_positives = 0;
  int false_negatives = 0;
  double precision = 0.0;
  double recall = 0.0;
  double max_frame_error = 0.0;   // frames at the clip's rate, over matches
  double mean_frame_error = 0.0;  // signed: detection minus truth
  double max_location_error_m = 0.0;
  double max_hold_end_error = 0.0;  // frames, |hold_end - depart|
};
DetectionScore Score(const SyntheticClip& clip, const std::vector<SpatialConstraint>& detected, double tolerance_s);
std::string Describe(const DetectionScore& score);

}  // namespace mimic::testing
