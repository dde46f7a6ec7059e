#include "mimic/rig/bone_map.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "mimic/io/bvh.h"
#include "support/mapping_fixtures.h"

namespace mimic {
namespace {

using mapping_fixtures::NamesOnly;

std::string RoleJoint(const Skeleton& s, const BoneMap& m, Role r) { return m[r] < 0 ? "" : s.names[m[r]]; }

void ExpectRoles(const Skeleton& s, const BoneMap& m, const std::vector<std::pair<Role, std::string>>& want) {
  for (const auto& [role, name] : want) EXPECT_EQ(RoleJoint(s, m, role), name) << RoleName(role);
}

BoneMap Detect(const Skeleton& s) {
  Result<BoneMapDetection> d = DetectBoneMap(s);
  EXPECT_TRUE(d.ok()) << d.status.message;
  return d.value.map;
}

TEST(BoneMap, RoleNamesRoundTrip) {
  for (int r = 0; r < kRoleCount; ++r) {
    Role back;
    ASSERT_TRUE(ParseRole(RoleName(static_cast<Role>(r)), &back)) << r;
    EXPECT_EQ(static_cast<int>(back), r);
  }
  EXPECT_STREQ(RoleName(FingerRole(false, 4, 2)), "right_little_3");
  Role dummy;
  EXPECT_FALSE(ParseRole("elbow", &dummy));
}

TEST(BoneMap, CmuDazFriendly) {
  const std::string path = mapping_fixtures::SharedData("bvh/cmu_14_37_drink_soda.bvh");
  MIMIC_SKIP_IF_MISSING(path);
  Result<BvhClip> clip = ReadBvhFile(path);
  ASSERT_TRUE(clip.ok());
  const Skeleton& s = clip.value.skeleton;
  Result<BoneMapDetection> d = DetectBoneMap(s);
  ASSERT_TRUE(d.ok());
  ExpectRoles(s, d.value.map,
              {{Role::kHips, "hip"},
               {Role::kSpine, "abdomen"},
               {Role::kChest, "chest"},
               {Role::kNeck, "neck"},
               {Role::kHead, "head"},
               {Role::kLeftEye, "leftEye"},
               {Role::kRightEye, "rightEye"},
               {Role::kLeftClavicle, "lCollar"},
               {Role::kLeftUpperArm, "lShldr"},
               {Role::kLeftForearm, "lForeArm"},
               {Role::kLeftHand, "lHand"},
               {Role::kRightHand, "rHand"},
               {Role::kLeftThigh, "lThigh"},
               {Role::kLeftShin, "lShin"},
               {Role::kLeftFoot, "lFoot"},
               {FingerRole(true, 0, 0), "lThumb1"},
               {FingerRole(true, 0, 1), "lThumb2"},
               {FingerRole(true, 2, 0), "lMid1"},
               {FingerRole(false, 4, 1), "rPinky2"}});
  EXPECT_TRUE(d.value.missing_required.empty());
  std::printf("DAZ: %zu roles unmapped (e.g. upper_chest, toes, third phalanges)\n", d.value.unmapped.size());
  for (Role r : d.value.unmapped) EXPECT_EQ(d.value.map[r], -1);
}

TEST(BoneMap, Cmu3dsMaxFriendly) {
  const std::string path = mapping_fixtures::SharedData("bvh/cmu_131_01_start_walk_stop.bvh");
  MIMIC_SKIP_IF_MISSING(path);
  Result<BvhClip> clip = ReadBvhFile(path);
  ASSERT_TRUE(clip.ok());
  const Skeleton& s = clip.value.skeleton;
  const BoneMap m = Detect(s);
  ExpectRoles(s, m,
              {{Role::kHips, "Hips"},
               {Role::kSpine, "lowerback"},
               {Role::kChest, "Chest"},
               {Role::kUpperChest, "Chest2"},
               {Role::kNeck, "lowerneck"},
               {Role::kHead, "Head"},
               {Role::kLeftClavicle, "LeftCollar"},
               {Role::kLeftUpperArm, "LeftShoulder"},
               {Role::kLeftForearm, "LeftElbow"},
               {Role::kLeftHand, "LeftWrist"},
               {Role::kRightUpperArm, "RightShoulder"},
               {Role::kLeftThigh, "LeftHip"},
               {Role::kLeftShin, "LeftKnee"},
               {Role::kLeftFoot, "LeftAnkle"},
               {Role::kLeftToes, "LeftToe"},
               {FingerRole(true, 0, 0), "LThumb"}});
}

TEST(BoneMap, CmuMotionBuilderFriendly) {
  const std::string path = "/usr/share/assimp/models/BVH/01_01.bvh";
  Skeleton s;
  if (mapping_fixtures::FileExists(path)) {
    Result<BvhClip> clip = ReadBvhFile(path);
    ASSERT_TRUE(clip.ok());
    s = clip.value.skeleton;
  } else {
    s = NamesOnly({{"Hips", ""},
                   {"LHipJoint", "Hips"},
                   {"LeftUpLeg", "LHipJoint"},
                   {"LeftLeg", "LeftUpLeg"},
                   {"LeftFoot", "LeftLeg"},
                   {"LeftToeBase", "LeftFoot"},
                   {"LowerBack", "Hips"},
                   {"Spine", "LowerBack"},
                   {"Spine1", "Spine"},
                   {"Neck", "Spine1"},
                   {"Neck1", "Neck"},
                   {"Head", "Neck1"},
                   {"LeftShoulder", "Spine1"},
                   {"LeftArm", "LeftShoulder"},
                   {"LeftForeArm", "LeftArm"},
                   {"LeftHand", "LeftForeArm"},
                   {"LeftFingerBase", "LeftHand"},
                   {"LFingers", "LeftFingerBase"},
                   {"LThumb", "LeftHand"}});
  }
  const BoneMap m = Detect(s);
  ExpectRoles(s, m,
              {{Role::kHips, "Hips"},
               {Role::kSpine, "LowerBack"},
               {Role::kChest, "Spine"},
               {Role::kUpperChest, "Spine1"},
               {Role::kNeck, "Neck"},
               {Role::kHead, "Head"},
               {Role::kLeftClavicle, "LeftShoulder"},
               {Role::kLeftUpperArm, "LeftArm"},
               {Role::kLeftForearm, "LeftForeArm"},
               {Role::kLeftHand, "LeftHand"},
               {Role::kLeftThigh, "LeftUpLeg"},
               {Role::kLeftShin, "LeftLeg"},
               {Role::kLeftFoot, "LeftFoot"},
               {Role::kLeftToes, "LeftToeBase"}});
}

TEST(BoneMap, Mixamo) {
  std::vector<std::pair<std::string, std::string>> n = {{"mixamorig:Hips", ""},
                                                        {"mixamorig:Spine", "mixamorig:Hips"},
                                                        {"mixamorig:Spine1", "mixamorig:Spine"},
                                                        {"mixamorig:Spine2", "mixamorig:Spine1"},
                                                        {"mixamorig:Neck", "mixamorig:Spine2"},
                                                        {"mixamorig:Head", "mixamorig:Neck"},
                                                        {"mixamorig:HeadTop_End", "mixamorig:Head"},
                                                        {"mixamorig:LeftEye", "mixamorig:Head"},
                                                        {"mixamorig:LeftShoulder", "mixamorig:Spine2"},
                                                        {"mixamorig:LeftArm", "mixamorig:LeftShoulder"},
                                                        {"mixamorig:LeftForeArm", "mixamorig:LeftArm"},
                                                        {"mixamorig:LeftHand", "mixamorig:LeftForeArm"},
                                                        {"mixamorig:LeftHandThumb1", "mixamorig:LeftHand"},
                                                        {"mixamorig:LeftHandThumb2", "mixamorig:LeftHandThumb1"},
                                                        {"mixamorig:LeftHandIndex1", "mixamorig:LeftHand"},
                                                        {"mixamorig:LeftHandIndex2", "mixamorig:LeftHandIndex1"},
                                                        {"mixamorig:LeftHandIndex3", "mixamorig:LeftHandIndex2"},
                                                        {"mixamorig:LeftHandIndex4", "mixamorig:LeftHandIndex3"},
                                                        {"mixamorig:RightShoulder", "mixamorig:Spine2"},
                                                        {"mixamorig:RightArm", "mixamorig:RightShoulder"},
                                                        {"mixamorig:RightForeArm", "mixamorig:RightArm"},
                                                        {"mixamorig:RightHand", "mixamorig:RightForeArm"},
                                                        {"mixamorig:LeftUpLeg", "mixamorig:Hips"},
                                                        {"mixamorig:LeftLeg", "mixamorig:LeftUpLeg"},
                                                        {"mixamorig:LeftFoot", "mixamorig:LeftLeg"},
                                                        {"mixamorig:LeftToeBase", "mixamorig:LeftFoot"},
                                                        {"mixamorig:LeftToe_End", "mixamorig:LeftToeBase"}};
  const Skeleton s = NamesOnly(n);
  const BoneMap m = Detect(s);
  ExpectRoles(s, m,
              {{Role::kHips, "mixamorig:Hips"},
               {Role::kSpine, "mixamorig:Spine"},
               {Role::kChest, "mixamorig:Spine1"},
               {Role::kUpperChest, "mixamorig:Spine2"},
               {Role::kNeck, "mixamorig:Neck"},
               {Role::kHead, "mixamorig:Head"},
               {Role::kLeftEye, "mixamorig:LeftEye"},
               {Role::kLeftClavicle, "mixamorig:LeftShoulder"},
               {Role::kLeftUpperArm, "mixamorig:LeftArm"},
               {Role::kLeftForearm, "mixamorig:LeftForeArm"},
               {Role::kLeftHand, "mixamorig:LeftHand"},
               {Role::kRightHand, "mixamorig:RightHand"},
               {Role::kLeftThigh, "mixamorig:LeftUpLeg"},
               {Role::kLeftShin, "mixamorig:LeftLeg"},
               {Role::kLeftFoot, "mixamorig:LeftFoot"},
               {Role::kLeftToes, "mixamorig:LeftToeBase"},
               {FingerRole(true, 0, 1), "mixamorig:LeftHandThumb2"},
               {FingerRole(true, 1, 2), "mixamorig:LeftHandIndex3"}});
}

TEST(BoneMap, RigifyMetarigAndDef) {
  const Skeleton meta = NamesOnly({{"spine", ""},
                                   {"spine.001", "spine"},
                                   {"spine.002", "spine.001"},
                                   {"spine.003", "spine.002"},
                                   {"spine.004", "spine.003"},
                                   {"spine.005", "spine.004"},
                                   {"spine.006", "spine.005"},
                                   {"eye.L", "spine.006"},
                                   {"shoulder.L", "spine.003"},
                                   {"upper_arm.L", "shoulder.L"},
                                   {"forearm.L", "upper_arm.L"},
                                   {"hand.L", "forearm.L"},
                                   {"palm.01.L", "hand.L"},
                                   {"f_index.01.L", "palm.01.L"},
                                   {"f_index.02.L", "f_index.01.L"},
                                   {"thumb.01.L", "palm.01.L"},
                                   {"thigh.L", "spine"},
                                   {"shin.L", "thigh.L"},
                                   {"foot.L", "shin.L"},
                                   {"toe.L", "foot.L"},
                                   {"heel.02.L", "foot.L"}});
  BoneMap m = Detect(meta);
  ExpectRoles(meta, m,
              {{Role::kHips, "spine"},
               {Role::kSpine, "spine.001"},
               {Role::kChest, "spine.002"},
               {Role::kUpperChest, "spine.003"},
               {Role::kNeck, "spine.004"},
               {Role::kHead, "spine.006"},
               {Role::kLeftEye, "eye.L"},
               {Role::kLeftClavicle, "shoulder.L"},
               {Role::kLeftUpperArm, "upper_arm.L"},
               {Role::kLeftForearm, "forearm.L"},
               {Role::kLeftHand, "hand.L"},
               {Role::kLeftThigh, "thigh.L"},
               {Role::kLeftShin, "shin.L"},
               {Role::kLeftFoot, "foot.L"},
               {Role::kLeftToes, "toe.L"},
               {FingerRole(true, 1, 1), "f_index.02.L"},
               {FingerRole(true, 0, 0), "thumb.01.L"}});
  const Skeleton def = NamesOnly({{"root", ""},
                                  {"DEF-spine", "root"},
                                  {"DEF-spine.001", "DEF-spine"},
                                  {"DEF-spine.002", "DEF-spine.001"},
                                  {"DEF-spine.003", "DEF-spine.002"},
                                  {"DEF-spine.004", "DEF-spine.003"},
                                  {"DEF-spine.005", "DEF-spine.004"},
                                  {"DEF-spine.006", "DEF-spine.005"},
                                  {"DEF-shoulder.L", "DEF-spine.003"},
                                  {"DEF-upper_arm.L", "DEF-shoulder.L"},
                                  {"DEF-upper_arm.L.001", "DEF-upper_arm.L"},
                                  {"DEF-forearm.L", "DEF-upper_arm.L.001"},
                                  {"DEF-forearm.L.001", "DEF-forearm.L"},
                                  {"DEF-hand.L", "DEF-forearm.L.001"},
                                  {"DEF-thigh.L", "DEF-spine"},
                                  {"DEF-thigh.L.001", "DEF-thigh.L"},
                                  {"DEF-shin.L", "DEF-thigh.L.001"},
                                  {"DEF-shin.L.001", "DEF-shin.L"},
                                  {"DEF-foot.L", "DEF-shin.L.001"},
                                  {"DEF-toe.L", "DEF-foot.L"},
                                  {"ORG-hand.L", "root"},
                                  {"hand_ik.L", "root"}});
  m = Detect(def);
  ExpectRoles(def, m,
              {{Role::kHips, "DEF-spine"},
               {Role::kHead, "DEF-spine.006"},
               {Role::kNeck, "DEF-spine.004"},
               {Role::kLeftUpperArm, "DEF-upper_arm.L"},
               {Role::kLeftForearm, "DEF-forearm.L"},
               {Role::kLeftHand, "DEF-hand.L"},
               {Role::kLeftClavicle, "DEF-shoulder.L"},
               {Role::kLeftThigh, "DEF-thigh.L"},
               {Role::kLeftShin, "DEF-shin.L"},
               {Role::kLeftFoot, "DEF-foot.L"}});
}

TEST(BoneMap, RigifyOriginalBonesAlone) {
  // What Mimic maps a generated Rigify rig onto: its ORG- bones (the metarig's, renamed) in the
  // metarig's hierarchy. Mixed with other bones, ORG- bones stay excluded (test above).
  const Skeleton org = NamesOnly({{"ORG-spine", ""},
                                  {"ORG-spine.001", "ORG-spine"},
                                  {"ORG-spine.002", "ORG-spine.001"},
                                  {"ORG-spine.003", "ORG-spine.002"},
                                  {"ORG-spine.004", "ORG-spine.003"},
                                  {"ORG-spine.005", "ORG-spine.004"},
                                  {"ORG-spine.006", "ORG-spine.005"},
                                  {"ORG-shoulder.L", "ORG-spine.003"},
                                  {"ORG-upper_arm.L", "ORG-shoulder.L"},
                                  {"ORG-forearm.L", "ORG-upper_arm.L"},
                                  {"ORG-hand.L", "ORG-forearm.L"},
                                  {"ORG-thigh.L", "ORG-spine"},
                                  {"ORG-shin.L", "ORG-thigh.L"},
                                  {"ORG-foot.L", "ORG-shin.L"},
                                  {"ORG-toe.L", "ORG-foot.L"},
                                  {"ORG-heel.02.L", "ORG-foot.L"}});
  const BoneMap m = Detect(org);
  ExpectRoles(org, m,
              {{Role::kHips, "ORG-spine"},
               {Role::kSpine, "ORG-spine.001"},
               {Role::kHead, "ORG-spine.006"},
               {Role::kNeck, "ORG-spine.004"},
               {Role::kLeftClavicle, "ORG-shoulder.L"},
               {Role::kLeftUpperArm, "ORG-upper_arm.L"},
               {Role::kLeftForearm, "ORG-forearm.L"},
               {Role::kLeftHand, "ORG-hand.L"},
               {Role::kLeftThigh, "ORG-thigh.L"},
               {Role::kLeftShin, "ORG-shin.L"},
               {Role::kLeftFoot, "ORG-foot.L"},
               {Role::kLeftToes, "ORG-toe.L"}});
}

TEST(BoneMap, UnrealMannequinAndMakeHuman) {
  const Skeleton ue = NamesOnly({{"root", ""},
                                 {"pelvis", "root"},
                                 {"spine_01", "pelvis"},
                                 {"spine_02", "spine_01"},
                                 {"spine_03", "spine_02"},
                                 {"neck_01", "spine_03"},
                                 {"head", "neck_01"},
                                 {"clavicle_l", "spine_03"},
                                 {"upperarm_l", "clavicle_l"},
                                 {"lowerarm_l", "upperarm_l"},
                                 {"hand_l", "lowerarm_l"},
                                 {"index_01_l", "hand_l"},
                                 {"lowerarm_twist_01_l", "lowerarm_l"},
                                 {"upperarm_twist_01_l", "upperarm_l"},
                                 {"thigh_l", "pelvis"},
                                 {"calf_l", "thigh_l"},
                                 {"calf_twist_01_l", "calf_l"},
                                 {"foot_l", "calf_l"},
                                 {"ball_l", "foot_l"},
                                 {"ik_foot_root", "root"},
                                 {"ik_foot_l", "ik_foot_root"}});
  const BoneMap m = Detect(ue);
  ExpectRoles(ue, m,
              {{Role::kHips, "pelvis"},
               {Role::kSpine, "spine_01"},
               {Role::kChest, "spine_02"},
               {Role::kUpperChest, "spine_03"},
               {Role::kNeck, "neck_01"},
               {Role::kHead, "head"},
               {Role::kLeftClavicle, "clavicle_l"},
               {Role::kLeftUpperArm, "upperarm_l"},
               {Role::kLeftForearm, "lowerarm_l"},
               {Role::kLeftHand, "hand_l"},
               {Role::kLeftThigh, "thigh_l"},
               {Role::kLeftShin, "calf_l"},
               {Role::kLeftFoot, "foot_l"},
               {Role::kLeftToes, "ball_l"},
               {FingerRole(true, 1, 0), "index_01_l"}});
  const Skeleton mh = NamesOnly({{"root", ""},
                                 {"spine05", "root"},
                                 {"spine04", "spine05"},
                                 {"spine03", "spine04"},
                                 {"neck01", "spine03"},
                                 {"head", "neck01"},
                                 {"clavicle.L", "spine03"},
                                 {"shoulder01.L", "clavicle.L"},
                                 {"upperarm01.L", "shoulder01.L"},
                                 {"upperarm02.L", "upperarm01.L"},
                                 {"lowerarm01.L", "upperarm02.L"},
                                 {"lowerarm02.L", "lowerarm01.L"},
                                 {"wrist.L", "lowerarm02.L"},
                                 {"finger1-1.L", "wrist.L"},
                                 {"finger2-1.L", "wrist.L"},
                                 {"finger2-2.L", "finger2-1.L"},
                                 {"pelvis.L", "root"},
                                 {"upperleg01.L", "pelvis.L"},
                                 {"upperleg02.L", "upperleg01.L"},
                                 {"lowerleg01.L", "upperleg02.L"},
                                 {"lowerleg02.L", "lowerleg01.L"},
                                 {"foot.L", "lowerleg02.L"},
                                 {"toe1-1.L", "foot.L"}});
  const BoneMap h = Detect(mh);
  ExpectRoles(mh, h,
              {{Role::kHips, "root"},
               {Role::kHead, "head"},
               {Role::kNeck, "neck01"},
               {Role::kSpine, "spine05"},
               {Role::kLeftClavicle, "clavicle.L"},
               {Role::kLeftUpperArm, "upperarm01.L"},
               {Role::kLeftForearm, "lowerarm01.L"},
               {Role::kLeftHand, "wrist.L"},
               {Role::kLeftThigh, "upperleg01.L"},
               {Role::kLeftShin, "lowerleg01.L"},
               {Role::kLeftFoot, "foot.L"},
               {FingerRole(true, 0, 0), "finger1-1.L"},
               {FingerRole(true, 1, 1), "finger2-2.L"}});
  // Rokoko / Boxing_Toes-like names with a "Collar": LeftShoulder is then the upper arm.
  const Skeleton rk = NamesOnly({{"Hips", ""},
                                 {"Ab", "Hips"},
                                 {"Chest", "Ab"},
                                 {"Neck", "Chest"},
                                 {"Head", "Neck"},
                                 {"LeftCollar", "Chest"},
                                 {"LeftShoulder", "LeftCollar"},
                                 {"LeftElbow", "LeftShoulder"},
                                 {"LeftWrist", "LeftElbow"},
                                 {"LeftHip", "Hips"},
                                 {"LeftKnee", "LeftHip"},
                                 {"LeftAnkle", "LeftKnee"},
                                 {"LeftToes", "LeftAnkle"}});
  const BoneMap b = Detect(rk);
  ExpectRoles(rk, b,
              {{Role::kLeftClavicle, "LeftCollar"},
               {Role::kLeftUpperArm, "LeftShoulder"},
               {Role::kLeftForearm, "LeftElbow"},
               {Role::kLeftHand, "LeftWrist"},
               {Role::kSpine, "Ab"},
               {Role::kChest, "Chest"},
               {Role::kLeftThigh, "LeftHip"},
               {Role::kLeftToes, "LeftToes"}});
}

TEST(BoneMap, OverridesAndReporting) {
  const Skeleton s = NamesOnly({{"Hips", ""}, {"Spine", "Hips"}, {"Head", "Spine"}, {"Thing", "Spine"}});
  Result<BoneMapDetection> d = DetectBoneMap(s, {{"neck", "Thing"}, {"spine", ""}});
  ASSERT_TRUE(d.ok()) << d.status.message;
  EXPECT_EQ(d.value.map[Role::kNeck], 3);
  EXPECT_EQ(d.value.map[Role::kSpine], -1);
  EXPECT_FALSE(d.value.missing_required.empty());  // no arms or legs: reported, not guessed
  bool spine_reported = false;
  for (Role r : d.value.missing_required) spine_reported |= r == Role::kSpine;
  EXPECT_TRUE(spine_reported);
  Result<BoneMapDetection> bad_role = DetectBoneMap(s, {{"elbow", "Thing"}});
  EXPECT_EQ(bad_role.status.code, StatusCode::kNotFound);
  EXPECT_NE(bad_role.status.message.find("elbow"), std::string::npos);
  Result<BoneMapDetection> bad_joint = DetectBoneMap(s, {{"neck", "Nope"}});
  EXPECT_EQ(bad_joint.status.code, StatusCode::kNotFound);
  EXPECT_NE(bad_joint.status.message.find("Nope"), std::string::npos);
  Skeleton broken = s;
  broken.parents[2] = 5;
  EXPECT_FALSE(DetectBoneMap(broken).ok());
}

TEST(BoneMap, ValidatePairAndChains) {
  const Skeleton s = NamesOnly({{"Hips", ""},
                                {"Spine", "Hips"},
                                {"Head", "Spine"},
                                {"LeftArm", "Spine"},
                                {"LeftForeArm", "LeftArm"},
                                {"LeftHand", "LeftForeArm"},
                                {"Extra", "Hips"}});
  BoneMap m = Detect(s);
  EXPECT_TRUE(m.Validate(s).ok());
  BoneMap dup = m;
  dup[Role::kNeck] = m[Role::kHead];
  EXPECT_FALSE(dup.Validate(s).ok());
  BoneMap out_of_range = m;
  out_of_range[Role::kNeck] = 99;
  EXPECT_FALSE(out_of_range.Validate(s).ok());
  Result<std::vector<int>> pairs = PairJoints(s, m, s, m);
  ASSERT_TRUE(pairs.ok());
  for (int j = 0; j < s.num_joints(); ++j) EXPECT_EQ(pairs.value[j], j) << s.names[j];  // "Extra" by name
  EXPECT_FALSE(PairJoints(s, dup, s, m).ok());
  Result<ChainDecomposition> c = DecomposeChains(s, m);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c.value.chain_of_joint[5], static_cast<int>(ChainKind::kLeftArm));
  EXPECT_EQ(c.value.chain_of_joint[6], static_cast<int>(ChainKind::kRoot));
  EXPECT_EQ(c.value.chain_of_joint[2], static_cast<int>(ChainKind::kNeckHead));
  size_t total = 0;
  for (const auto& j : c.value.joints) total += j.size();
  EXPECT_EQ(total, static_cast<size_t>(s.num_joints()));
  EXPECT_FALSE(DecomposeChains(s, out_of_range).ok());
}

}  // namespace
}  // namespace mimic
