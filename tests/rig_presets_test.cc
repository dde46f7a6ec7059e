// Each known rig built from its real bone names and hierarchy: the preset it matches and the
// bone every role lands on, both sides.
#include "mimic/rig/rig_presets.h"

#include <gtest/gtest.h>

#include <cctype>
#include <functional>
#include <set>

#include "mimic/io/bvh.h"
#include "mimic/rig/bone_map.h"
#include "support/mapping_fixtures.h"

namespace mimic {
namespace {

using NameParent = std::vector<std::pair<std::string, std::string>>;
using Mirror = std::function<std::string(const std::string&)>;
using RoleBones = std::vector<std::pair<Role, std::string>>;

// A chain of bones, each the parent of the next, the first hanging from `parent`.
NameParent Chain(const std::vector<std::string>& names, const std::string& parent) {
  NameParent out;
  std::string p = parent;
  for (const std::string& n : names) {
    out.push_back({n, p});
    p = n;
  }
  return out;
}

void Append(NameParent* to, const NameParent& more) { to->insert(to->end(), more.begin(), more.end()); }

bool Contains(const std::string& s, std::initializer_list<const char*> words) {
  for (const char* w : words) {
    if (s.find(w) != std::string::npos) return true;
  }
  return false;
}

// Rest offsets a rig of this shape plausibly has (metres, parent frame = model axes, Z up,
// +X the character's left): trunk bones up, arms out to the side, legs down, toes forward.
Eigen::Vector3d PlausibleOffset(const std::string& name, int side, bool root) {
  if (root) return Eigen::Vector3d(0.0, 0.0, 0.0);
  const double x = side == 0 ? 1.0 : side == 1 ? -1.0 : 0.0;
  std::string low;
  for (char c : name) low.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  if (Contains(low, {"toe", "ball", "heel"})) return Eigen::Vector3d(0.0, -0.12, -0.06);
  if (side >= 0 && Contains(low, {"thigh", "upleg", "upperleg", "leg", "calf", "shin", "knee", "ankle", "foot"})) {
    return Eigen::Vector3d(0.0, 0.0, -0.42);
  }
  if (side >= 0 && Contains(low, {"hip", "pelvis", "buttock"})) return Eigen::Vector3d(0.09 * x, 0.0, -0.05);
  if (side >= 0) return Eigen::Vector3d(0.12 * x, 0.0, 0.0);
  if (Contains(low, {"pelvis", "hip"})) return Eigen::Vector3d(0.0, 0.0, 0.98);
  return Eigen::Vector3d(0.0, 0.0, 0.11);
}

// The rig: centre bones, left bones, and the right bones mirrored from the left (names through
// `mirror`, parents too when the parent is a left bone). Parents come before children.
struct Rig {
  Skeleton skeleton;
  std::set<std::string> left;
  Mirror mirror;
};

Rig BuildRig(const NameParent& centre, const NameParent& left, const Mirror& mirror) {
  Rig rig;
  rig.mirror = mirror;
  for (const auto& [name, parent] : left) rig.left.insert(name);
  auto add = [&](const std::string& name, const std::string& parent, int side) {
    const int p = parent.empty() ? -1 : rig.skeleton.Find(parent);
    ASSERT_TRUE(parent.empty() || p >= 0) << name << " <- " << parent;
    rig.skeleton.AddJoint(name, p, PlausibleOffset(name, side, parent.empty()));
  };
  for (const auto& [name, parent] : centre) add(name, parent, -1);
  for (const auto& [name, parent] : left) add(name, parent, 0);
  for (const auto& [name, parent] : left) add(mirror(name), rig.left.count(parent) ? mirror(parent) : parent, 1);
  return rig;
}

Role RightOf(Role left) {
  const int r = static_cast<int>(left);
  if (left == Role::kLeftEye) return Role::kRightEye;
  if (r >= static_cast<int>(Role::kLeftThumb1)) return static_cast<Role>(r + 15);
  return static_cast<Role>(r + 4);  // clavicle..hand, thigh..toes
}

bool IsLeftRole(Role r) {
  const std::string n = RoleName(r);
  return n.compare(0, 5, "left_") == 0;
}

std::string Prefixed(const std::string& ns, const std::string& n) { return ns + n; }

// Asserts the preset and every listed role (left roles also mirrored to the right).
void ExpectRig(const Rig& rig, const char* preset, const RoleBones& want, const std::string& ns = "") {
  Result<BoneMapDetection> d = DetectBoneMap(rig.skeleton);
  ASSERT_TRUE(d.ok()) << d.status.message;
  EXPECT_EQ(d.value.preset, preset);
  const RigPreset* matched = MatchRigPreset(rig.skeleton.names);
  ASSERT_NE(matched, nullptr);
  EXPECT_STREQ(matched->id, preset);
  EXPECT_EQ(d.value.preset_label, matched->label);
  for (Role r : d.value.missing_required) ADD_FAILURE() << "required role missing: " << RoleName(r);
  const Skeleton& s = rig.skeleton;
  auto bone = [&](Role r) { return d.value.map[r] < 0 ? std::string("(none)") : s.names[d.value.map[r]]; };
  for (const auto& [role, name] : want) {
    EXPECT_EQ(bone(role), Prefixed(ns, name)) << RoleName(role);
    if (IsLeftRole(role)) {
      EXPECT_EQ(bone(RightOf(role)), Prefixed(ns, rig.mirror(name))) << RoleName(RightOf(role));
    }
  }
}

// Roles every test checks when the rig has them; the rest are rig-specific.
constexpr Role kHips = Role::kHips, kSpine = Role::kSpine, kChest = Role::kChest, kUpper = Role::kUpperChest,
               kNeck = Role::kNeck, kHead = Role::kHead, kEye = Role::kLeftEye, kClav = Role::kLeftClavicle,
               kArm = Role::kLeftUpperArm, kFore = Role::kLeftForearm, kHand = Role::kLeftHand,
               kThigh = Role::kLeftThigh, kShin = Role::kLeftShin, kFoot = Role::kLeftFoot, kToes = Role::kLeftToes;
Role F(int finger, int phalanx) { return FingerRole(true, finger, phalanx); }

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t k = s.find(from);
  if (k != std::string::npos) s.replace(k, from.size(), to);
  return s;
}
std::string ReplaceSuffix(const std::string& s, const std::string& from, const std::string& to) {
  if (s.size() >= from.size() && s.compare(s.size() - from.size(), from.size(), from) == 0) {
    return s.substr(0, s.size() - from.size()) + to;
  }
  return s;
}
// "Left..." -> "Right...", "left..." -> "right...", else a leading l/L -> r/R.
std::string MirrorPrefix(const std::string& s) {
  if (s.compare(0, 4, "Left") == 0) return "Right" + s.substr(4);
  if (s.compare(0, 4, "left") == 0) return "right" + s.substr(4);
  if (!s.empty() && s[0] == 'L') return "R" + s.substr(1);
  if (!s.empty() && s[0] == 'l') return "r" + s.substr(1);
  return s;
}

// ---------------------------------------------------------------------------------- Mixamo

Rig Mixamo(const std::string& ns) {
  auto p = [&](const std::string& n) { return n.empty() ? n : ns + n; };
  NameParent centre = {{"Hips", ""}};
  Append(&centre, Chain({"Spine", "Spine1", "Spine2", "Neck", "Head", "HeadTop_End"}, "Hips"));
  NameParent left = {{"LeftEye", "Head"}};
  Append(&left, Chain({"LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand"}, "Spine2"));
  for (const char* f : {"Thumb", "Index", "Middle", "Ring", "Pinky"}) {
    std::vector<std::string> chain;
    for (int k = 1; k <= 4; ++k) chain.push_back(std::string("LeftHand") + f + std::to_string(k));
    Append(&left, Chain(chain, "LeftHand"));
  }
  Append(&left, Chain({"LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "LeftToe_End"}, "Hips"));
  for (auto* list : {&centre, &left}) {
    for (auto& [n, parent] : *list) n = p(n), parent = p(parent);
  }
  return BuildRig(centre, left, [](const std::string& n) { return Replace(n, "Left", "Right"); });
}

TEST(RigPresets, MixamoWithEachPrefix) {
  const RoleBones want = {{kHips, "Hips"},
                          {kSpine, "Spine"},
                          {kChest, "Spine1"},
                          {kUpper, "Spine2"},
                          {kNeck, "Neck"},
                          {kHead, "Head"},
                          {kEye, "LeftEye"},
                          {kClav, "LeftShoulder"},
                          {kArm, "LeftArm"},
                          {kFore, "LeftForeArm"},
                          {kHand, "LeftHand"},
                          {kThigh, "LeftUpLeg"},
                          {kShin, "LeftLeg"},
                          {kFoot, "LeftFoot"},
                          {kToes, "LeftToeBase"},
                          {F(0, 0), "LeftHandThumb1"},
                          {F(1, 2), "LeftHandIndex3"},
                          {F(4, 0), "LeftHandPinky1"}};
  for (const std::string ns : {"mixamorig:", "mixamorig1:", ""}) {
    SCOPED_TRACE("namespace '" + ns + "'");
    ExpectRig(Mixamo(ns), "mixamo", want, ns);
  }
}

// ---------------------------------------------------------------------------------- Rigify

std::string MirrorDotL(const std::string& n) { return Replace(n, ".L", ".R"); }

TEST(RigPresets, RigifyMetarig) {
  NameParent centre =
      Chain({"spine", "spine.001", "spine.002", "spine.003", "spine.004", "spine.005", "spine.006"}, "");
  Append(&centre, {{"face", "spine.006"},
                   {"nose", "face"},
                   {"nose.001", "nose"},
                   {"jaw", "face"},
                   {"chin", "jaw"},
                   {"teeth.T", "face"},
                   {"teeth.B", "face"},
                   {"tongue", "face"},
                   {"tongue.001", "tongue"}});
  NameParent left = Chain({"shoulder.L", "upper_arm.L", "forearm.L", "hand.L"}, "spine.003");
  Append(&left, {{"breast.L", "spine.003"}, {"pelvis.L", "spine"}});
  const char* palms[] = {"palm.01.L", "palm.02.L", "palm.03.L", "palm.04.L"};
  const char* fingers[] = {"f_index", "f_middle", "f_ring", "f_pinky"};
  for (int i = 0; i < 4; ++i) {
    left.push_back({palms[i], "hand.L"});
    Append(&left, Chain({std::string(fingers[i]) + ".01.L", std::string(fingers[i]) + ".02.L",
                         std::string(fingers[i]) + ".03.L"},
                        palms[i]));
  }
  Append(&left, Chain({"thumb.01.L", "thumb.02.L", "thumb.03.L"}, "palm.01.L"));
  Append(&left, Chain({"thigh.L", "shin.L", "foot.L", "toe.L"}, "spine"));
  Append(&left, {{"heel.02.L", "foot.L"},
                 {"eye.L", "face"},
                 {"ear.L", "face"},
                 {"lid.T.L", "face"},
                 {"brow.B.L", "face"},
                 {"forehead.L", "face"},
                 {"temple.L", "face"},
                 {"cheek.T.L", "face"},
                 {"lip.T.L", "face"}});
  const Rig rig = BuildRig(centre, left, MirrorDotL);
  ExpectRig(rig, "rigify_metarig",
            {{kHips, "spine"},
             {kSpine, "spine.001"},
             {kChest, "spine.002"},
             {kUpper, "spine.003"},
             {kNeck, "spine.004"},
             {kHead, "spine.006"},
             {kEye, "eye.L"},
             {kClav, "shoulder.L"},
             {kArm, "upper_arm.L"},
             {kFore, "forearm.L"},
             {kHand, "hand.L"},
             {kThigh, "thigh.L"},
             {kShin, "shin.L"},
             {kFoot, "foot.L"},
             {kToes, "toe.L"},
             {F(0, 0), "thumb.01.L"},
             {F(1, 1), "f_index.02.L"},
             {F(2, 2), "f_middle.03.L"},
             {F(4, 0), "f_pinky.01.L"}});
}

TEST(RigPresets, RigifyGeneratedRig) {
  NameParent centre = {{"root", ""},      {"MCH-torso.parent", "root"}, {"torso", "MCH-torso.parent"},
                       {"hips", "torso"}, {"chest", "torso"},           {"neck", "chest"},
                       {"head", "neck"},  {"tweak_spine", "hips"},      {"tweak_spine.001", "torso"}};
  Append(&centre, Chain({"ORG-spine", "ORG-spine.001", "ORG-spine.002", "ORG-spine.003", "ORG-spine.004",
                         "ORG-spine.005", "ORG-spine.006"},
                        "tweak_spine"));
  Append(&centre, Chain({"DEF-spine", "DEF-spine.001", "DEF-spine.002", "DEF-spine.003", "DEF-spine.004",
                         "DEF-spine.005", "DEF-spine.006"},
                        "root"));
  Append(&centre, {{"ORG-face", "ORG-spine.006"}, {"eyes", "head"}, {"jaw_master", "head"}});
  NameParent left = {{"DEF-pelvis.L", "DEF-spine"}, {"DEF-breast.L", "DEF-spine.003"}};
  Append(&left, Chain({"DEF-shoulder.L", "DEF-upper_arm.L", "DEF-upper_arm.L.001", "DEF-forearm.L", "DEF-forearm.L.001",
                       "DEF-hand.L"},
                      "DEF-spine.003"));
  Append(&left, Chain({"DEF-palm.01.L", "DEF-f_index.01.L", "DEF-f_index.02.L", "DEF-f_index.03.L"}, "DEF-hand.L"));
  Append(&left, Chain({"DEF-thumb.01.L", "DEF-thumb.02.L", "DEF-thumb.03.L"}, "DEF-palm.01.L"));
  Append(&left, Chain({"DEF-thigh.L", "DEF-thigh.L.001", "DEF-shin.L", "DEF-shin.L.001", "DEF-foot.L", "DEF-toe.L"},
                      "DEF-spine"));
  Append(&left, Chain({"ORG-shoulder.L", "ORG-upper_arm.L", "ORG-forearm.L", "ORG-hand.L"}, "ORG-spine.003"));
  Append(&left, Chain({"ORG-thigh.L", "ORG-shin.L", "ORG-foot.L", "ORG-toe.L"}, "ORG-spine"));
  Append(&left, {{"ORG-heel.02.L", "ORG-foot.L"},
                 {"ORG-eye.L", "ORG-face"},
                 {"MCH-eye.L", "ORG-face"},
                 {"eye.L", "eyes"},
                 {"shoulder.L", "chest"},
                 {"MCH-upper_arm_parent.L", "root"}});
  Append(&left, Chain({"upper_arm_fk.L", "forearm_fk.L", "hand_fk.L"}, "MCH-upper_arm_parent.L"));
  Append(&left, {{"upper_arm_ik.L", "MCH-upper_arm_parent.L"},
                 {"MCH-forearm_ik.L", "upper_arm_ik.L"},
                 {"hand_ik.L", "root"},
                 {"upper_arm_tweak.L", "ORG-shoulder.L"},
                 {"MCH-thigh_parent.L", "root"}});
  Append(&left, Chain({"thigh_fk.L", "shin_fk.L", "foot_fk.L"}, "MCH-thigh_parent.L"));
  Append(&left, {{"foot_ik.L", "root"},
                 {"foot_heel_ik.L", "foot_ik.L"},
                 {"toe.L", "foot_heel_ik.L"},
                 {"thigh_ik.L", "MCH-thigh_parent.L"}});
  const Rig rig = BuildRig(centre, left, MirrorDotL);
  ExpectRig(rig, "rigify",
            {{kHips, "DEF-spine"},
             {kSpine, "DEF-spine.001"},
             {kChest, "DEF-spine.002"},
             {kUpper, "DEF-spine.003"},
             {kNeck, "DEF-spine.004"},
             {kHead, "DEF-spine.006"},
             {kClav, "DEF-shoulder.L"},
             {kArm, "DEF-upper_arm.L"},
             {kFore, "DEF-forearm.L"},
             {kHand, "DEF-hand.L"},
             {kThigh, "DEF-thigh.L"},
             {kShin, "DEF-shin.L"},
             {kFoot, "DEF-foot.L"},
             {kToes, "DEF-toe.L"},
             {F(1, 0), "DEF-f_index.01.L"},
             {F(0, 2), "DEF-thumb.03.L"}});
}

// ---------------------------------------------------------------------------------- Unreal

std::string MirrorSuffixL(const std::string& n) { return ReplaceSuffix(n, "_l", "_r"); }

NameParent UnrealFingers(bool metacarpals) {
  NameParent out;
  for (const char* f : {"index", "middle", "ring", "pinky"}) {
    const std::string base = f;
    std::string parent = "hand_l";
    if (metacarpals) {
      out.push_back({base + "_metacarpal_l", "hand_l"});
      parent = base + "_metacarpal_l";
    }
    Append(&out, Chain({base + "_01_l", base + "_02_l", base + "_03_l"}, parent));
  }
  Append(&out, Chain({"thumb_01_l", "thumb_02_l", "thumb_03_l"}, "hand_l"));
  return out;
}

const RoleBones kUnrealLimbs = {{kHead, "head"},         {kClav, "clavicle_l"},   {kArm, "upperarm_l"},
                                {kFore, "lowerarm_l"},   {kHand, "hand_l"},       {kThigh, "thigh_l"},
                                {kShin, "calf_l"},       {kFoot, "foot_l"},       {kToes, "ball_l"},
                                {F(0, 0), "thumb_01_l"}, {F(1, 0), "index_01_l"}, {F(2, 2), "middle_03_l"},
                                {F(4, 1), "pinky_02_l"}};

RoleBones With(RoleBones a, const RoleBones& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

TEST(RigPresets, UnrealMannequinUe4) {
  NameParent centre = Chain({"root", "pelvis", "spine_01", "spine_02", "spine_03", "neck_01", "head"}, "");
  Append(&centre, {{"ik_foot_root", "root"}, {"ik_hand_root", "root"}, {"ik_hand_gun", "ik_hand_root"}});
  NameParent left = Chain({"clavicle_l", "upperarm_l", "lowerarm_l", "hand_l"}, "spine_03");
  Append(&left, UnrealFingers(false));
  Append(&left, {{"lowerarm_twist_01_l", "lowerarm_l"}, {"upperarm_twist_01_l", "upperarm_l"}});
  Append(&left, Chain({"thigh_l", "calf_l", "foot_l", "ball_l"}, "pelvis"));
  Append(&left, {{"calf_twist_01_l", "calf_l"},
                 {"thigh_twist_01_l", "thigh_l"},
                 {"ik_foot_l", "ik_foot_root"},
                 {"ik_hand_l", "ik_hand_gun"}});
  ExpectRig(
      BuildRig(centre, left, MirrorSuffixL), "unreal_ue4",
      With({{kHips, "pelvis"}, {kSpine, "spine_01"}, {kChest, "spine_02"}, {kUpper, "spine_03"}, {kNeck, "neck_01"}},
           kUnrealLimbs));
}

TEST(RigPresets, UnrealMannequinUe5) {
  NameParent centre = Chain(
      {"root", "pelvis", "spine_01", "spine_02", "spine_03", "spine_04", "spine_05", "neck_01", "neck_02", "head"}, "");
  Append(&centre, {{"ik_foot_root", "root"},
                   {"ik_hand_root", "root"},
                   {"ik_hand_gun", "ik_hand_root"},
                   {"interaction", "root"},
                   {"center_of_mass", "root"}});
  NameParent left = Chain({"clavicle_l", "upperarm_l", "lowerarm_l", "hand_l"}, "spine_05");
  Append(&left, UnrealFingers(true));
  Append(&left, {{"weapon_l", "hand_l"},
                 {"lowerarm_twist_01_l", "lowerarm_l"},
                 {"lowerarm_twist_02_l", "lowerarm_l"},
                 {"upperarm_twist_01_l", "upperarm_l"},
                 {"upperarm_twist_02_l", "upperarm_l"},
                 {"clavicle_out_l", "clavicle_l"},
                 {"clavicle_scap_l", "clavicle_l"},
                 {"clavicle_pec_l", "spine_05"},
                 {"upperarm_correctiveRoot_l", "upperarm_l"},
                 {"upperarm_bck_l", "upperarm_correctiveRoot_l"},
                 {"upperarm_fwd_l", "upperarm_correctiveRoot_l"},
                 {"lowerarm_correctiveRoot_l", "lowerarm_l"},
                 {"lowerarm_in_l", "lowerarm_correctiveRoot_l"},
                 {"wrist_inner_l", "lowerarm_correctiveRoot_l"},
                 {"wrist_outer_l", "lowerarm_correctiveRoot_l"}});
  Append(&left, Chain({"thigh_l", "calf_l", "foot_l", "ball_l"}, "pelvis"));
  Append(&left, {{"calf_twist_01_l", "calf_l"},
                 {"calf_twist_02_l", "calf_l"},
                 {"thigh_twist_01_l", "thigh_l"},
                 {"thigh_twist_02_l", "thigh_l"},
                 {"thigh_correctiveRoot_l", "thigh_l"},
                 {"thigh_bck_l", "thigh_correctiveRoot_l"},
                 {"calf_correctiveRoot_l", "calf_l"},
                 {"calf_knee_l", "calf_correctiveRoot_l"},
                 {"ankle_bck_l", "foot_l"},
                 {"ankle_fwd_l", "foot_l"},
                 {"ik_foot_l", "ik_foot_root"},
                 {"ik_hand_l", "ik_hand_gun"}});
  // Five spine bones onto three roles: bottom, middle, and the one the clavicles hang from.
  ExpectRig(
      BuildRig(centre, left, MirrorSuffixL), "unreal_ue5",
      With({{kHips, "pelvis"}, {kSpine, "spine_01"}, {kChest, "spine_03"}, {kUpper, "spine_05"}, {kNeck, "neck_01"}},
           kUnrealLimbs));
}

// ---------------------------------------------------------------------------------- MakeHuman / MPFB

TEST(RigPresets, MakeHumanDefault) {
  NameParent centre =
      Chain({"root", "spine05", "spine04", "spine03", "spine02", "spine01", "neck01", "neck02", "neck03", "head"}, "");
  Append(&centre, {{"jaw", "head"}, {"tongue00", "jaw"}, {"special04", "head"}});
  NameParent left = {{"eye.L", "head"}, {"breast.L", "spine02"}};
  Append(&left, Chain({"clavicle.L", "shoulder01.L", "upperarm01.L", "upperarm02.L", "lowerarm01.L", "lowerarm02.L",
                       "wrist.L"},
                      "spine03"));
  Append(&left, Chain({"finger1-1.L", "finger1-2.L", "finger1-3.L"}, "wrist.L"));
  for (int f = 2; f <= 5; ++f) {
    const std::string meta = "metacarpal" + std::to_string(f - 1) + ".L";
    left.push_back({meta, "wrist.L"});
    const std::string k = "finger" + std::to_string(f) + "-";
    Append(&left, Chain({k + "1.L", k + "2.L", k + "3.L"}, meta));
  }
  Append(&left, Chain({"pelvis.L", "upperleg01.L", "upperleg02.L", "lowerleg01.L", "lowerleg02.L", "foot.L"}, "root"));
  for (int t = 1; t <= 5; ++t) {
    const std::string k = "toe" + std::to_string(t) + "-";
    Append(&left, Chain({k + "1.L", k + "2.L"}, "foot.L"));
  }
  ExpectRig(BuildRig(centre, left, MirrorDotL), "makehuman",
            {{kHips, "root"},
             {kSpine, "spine05"},
             {kChest, "spine03"},
             {kUpper, "spine01"},
             {kNeck, "neck01"},
             {kHead, "head"},
             {kEye, "eye.L"},
             {kClav, "clavicle.L"},
             {kArm, "upperarm01.L"},
             {kFore, "lowerarm01.L"},
             {kHand, "wrist.L"},
             {kThigh, "upperleg01.L"},
             {kShin, "lowerleg01.L"},
             {kFoot, "foot.L"},
             {kToes, "toe1-1.L"},
             {F(0, 0), "finger1-1.L"},
             {F(1, 1), "finger2-2.L"},
             {F(4, 2), "finger5-3.L"}});
}

TEST(RigPresets, MakeHumanGameEngine) {
  const NameParent centre = Chain({"Root", "pelvis", "spine_01", "spine_02", "spine_03", "neck_01", "head"}, "");
  NameParent left = Chain({"clavicle_l", "upperarm_l", "lowerarm_l", "hand_l"}, "spine_03");
  Append(&left, UnrealFingers(false));
  Append(&left, {{"lowerarm_twist_01_l", "lowerarm_l"}, {"upperarm_twist_01_l", "upperarm_l"}});
  Append(&left, Chain({"thigh_l", "calf_l", "foot_l", "ball_l"}, "pelvis"));
  Append(&left, {{"calf_twist_01_l", "calf_l"}, {"thigh_twist_01_l", "thigh_l"}});
  ExpectRig(
      BuildRig(centre, left, MirrorSuffixL), "makehuman_game_engine",
      With({{kHips, "pelvis"}, {kSpine, "spine_01"}, {kChest, "spine_02"}, {kUpper, "spine_03"}, {kNeck, "neck_01"}},
           kUnrealLimbs));
}

// ---------------------------------------------------------------------------------- CMU BVH

Rig FromBvh(const std::string& path, const Mirror& mirror) {
  Rig rig;
  Result<BvhClip> clip = ReadBvhFile(path);
  EXPECT_TRUE(clip.ok()) << clip.status.message;
  rig.skeleton = clip.value.skeleton;
  rig.mirror = mirror;
  return rig;
}

TEST(RigPresets, Cmu3dsMaxFriendly) {
  const std::string path = mapping_fixtures::SharedData("bvh/cmu_131_01_start_walk_stop.bvh");
  MIMIC_SKIP_IF_MISSING(path);
  ExpectRig(FromBvh(path, MirrorPrefix), "cmu_3dsmax",
            {{kHips, "Hips"},
             {kSpine, "lowerback"},
             {kChest, "Chest"},
             {kUpper, "Chest2"},
             {kNeck, "lowerneck"},
             {kHead, "Head"},
             {kClav, "LeftCollar"},
             {kArm, "LeftShoulder"},
             {kFore, "LeftElbow"},
             {kHand, "LeftWrist"},
             {kThigh, "LeftHip"},
             {kShin, "LeftKnee"},
             {kFoot, "LeftAnkle"},
             {kToes, "LeftToe"},
             {F(0, 0), "LThumb"}});
  // The same release's leg names with MotionBuilder-style trunk and arms (as some converters write).
  NameParent centre = {{"Hips", ""}};
  Append(&centre, Chain({"LowerBack", "Spine", "Spine1", "Neck", "Neck1", "Head"}, "Hips"));
  NameParent left = Chain({"LHipJoint", "LeftHip", "LeftKnee", "LeftAnkle", "LeftToe"}, "Hips");
  Append(&left, Chain({"LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand"}, "Spine1"));
  ExpectRig(BuildRig(centre, left, MirrorPrefix), "cmu_3dsmax",
            {{kHips, "Hips"},
             {kSpine, "LowerBack"},
             {kChest, "Spine"},
             {kUpper, "Spine1"},
             {kNeck, "Neck"},
             {kHead, "Head"},
             {kClav, "LeftShoulder"},
             {kArm, "LeftArm"},
             {kFore, "LeftForeArm"},
             {kHand, "LeftHand"},
             {kThigh, "LeftHip"},
             {kShin, "LeftKnee"},
             {kFoot, "LeftAnkle"},
             {kToes, "LeftToe"}});
}

TEST(RigPresets, CmuMotionBuilderFriendly) {
  NameParent centre = {{"Hips", ""}};
  Append(&centre, Chain({"LowerBack", "Spine", "Spine1", "Neck", "Neck1", "Head"}, "Hips"));
  NameParent left = Chain({"LHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase"}, "Hips");
  Append(&left, Chain({"LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand", "LeftFingerBase", "LFingers"}, "Spine1"));
  left.push_back({"LThumb", "LeftHand"});
  const RoleBones want = {{kHips, "Hips"},        {kSpine, "LowerBack"},  {kChest, "Spine"},       {kUpper, "Spine1"},
                          {kNeck, "Neck"},        {kHead, "Head"},        {kClav, "LeftShoulder"}, {kArm, "LeftArm"},
                          {kFore, "LeftForeArm"}, {kHand, "LeftHand"},    {kThigh, "LeftUpLeg"},   {kShin, "LeftLeg"},
                          {kFoot, "LeftFoot"},    {kToes, "LeftToeBase"}, {F(0, 0), "LThumb"}};
  ExpectRig(BuildRig(centre, left, MirrorPrefix), "cmu_motionbuilder", want);
  const std::string path = "/usr/share/assimp/models/BVH/01_01.bvh";  // the real release, when installed
  if (mapping_fixtures::FileExists(path)) ExpectRig(FromBvh(path, MirrorPrefix), "cmu_motionbuilder", want);
}

TEST(RigPresets, CmuDazFriendly) {
  const std::string path = mapping_fixtures::SharedData("bvh/cmu_14_37_drink_soda.bvh");
  MIMIC_SKIP_IF_MISSING(path);
  ExpectRig(FromBvh(path, MirrorPrefix), "cmu_daz",
            {{kHips, "hip"},
             {kSpine, "abdomen"},
             {kChest, "chest"},
             {kNeck, "neck"},
             {kHead, "head"},
             {kEye, "leftEye"},
             {kClav, "lCollar"},
             {kArm, "lShldr"},
             {kFore, "lForeArm"},
             {kHand, "lHand"},
             {kThigh, "lThigh"},
             {kShin, "lShin"},
             {kFoot, "lFoot"},
             {F(0, 1), "lThumb2"},
             {F(2, 0), "lMid1"}});
}

// ---------------------------------------------------------------------------------- DAZ, Character Creator

TEST(RigPresets, DazGenesis) {
  NameParent centre = Chain({"hip", "pelvis"}, "");
  Append(&centre,
         Chain({"abdomenLower", "abdomenUpper", "chestLower", "chestUpper", "neckLower", "neckUpper", "head"}, "hip"));
  Append(&centre, {{"upperFaceRig", "head"},
                   {"lowerFaceRig", "head"},
                   {"lowerJaw", "lowerFaceRig"},
                   {"tongue01", "lowerJaw"},
                   {"CenterBrow", "upperFaceRig"}});
  NameParent left = {{"lEye", "head"},
                     {"lEar", "head"},
                     {"lBrowInner", "upperFaceRig"},
                     {"lEyelidUpper", "upperFaceRig"},
                     {"lLipCorner", "lowerFaceRig"},
                     {"lPectoral", "chestUpper"}};
  Append(&left,
         Chain({"lCollar", "lShldrBend", "lShldrTwist", "lForearmBend", "lForearmTwist", "lHand"}, "chestUpper"));
  Append(&left, Chain({"lThumb1", "lThumb2", "lThumb3"}, "lHand"));
  const char* fingers[] = {"lIndex", "lMid", "lRing", "lPinky"};
  for (int i = 0; i < 4; ++i) {
    const std::string carpal = "lCarpal" + std::to_string(i + 1), f = fingers[i];
    left.push_back({carpal, "lHand"});
    Append(&left, Chain({f + "1", f + "2", f + "3"}, carpal));
  }
  Append(&left, Chain({"lThighBend", "lThighTwist", "lShin", "lFoot", "lMetatarsals", "lToe"}, "pelvis"));
  Append(&left,
         {{"lBigToe", "lToe"}, {"lBigToe_2", "lBigToe"}, {"lSmallToe1", "lToe"}, {"lSmallToe1_2", "lSmallToe1"}});
  ExpectRig(BuildRig(centre, left, MirrorPrefix), "daz_genesis",
            {{kHips, "hip"},
             {kSpine, "abdomenLower"},
             {kChest, "chestLower"},
             {kUpper, "chestUpper"},
             {kNeck, "neckLower"},
             {kHead, "head"},
             {kEye, "lEye"},
             {kClav, "lCollar"},
             {kArm, "lShldrBend"},
             {kFore, "lForearmBend"},
             {kHand, "lHand"},
             {kThigh, "lThighBend"},
             {kShin, "lShin"},
             {kFoot, "lFoot"},
             {kToes, "lToe"},
             {F(0, 0), "lThumb1"},
             {F(1, 2), "lIndex3"},
             {F(2, 0), "lMid1"},
             {F(4, 1), "lPinky2"}});
}

TEST(RigPresets, CharacterCreator) {
  NameParent centre = Chain({"CC_Base_BoneRoot", "CC_Base_Hip", "CC_Base_Pelvis"}, "");
  Append(&centre, Chain({"CC_Base_Waist", "CC_Base_Spine01", "CC_Base_Spine02", "CC_Base_NeckTwist01",
                         "CC_Base_NeckTwist02", "CC_Base_Head", "CC_Base_FacialBone"},
                        "CC_Base_Hip"));
  Append(&centre, {{"CC_Base_JawRoot", "CC_Base_FacialBone"}, {"CC_Base_UpperJaw", "CC_Base_FacialBone"}});
  NameParent left = {{"CC_Base_L_Eye", "CC_Base_FacialBone"},
                     {"CC_Base_L_RibsTwist", "CC_Base_Spine02"},
                     {"CC_Base_L_Breast", "CC_Base_L_RibsTwist"}};
  Append(&left,
         Chain({"CC_Base_L_Clavicle", "CC_Base_L_Upperarm", "CC_Base_L_Forearm", "CC_Base_L_Hand"}, "CC_Base_Spine02"));
  for (const char* f : {"Thumb", "Index", "Mid", "Ring", "Pinky"}) {
    const std::string b = std::string("CC_Base_L_") + f;
    Append(&left, Chain({b + "1", b + "2", b + "3"}, "CC_Base_L_Hand"));
  }
  Append(&left, {{"CC_Base_L_UpperarmTwist01", "CC_Base_L_Upperarm"},
                 {"CC_Base_L_UpperarmTwist02", "CC_Base_L_Upperarm"},
                 {"CC_Base_L_ForearmTwist01", "CC_Base_L_Forearm"},
                 {"CC_Base_L_ForearmTwist02", "CC_Base_L_Forearm"},
                 {"CC_Base_L_ElbowShareBone", "CC_Base_L_Forearm"}});
  Append(&left, Chain({"CC_Base_L_Thigh", "CC_Base_L_Calf", "CC_Base_L_Foot", "CC_Base_L_ToeBase"}, "CC_Base_Pelvis"));
  Append(&left, {{"CC_Base_L_BigToe1", "CC_Base_L_ToeBase"},
                 {"CC_Base_L_CalfTwist01", "CC_Base_L_Calf"},
                 {"CC_Base_L_KneeShareBone", "CC_Base_L_Calf"},
                 {"CC_Base_L_ThighTwist01", "CC_Base_L_Thigh"}});
  ExpectRig(BuildRig(centre, left, [](const std::string& n) { return Replace(n, "_L_", "_R_"); }), "character_creator",
            {{kHips, "CC_Base_Hip"},
             {kSpine, "CC_Base_Waist"},
             {kChest, "CC_Base_Spine01"},
             {kUpper, "CC_Base_Spine02"},
             {kNeck, "CC_Base_NeckTwist01"},
             {kHead, "CC_Base_Head"},
             {kEye, "CC_Base_L_Eye"},
             {kClav, "CC_Base_L_Clavicle"},
             {kArm, "CC_Base_L_Upperarm"},
             {kFore, "CC_Base_L_Forearm"},
             {kHand, "CC_Base_L_Hand"},
             {kThigh, "CC_Base_L_Thigh"},
             {kShin, "CC_Base_L_Calf"},
             {kFoot, "CC_Base_L_Foot"},
             {kToes, "CC_Base_L_ToeBase"},
             {F(0, 0), "CC_Base_L_Thumb1"},
             {F(2, 1), "CC_Base_L_Mid2"},
             {F(4, 2), "CC_Base_L_Pinky3"}});
}

// ---------------------------------------------------------------------------------- Unity / Godot / VRM humanoids

// Unity's humanoid avatar names (Mecanim); `godot` adds Godot's Root and thumb metacarpal.
Rig Humanoid(bool godot, bool upper_chest) {
  NameParent centre = {{"Hips", godot ? "Root" : ""}};
  if (godot) centre.insert(centre.begin(), {"Root", ""});
  std::vector<std::string> trunk = {"Spine", "Chest"};
  if (upper_chest) trunk.push_back("UpperChest");
  const std::string top = trunk.back();
  trunk.insert(trunk.end(), {"Neck", "Head"});
  Append(&centre, Chain(trunk, "Hips"));
  centre.push_back({"Jaw", "Head"});
  NameParent left = {{"LeftEye", "Head"}};
  Append(&left, Chain({"LeftShoulder", "LeftUpperArm", "LeftLowerArm", "LeftHand"}, top));
  if (godot) {
    Append(&left, Chain({"LeftThumbMetacarpal", "LeftThumbProximal", "LeftThumbDistal"}, "LeftHand"));
  } else {
    Append(&left, Chain({"LeftThumbProximal", "LeftThumbIntermediate", "LeftThumbDistal"}, "LeftHand"));
  }
  for (const char* f : {"Index", "Middle", "Ring", "Little"}) {
    const std::string b = std::string("Left") + f;
    Append(&left, Chain({b + "Proximal", b + "Intermediate", b + "Distal"}, "LeftHand"));
  }
  Append(&left, Chain({"LeftUpperLeg", "LeftLowerLeg", "LeftFoot", "LeftToes"}, "Hips"));
  return BuildRig(centre, left, [](const std::string& n) { return Replace(n, "Left", "Right"); });
}

const RoleBones kHumanoidLimbs = {{kHips, "Hips"},
                                  {kSpine, "Spine"},
                                  {kNeck, "Neck"},
                                  {kHead, "Head"},
                                  {kEye, "LeftEye"},
                                  {kClav, "LeftShoulder"},
                                  {kArm, "LeftUpperArm"},
                                  {kFore, "LeftLowerArm"},
                                  {kHand, "LeftHand"},
                                  {kThigh, "LeftUpperLeg"},
                                  {kShin, "LeftLowerLeg"},
                                  {kFoot, "LeftFoot"},
                                  {kToes, "LeftToes"},
                                  {F(1, 0), "LeftIndexProximal"},
                                  {F(2, 1), "LeftMiddleIntermediate"},
                                  {F(4, 2), "LeftLittleDistal"}};

TEST(RigPresets, UnityHumanoid) {
  ExpectRig(Humanoid(false, true), "unity_humanoid",
            With({{kChest, "Chest"},
                  {kUpper, "UpperChest"},
                  {F(0, 0), "LeftThumbProximal"},
                  {F(0, 1), "LeftThumbIntermediate"},
                  {F(0, 2), "LeftThumbDistal"}},
                 kHumanoidLimbs));
  // UpperChest is optional in Unity's avatar.
  ExpectRig(Humanoid(false, false), "unity_humanoid", With({{kChest, "Chest"}}, kHumanoidLimbs));
}

TEST(RigPresets, GodotHumanoid) {
  // The thumb's first bone is its metacarpal (Mixamo's Thumb1), which names alone would skip.
  ExpectRig(Humanoid(true, true), "godot_humanoid",
            With({{kChest, "Chest"},
                  {kUpper, "UpperChest"},
                  {F(0, 0), "LeftThumbMetacarpal"},
                  {F(0, 1), "LeftThumbProximal"},
                  {F(0, 2), "LeftThumbDistal"}},
                 kHumanoidLimbs));
}

TEST(RigPresets, VroidVrm) {
  NameParent centre = {{"Root", ""}, {"J_Bip_C_Hips", "Root"}};
  Append(&centre, Chain({"J_Bip_C_Spine", "J_Bip_C_Chest", "J_Bip_C_UpperChest", "J_Bip_C_Neck", "J_Bip_C_Head"},
                        "J_Bip_C_Hips"));
  Append(&centre, {{"J_Sec_Hair1_01", "J_Bip_C_Head"}, {"J_Sec_Hair2_01", "J_Sec_Hair1_01"}});
  NameParent left = {
      {"J_Adj_L_FaceEye", "J_Bip_C_Head"}, {"J_Sec_L_Bust1", "J_Bip_C_UpperChest"}, {"J_Sec_L_Bust2", "J_Sec_L_Bust1"}};
  Append(&left,
         Chain({"J_Bip_L_Shoulder", "J_Bip_L_UpperArm", "J_Bip_L_LowerArm", "J_Bip_L_Hand"}, "J_Bip_C_UpperChest"));
  for (const char* f : {"Thumb", "Index", "Middle", "Ring", "Little"}) {
    const std::string b = std::string("J_Bip_L_") + f;
    Append(&left, Chain({b + "1", b + "2", b + "3"}, "J_Bip_L_Hand"));
  }
  Append(&left, Chain({"J_Bip_L_UpperLeg", "J_Bip_L_LowerLeg", "J_Bip_L_Foot", "J_Bip_L_ToeBase"}, "J_Bip_C_Hips"));
  left.push_back({"J_Sec_L_SkirtBack0_01", "J_Bip_C_Hips"});
  ExpectRig(BuildRig(centre, left, [](const std::string& n) { return Replace(n, "_L_", "_R_"); }), "vrm",
            {{kHips, "J_Bip_C_Hips"},
             {kSpine, "J_Bip_C_Spine"},
             {kChest, "J_Bip_C_Chest"},
             {kUpper, "J_Bip_C_UpperChest"},
             {kNeck, "J_Bip_C_Neck"},
             {kHead, "J_Bip_C_Head"},
             {kEye, "J_Adj_L_FaceEye"},
             {kClav, "J_Bip_L_Shoulder"},
             {kArm, "J_Bip_L_UpperArm"},
             {kFore, "J_Bip_L_LowerArm"},
             {kHand, "J_Bip_L_Hand"},
             {kThigh, "J_Bip_L_UpperLeg"},
             {kShin, "J_Bip_L_LowerLeg"},
             {kFoot, "J_Bip_L_Foot"},
             {kToes, "J_Bip_L_ToeBase"},
             {F(0, 0), "J_Bip_L_Thumb1"},
             {F(2, 1), "J_Bip_L_Middle2"},
             {F(4, 2), "J_Bip_L_Little3"}});
}

// A game character's names (UpperArm.L, LowerArm.L, a Palm or a Hand, UpperLeg.L, LowerLeg.L):
// no preset, the names and the hierarchy are enough.
NameParent GameTrunk() {
  NameParent centre = {{"Root", ""}, {"Hips", "Root"}};
  Append(&centre, Chain({"Abdomen", "Torso", "Neck", "Head"}, "Hips"));
  return centre;
}

TEST(RigPresets, GameRigWithPalmOrHand) {
  for (const char* wrist : {"Palm2.L", "Hand.L"}) {
    SCOPED_TRACE(wrist);
    NameParent left = Chain({"Shoulder.L", "UpperArm.L", "LowerArm.L", wrist}, "Torso");
    if (std::string(wrist) == "Palm2.L") {  // the robot's other palms hang beside it
      Append(&left, {{"Palm1.L", "LowerArm.L"}, {"Palm3.L", "LowerArm.L"}});
    }
    Append(&left, Chain({"Middle1.L", "Middle2.L"}, wrist));
    Append(&left, Chain({"UpperLeg.L", "LowerLeg.L", "Foot.L"}, "Hips"));
    const Rig rig = BuildRig(GameTrunk(), left, MirrorDotL);
    Result<BoneMapDetection> d = DetectBoneMap(rig.skeleton);
    ASSERT_TRUE(d.ok()) << d.status.message;
    EXPECT_EQ(d.value.preset, kGenericPresetId);
    for (Role r : d.value.missing_required) ADD_FAILURE() << "required role missing: " << RoleName(r);
    EXPECT_TRUE(d.value.notes.empty());
    const Skeleton& s = rig.skeleton;
    for (const auto& [role, name] : RoleBones{{kHips, "Hips"},
                                              {kHead, "Head"},
                                              {kClav, "Shoulder.L"},
                                              {kArm, "UpperArm.L"},
                                              {kFore, "LowerArm.L"},
                                              {kHand, wrist},
                                              {kThigh, "UpperLeg.L"},
                                              {kShin, "LowerLeg.L"},
                                              {kFoot, "Foot.L"},
                                              {F(2, 0), "Middle1.L"}}) {
      EXPECT_EQ(d.value.map[role] < 0 ? "(none)" : s.names[d.value.map[role]], name) << RoleName(role);
      if (IsLeftRole(role)) {
        EXPECT_EQ(d.value.map[RightOf(role)] < 0 ? "(none)" : s.names[d.value.map[RightOf(role)]], MirrorDotL(name));
      }
    }
  }
}

TEST(RigPresets, FeetNotBelowTheLegsAreNamed) {
  // The robot's feet hang from the root (IK feet), its legs from the hips.
  NameParent left = Chain({"Shoulder.L", "UpperArm.L", "LowerArm.L", "Palm2.L"}, "Torso");
  Append(&left, Chain({"UpperLeg.L", "LowerLeg.L"}, "Hips"));
  left.push_back({"Foot.L", "Root"});
  const Rig rig = BuildRig(GameTrunk(), left, MirrorDotL);
  Result<BoneMapDetection> d = DetectBoneMap(rig.skeleton);
  ASSERT_TRUE(d.ok()) << d.status.message;
  std::set<std::string> missing;
  for (Role r : d.value.missing_required) missing.insert(RoleName(r));
  EXPECT_EQ(missing, (std::set<std::string>{"left_thigh", "left_shin", "right_thigh", "right_shin"}));
  ASSERT_EQ(d.value.notes.size(), 2u);
  EXPECT_EQ(d.value.notes[0],
            "left foot 'Foot.L' is not below the leg: its parent is 'Root', not the leg's "
            "'LowerLeg.L' (feet driven apart from the legs, as IK game rigs have, cannot be retargeted)");
  EXPECT_NE(d.value.notes[1].find("right foot 'Foot.R'"), std::string::npos) << d.value.notes[1];
}

// ---------------------------------------------------------------------------------- matching

TEST(RigPresets, GenericAndSignatures) {
  const Skeleton s = mapping_fixtures::NamesOnly({{"Pelvis", ""}, {"Torso", "Pelvis"}, {"Skull", "Torso"}});
  Result<BoneMapDetection> d = DetectBoneMap(s);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d.value.preset, kGenericPresetId);
  EXPECT_EQ(d.value.preset_label, kGenericPresetLabel);
  EXPECT_EQ(MatchRigPreset(s.names), nullptr);
  // One signature bone short is not a match.
  const RigPreset& ue4 = RigPresets()[3];
  ASSERT_STREQ(ue4.id, "unreal_ue4");
  std::vector<std::string> names(ue4.signature.begin(), ue4.signature.end());
  ASSERT_NE(MatchRigPreset(names), nullptr);
  EXPECT_STREQ(MatchRigPreset(names)->id, "unreal_ue4");
  names.pop_back();
  EXPECT_EQ(MatchRigPreset(names), nullptr);
  EXPECT_EQ(WithoutNamespace("mixamorig1:Hips"), "Hips");
  EXPECT_EQ(WithoutNamespace("Hips"), "Hips");
  // Ids are unique and every table names a role once.
  std::set<std::string> ids;
  for (const RigPreset& p : RigPresets()) {
    EXPECT_TRUE(ids.insert(p.id).second) << p.id;
    std::set<int> roles;
    for (const auto& [role, bone] : p.roles) EXPECT_TRUE(roles.insert(static_cast<int>(role)).second) << p.id;
  }
}

TEST(RigPresets, OverridesWinOverThePresetTable) {
  Result<BoneMapDetection> d = DetectBoneMap(Mixamo("mixamorig:").skeleton, {{"chest", ""}});
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d.value.preset, "mixamo");
  EXPECT_EQ(d.value.map[Role::kChest], -1);
}

}  // namespace
}  // namespace mimic
