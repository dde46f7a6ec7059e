#include "mimic/rig/rig_presets.h"

#include <set>

namespace mimic {

const std::vector<RigPreset>& RigPresets() {
  // Built once, thread-safely (function-local static initialisation).
  static const std::vector<RigPreset> presets = {
      {"mixamo",
       "Mixamo",
       {"Hips", "Spine", "Spine1", "Spine2", "Neck", "Head", "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand",
        "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase"},
       {}},
      {"rigify_metarig",
       "Rigify metarig",
       {"spine", "spine.001", "spine.002", "spine.003", "spine.004", "spine.005", "spine.006", "shoulder.L",
        "upper_arm.L", "forearm.L", "hand.L", "thigh.L", "shin.L", "foot.L"},
       {}},
      {"rigify",
       "Rigify (generated rig)",
       {"root", "torso", "ORG-spine", "DEF-spine", "DEF-upper_arm.L", "DEF-forearm.L", "DEF-hand.L", "DEF-thigh.L",
        "DEF-shin.L", "DEF-foot.L", "upper_arm_fk.L"},
       {}},
      {"unreal_ue4",
       "Unreal Mannequin (UE4)",
       {"root", "pelvis", "spine_01", "spine_02", "spine_03", "neck_01", "head", "clavicle_l", "upperarm_l",
        "lowerarm_l", "hand_l", "thigh_l", "calf_l", "foot_l", "ball_l"},
       {}},
      {"unreal_ue5",
       "Unreal Mannequin (UE5)",
       {"root", "pelvis", "spine_01", "spine_02", "spine_03", "spine_04", "spine_05", "neck_01", "neck_02", "head",
        "clavicle_l", "upperarm_l", "lowerarm_l", "hand_l", "thigh_l", "calf_l", "foot_l", "ball_l"},
       // Five spine bones: the chest is the middle one (the parser takes the one below the
       // clavicles' spine_05), so a three-bone source spine bends the whole column.
       {{Role::kChest, "spine_03"}}},
      {"makehuman",
       "MakeHuman / MPFB default",
       {"root", "spine05", "spine04", "spine03", "spine02", "spine01", "neck01", "head", "clavicle.L", "shoulder01.L",
        "upperarm01.L", "lowerarm01.L", "wrist.L", "pelvis.L", "upperleg01.L", "lowerleg01.L", "foot.L"},
       // Five spine bones with the clavicles on spine03 and two more above: the parser would
       // call spine02 the neck.
       {{Role::kHips, "root"},
        {Role::kSpine, "spine05"},
        {Role::kChest, "spine03"},
        {Role::kUpperChest, "spine01"},
        {Role::kNeck, "neck01"}}},
      {"makehuman_game_engine",
       "MakeHuman / MPFB game engine",
       {"Root", "pelvis", "spine_01", "spine_02", "spine_03", "neck_01", "head", "clavicle_l", "upperarm_l",
        "lowerarm_l", "hand_l", "thigh_l", "calf_l", "foot_l", "ball_l"},
       {}},
      {"cmu_3dsmax",
       "CMU BVH (3dsMax-friendly)",
       {"Hips", "LHipJoint", "LeftHip", "LeftKnee", "LeftAnkle", "RHipJoint", "RightHip", "RightKnee", "RightAnkle"},
       {}},
      {"cmu_motionbuilder",
       "CMU BVH (MotionBuilder-friendly)",
       {"Hips", "LHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "LowerBack", "Spine", "Spine1", "Neck",
        "Neck1", "Head", "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand"},
       {}},
      {"cmu_daz",
       "CMU BVH (DAZ-friendly)",
       {"hip", "abdomen", "chest", "neck", "head", "lCollar", "lShldr", "lForeArm", "lHand", "lThigh", "lShin",
        "lFoot"},
       {}},
      {"daz_genesis",
       "DAZ Genesis",
       {"hip", "pelvis", "abdomenLower", "abdomenUpper", "chestLower", "chestUpper", "neckLower", "neckUpper", "head",
        "lCollar", "lShldrBend", "lForearmBend", "lHand", "lThighBend", "lShin", "lFoot"},
       {}},
      {"character_creator",
       "Character Creator",
       {"CC_Base_Hip", "CC_Base_Pelvis", "CC_Base_Waist", "CC_Base_Spine01", "CC_Base_Spine02", "CC_Base_Head",
        "CC_Base_L_Clavicle", "CC_Base_L_Upperarm", "CC_Base_L_Forearm", "CC_Base_L_Hand", "CC_Base_L_Thigh",
        "CC_Base_L_Calf", "CC_Base_L_Foot"},
       {}},
      // Unity's humanoid avatar (Mecanim) names; VRM's humanoid bones are the same words.
      {"unity_humanoid",
       "Unity humanoid",
       {"Hips", "Spine", "Chest", "Neck", "Head", "LeftShoulder", "LeftUpperArm", "LeftLowerArm", "LeftHand",
        "LeftUpperLeg", "LeftLowerLeg", "LeftFoot"},
       {}},
      // Godot's SkeletonProfileHumanoid: Unity's words, a Root, and a thumb that starts at its
      // metacarpal (Unity's thumb starts at its proximal). Told apart from Unity by that bone.
      {"godot_humanoid",
       "Godot humanoid (SkeletonProfileHumanoid)",
       {"Root", "Hips", "Spine", "Chest", "Neck", "Head", "LeftShoulder", "LeftUpperArm", "LeftLowerArm", "LeftHand",
        "LeftThumbMetacarpal", "LeftUpperLeg", "LeftLowerLeg", "LeftFoot"},
       {{FingerRole(true, 0, 0), "LeftThumbMetacarpal"},
        {FingerRole(true, 0, 1), "LeftThumbProximal"},
        {FingerRole(true, 0, 2), "LeftThumbDistal"},
        {FingerRole(false, 0, 0), "RightThumbMetacarpal"},
        {FingerRole(false, 0, 1), "RightThumbProximal"},
        {FingerRole(false, 0, 2), "RightThumbDistal"}}},
      // VRoid Studio's VRM exports: J_Bip_C_ (centre), J_Bip_L_ / J_Bip_R_ bones; the eyes are
      // adjusters (J_Adj_L_FaceEye); J_Sec_ bones are secondary motion (hair, clothes).
      {"vrm",
       "VRM (VRoid)",
       {"J_Bip_C_Hips", "J_Bip_C_Spine", "J_Bip_C_Chest", "J_Bip_C_Neck", "J_Bip_C_Head", "J_Bip_L_Shoulder",
        "J_Bip_L_UpperArm", "J_Bip_L_LowerArm", "J_Bip_L_Hand", "J_Bip_L_UpperLeg", "J_Bip_L_LowerLeg", "J_Bip_L_Foot"},
       {{Role::kLeftEye, "J_Adj_L_FaceEye"}, {Role::kRightEye, "J_Adj_R_FaceEye"}}},
  };
  return presets;
}

std::string WithoutNamespace(const std::string& name) {
  const size_t colon = name.rfind(':');
  return colon == std::string::npos ? name : name.substr(colon + 1);
}

const RigPreset* MatchRigPreset(const std::vector<std::string>& bone_names) {
  std::set<std::string> names;
  for (const std::string& n : bone_names) names.insert(WithoutNamespace(n));
  const RigPreset* best = nullptr;
  for (const RigPreset& preset : RigPresets()) {
    bool all = true;
    for (const char* bone : preset.signature) all = all && names.count(bone) > 0;
    if (all && (best == nullptr || preset.signature.size() > best->signature.size())) best = &preset;
  }
  return best;
}

}  // namespace mimic
