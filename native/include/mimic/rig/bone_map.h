// Bone map: which joint of a rig plays which humanoid role (docs/spec.md §4.1), and the rig's joint
// chains (paper Fig. 3) derived from it.
//
// Detection reads bone names, tolerant of the common conventions:
//   CMU BVH  DAZ-friendly   hip abdomen chest neck head leftEye lCollar lShldr lForeArm lHand
//                           lThigh lShin lFoot lThumb1 lIndex1 lMid1 ...
//            3dsMax         Hips LeftHip LeftKnee LeftAnkle LeftToe lowerback Chest Chest2
//                           lowerneck Neck Head LeftCollar LeftShoulder LeftElbow LeftWrist
//            MotionBuilder  Hips LeftUpLeg LeftLeg LeftFoot LeftToeBase LowerBack Spine Spine1
//                           Neck Neck1 Head LeftShoulder LeftArm LeftForeArm LeftHand
//   Mixamo ("mixamorig:" or any "prefix:"), Rokoko / MakeHuman game rigs (same words),
//   Rigify metarig (spine, spine.001..006, upper_arm.L, forearm.L, f_index.01.L ...) and its
//   generated DEF- bones (twist segments .001 are skipped), Unreal mannequin (pelvis,
//   spine_01.., clavicle_l, upperarm_l, lowerarm_l, hand_l, thigh_l, calf_l, foot_l, ball_l),
//   DAZ Genesis (lShldrBend, lForearmBend, lThighBend; Twist bones skipped), Character
//   Creator (CC_Base_L_Upperarm ...), Unity / Godot / VRM humanoid (LeftUpperArm, LeftLowerArm,
//   LeftUpperLeg, LeftLowerLeg, LeftToes, Chest, UpperChest), VRoid (J_Bip_L_UpperArm,
//   J_Bip_C_Spine), game rigs (UpperArm.L, LowerArm.L with a Palm.L or Hand.L). rig_presets.h names these conventions
//   and settles, per rig, the roles these rules get wrong.
// Names give a side (l/L/left prefix, .L/_l suffix ...) and a word; the hierarchy settles what
// words cannot: "LeftShoulder" is the clavicle in Mixamo but the upper arm under a
// "LeftCollar" in CMU's 3dsMax release, so limb roles are found by walking up from the hand
// (foot): forearm = its parent segment, upper arm = the next, clavicle = the sided joint above.
// The spine is the path hips -> head: joints up to the one the clavicles hang from are spine /
// chest / upper chest, the rest neck. Nothing is guessed silently: roles not found are listed.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include "mimic/base/status.h"
#include "mimic/rig/skeleton.h"

namespace mimic {

enum class Role : int {
  kHips = 0,
  kSpine,
  kChest,
  kUpperChest,
  kNeck,
  kHead,
  kLeftEye,
  kRightEye,
  kLeftClavicle,
  kLeftUpperArm,
  kLeftForearm,
  kLeftHand,
  kRightClavicle,
  kRightUpperArm,
  kRightForearm,
  kRightHand,
  kLeftThigh,
  kLeftShin,
  kLeftFoot,
  kLeftToes,
  kRightThigh,
  kRightShin,
  kRightFoot,
  kRightToes,
  // Fingers: 5 fingers (thumb, index, middle, ring, little) x 3 phalanges, left then right.
  kLeftThumb1,
  kRightThumb1 = kLeftThumb1 + 15,
  kCount = kRightThumb1 + 15,
};
constexpr int kRoleCount = static_cast<int>(Role::kCount);

// "hips", "spine", "chest", "upper_chest", "neck", "head", "left_eye", "left_clavicle",
// "left_upper_arm", "left_forearm", "left_hand", "left_thigh", "left_shin", "left_foot",
// "left_toes", "left_thumb_1" .. "left_little_3" (fingers: thumb index middle ring little),
// and the same with "right_".
const char* RoleName(Role role);
// Inverse of RoleName; returns false for an unknown name.
bool ParseRole(const std::string& name, Role* out);
// Finger role: finger 0..4 (thumb..little), phalanx 0..2.
Role FingerRole(bool left, int finger, int phalanx);
// Roles a retarget cannot do without (hips, spine, head, both arms and legs down to hand/foot).
bool IsRequiredRole(Role role);

struct BoneMap {
  // Joint index on the rig for each role, -1 when the rig has none.
  std::array<int, kRoleCount> joints;
  BoneMap() { joints.fill(-1); }

  int operator[](Role r) const { return joints[static_cast<int>(r)]; }
  int& operator[](Role r) { return joints[static_cast<int>(r)]; }

  // Indices within the skeleton, no joint used twice.
  Status Validate(const Skeleton& skeleton) const;
};

struct BoneMapDetection {
  BoneMap map;
  std::string preset;                  // RigPreset id the names match (rig_presets.h), or "generic"
  std::string preset_label;            // its label, "Generic" when none matches
  std::vector<Role> unmapped;          // every role with no joint (optional ones included)
  std::vector<Role> missing_required;  // the subset of `unmapped` that IsRequiredRole
  // Why required roles are missing where the rig says more than their names: e.g. "left foot
  // 'Foot.L' is not below the leg: its parent is 'Root', not 'LowerLeg.L'" (a foot that hangs
  // from the root, as game rigs with IK feet have, cannot be reached by a leg chain).
  std::vector<std::string> notes;
};

// Explicit choices, applied after detection: role name -> joint name; an empty joint name
// forces the role unmapped. Unknown role or joint names are refused (kNotFound).
using BoneMapOverrides = std::map<std::string, std::string>;

// Detects roles from names and hierarchy; validates the skeleton first. A rig matching a known
// preset (rig_presets.h) takes the preset's explicit roles over name parsing; overrides win
// over both.
Result<BoneMapDetection> DetectBoneMap(const Skeleton& skeleton, const BoneMapOverrides& overrides = {});

// Target joint -> source joint pairs: roles mapped on both rigs first, then joints of the same
// name that no role claimed (so the same skeleton pairs completely). -1 where unpaired.
Result<std::vector<int>> PairJoints(const Skeleton& source, const BoneMap& source_map, const Skeleton& target,
                                    const BoneMap& target_map);

// Joint chains of paper Fig. 3. Every joint belongs to exactly one chain: its role's chain, or
// (unmapped joints, e.g. twist bones, CMU's LHipJoint) the chain of its parent.
enum class ChainKind : int {
  kRoot = 0,  // hips and whatever hangs from them without a role
  kSpine,     // spine, chest, upper chest
  kNeckHead,  // neck, head, eyes
  kLeftArm,   // clavicle, upper arm, forearm, hand
  kRightArm,
  kLeftLeg,  // thigh, shin, foot, toes
  kRightLeg,
  kLeftFingers,
  kRightFingers,
  kCount,
};
constexpr int kChainCount = static_cast<int>(ChainKind::kCount);
const char* ChainName(ChainKind kind);  // "root", "spine", "neck_head", "left_arm", ...

struct ChainDecomposition {
  std::vector<int> chain_of_joint;                   // ChainKind per joint
  std::array<std::vector<int>, kChainCount> joints;  // members in index (parent-first) order
};
// Map must be valid for the skeleton (checked).
Result<ChainDecomposition> DecomposeChains(const Skeleton& skeleton, const BoneMap& map);

}  // namespace mimic
