#include "mimic/rig/bone_map.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <set>
#include <utility>

#include "mimic/rig/rig_presets.h"

namespace mimic {
namespace {

const char* const kFingerNames[5] = {"thumb", "index", "middle", "ring", "little"};

// One bone name taken apart: side, the word it is made of, and flags that rule it out.
struct ParsedName {
  int side = -1;          // 0 left, 1 right, -1 none
  std::string full;       // lowercase letters and digits, side and prefixes removed
  std::string word;       // `full` without trailing digits
  bool segment = false;   // a Blender ".001" segment after the side (Rigify DEF twist parts)
  bool excluded = false;  // control / mechanism bones (ORG-, MCH-, ...)
};

std::string Lower(const std::string& s) {
  std::string out = s;
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool StartsWith(const std::string& s, const char* prefix) { return s.compare(0, std::strlen(prefix), prefix) == 0; }

bool IsSep(char c) { return c == '.' || c == '_' || c == '-' || c == ' '; }

ParsedName Parse(const std::string& raw, bool def_only, bool org_only) {
  ParsedName p;
  // Namespaces ("mixamorig:", "mixamorig1:", Character1:) carry no meaning for roles.
  std::string s = WithoutNamespace(raw);
  // A skeleton of a generated Rigify rig's original bones alone (what Mimic maps a control rig
  // onto): they are the metarig's bones, renamed.
  if (org_only) s = s.substr(4);
  for (const char* skip : {"ORG-", "MCH-", "WGT-", "VIS_", "CTRL_", "ctrl_", "J_Sec_"}) {
    if (StartsWith(s, skip)) p.excluded = true;
  }
  if (StartsWith(s, "DEF-")) {
    s = s.substr(4);
  } else if (def_only) {
    p.excluded = true;  // a generated Rigify rig: only deform bones carry the animation
  }
  for (const char* strip : {"CC_Base_", "Bip01 ", "Bip001 ", "Bip01_", "Bip001_", "J_Bip_", "J_Adj_"}) {
    if (StartsWith(s, strip)) s = s.substr(std::strlen(strip));
  }
  if (StartsWith(s, "C_")) s = s.substr(2);  // VRoid's centre bones: J_Bip_C_Spine
  // Blender's duplicate suffix after a side (upper_arm.L.001): a segment of the same bone.
  {
    size_t k = s.size();
    while (k > 0 && std::isdigit(static_cast<unsigned char>(s[k - 1]))) --k;
    if (k < s.size() && k >= 3 && s[k - 1] == '.' &&
        (s[k - 2] == 'L' || s[k - 2] == 'R' || s[k - 2] == 'l' || s[k - 2] == 'r') && IsSep(s[k - 3])) {
      p.segment = true;
      s = s.substr(0, k - 1);
    }
  }
  // Side as a suffix: ".L", "_l", " Left", "_right" ...
  {
    const std::string low = Lower(s);
    for (const auto& suffix :
         {std::make_pair("left", 0), std::make_pair("right", 1), std::make_pair("l", 0), std::make_pair("r", 1)}) {
      const size_t n = std::strlen(suffix.first);
      if (low.size() > n + 1 && IsSep(low[low.size() - n - 1]) && low.compare(low.size() - n, n, suffix.first) == 0) {
        p.side = suffix.second;
        s = s.substr(0, s.size() - n - 1);
        break;
      }
    }
  }
  // Side as a prefix: "Left", "right", "l_", "L." or CMU's "lShldr", "LHipJoint", "rhand".
  if (p.side < 0) {
    const std::string low = Lower(s);
    if (StartsWith(low, "left")) {
      p.side = 0;
      s = s.substr(4);
    } else if (StartsWith(low, "right")) {
      p.side = 1;
      s = s.substr(5);
    } else if (s.size() > 2 && (low[0] == 'l' || low[0] == 'r')) {
      const bool caps_follow = std::isupper(static_cast<unsigned char>(s[1])) != 0;
      const bool sep_follows = IsSep(s[1]);
      const std::string rest = low.substr(1);
      // Lower-case run-ons like CMU's "lhand", "rhand": only for known limb words.
      static const std::set<std::string> kRunOn = {"hand",  "foot",    "shin", "thigh", "collar",
                                                   "shldr", "forearm", "eye",  "toe"};
      if (caps_follow || sep_follows || kRunOn.count(rest)) {
        p.side = low[0] == 'l' ? 0 : 1;
        s = s.substr(sep_follows ? 2 : 1);
      }
    }
  }
  for (char c : s) {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      p.full.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
    }
  }
  size_t k = p.full.size();
  while (k > 0 && std::isdigit(static_cast<unsigned char>(p.full[k - 1]))) --k;
  p.word = p.full.substr(0, k);
  return p;
}

bool In(const std::string& w, std::initializer_list<const char*> words) {
  for (const char* x : words) {
    if (w == x) return true;
  }
  return false;
}

bool IsTwist(const ParsedName& p) {
  return p.segment || p.full.find("twist") != std::string::npos || p.full.find("roll") != std::string::npos;
}

struct Detector {
  const Skeleton& s;
  std::vector<ParsedName> names;
  std::vector<std::string>* notes;  // BoneMapDetection::notes

  bool IsAncestor(int a, int j) const { return a != j && s.IsAncestorOrSelf(a, j); }  // a is a proper ancestor of j

  // The ancestor-most candidate: the joint nearest the root among those matching.
  template <class Pred>
  int TopMost(Pred pred) const {
    int best = -1;
    for (int j = 0; j < s.num_joints(); ++j) {
      if (names[j].excluded || !pred(j)) continue;
      if (best < 0 || IsAncestor(j, best)) best = j;
    }
    return best;
  }

  // Walks up from `j`'s parent past twist segments; then up through joints of the same word,
  // so a segmented bone (lowerarm01 <- lowerarm02) maps to its first segment, whose head is
  // the joint.
  int SegmentAbove(int j) const {
    int p = s.parents[j];
    while (p >= 0 && (names[p].excluded || IsTwist(names[p]))) p = s.parents[p];
    if (p < 0) return -1;
    while (true) {
      const int q = s.parents[p];
      if (q < 0) break;
      if (!names[q].excluded && names[q].side == names[p].side && names[q].word == names[p].word) {
        p = q;
      } else if (!names[q].excluded && IsTwist(names[q]) && names[q].side == names[p].side &&
                 names[q].full.find(names[p].word) == 0) {
        p = q;  // Rigify's forearm.L.001 -> forearm.L kind of chain, seen from below
      } else {
        break;
      }
    }
    return p;
  }
};

int FingerOf(const ParsedName& p, const std::string& raw_lower) {
  if (p.full.find("meta") != std::string::npos || p.full.find("palm") != std::string::npos ||
      p.full.find("end") != std::string::npos || p.full.find("nub") != std::string::npos) {
    return -1;
  }
  // MakeHuman: finger1-1.L (finger1 = thumb).
  const size_t f = raw_lower.find("finger");
  if (f != std::string::npos && f + 6 < raw_lower.size() && raw_lower[f + 6] >= '1' && raw_lower[f + 6] <= '5') {
    return raw_lower[f + 6] - '1';
  }
  const std::string& w = p.word;
  if (w.find("thumb") != std::string::npos) return 0;
  if (w.find("index") != std::string::npos || w.find("pointer") != std::string::npos) return 1;
  if (w.find("mid") != std::string::npos) return 2;
  if (w.find("ring") != std::string::npos) return 3;
  if (w.find("pinky") != std::string::npos || w.find("little") != std::string::npos ||
      w.find("small") != std::string::npos) {
    return 4;
  }
  return -1;
}

}  // namespace

const char* RoleName(Role role) {
  static const char* const kNames[] = {
      "hips",           "spine",           "chest",         "upper_chest",    "neck",         "head",
      "left_eye",       "right_eye",       "left_clavicle", "left_upper_arm", "left_forearm", "left_hand",
      "right_clavicle", "right_upper_arm", "right_forearm", "right_hand",     "left_thigh",   "left_shin",
      "left_foot",      "left_toes",       "right_thigh",   "right_shin",     "right_foot",   "right_toes"};
  // Built once, thread-safely (function-local static initialisation).
  static const std::vector<std::string> fingers = [] {
    std::vector<std::string> v;
    for (const char* side : {"left_", "right_"}) {
      for (const char* finger : kFingerNames) {
        for (int k = 1; k <= 3; ++k) v.push_back(std::string(side) + finger + "_" + std::to_string(k));
      }
    }
    return v;
  }();
  const int r = static_cast<int>(role);
  if (r < 0 || r >= kRoleCount) return "";
  if (r < static_cast<int>(Role::kLeftThumb1)) return kNames[r];
  return fingers[r - static_cast<int>(Role::kLeftThumb1)].c_str();
}

bool ParseRole(const std::string& name, Role* out) {
  for (int r = 0; r < kRoleCount; ++r) {
    if (name == RoleName(static_cast<Role>(r))) {
      *out = static_cast<Role>(r);
      return true;
    }
  }
  return false;
}

Role FingerRole(bool left, int finger, int phalanx) {
  const int base = static_cast<int>(left ? Role::kLeftThumb1 : Role::kRightThumb1);
  return static_cast<Role>(base + finger * 3 + phalanx);
}

bool IsRequiredRole(Role role) {
  switch (role) {
    case Role::kHips:
    case Role::kSpine:
    case Role::kHead:
    case Role::kLeftUpperArm:
    case Role::kLeftForearm:
    case Role::kLeftHand:
    case Role::kRightUpperArm:
    case Role::kRightForearm:
    case Role::kRightHand:
    case Role::kLeftThigh:
    case Role::kLeftShin:
    case Role::kLeftFoot:
    case Role::kRightThigh:
    case Role::kRightShin:
    case Role::kRightFoot:
      return true;
    default:
      return false;
  }
}

Status BoneMap::Validate(const Skeleton& skeleton) const {
  std::vector<int> used(skeleton.num_joints(), -1);
  for (int r = 0; r < kRoleCount; ++r) {
    const int j = joints[r];
    if (j < -1 || j >= skeleton.num_joints()) {
      return Status::Invalid(std::string("bone map role '") + RoleName(static_cast<Role>(r)) + "' points at joint " +
                             std::to_string(j) + ", outside the skeleton");
    }
    if (j < 0) continue;
    if (used[j] >= 0) {
      return Status::Invalid("bone map gives joint '" + skeleton.names[j] + "' two roles ('" +
                             RoleName(static_cast<Role>(used[j])) + "', '" + RoleName(static_cast<Role>(r)) + "')");
    }
    used[j] = r;
  }
  return Status::Ok();
}

namespace {

// A limb of one side, from its end upward (see header: words alone are ambiguous): the
// top-most non-twist joint named by `end_words`, then the two segments above it on the same
// side. Maps what it finds into roles[0] (end), roles[1] (lower), roles[2] (upper); returns
// the end and the upper joint (-1 where not found).
std::pair<int, int> MapLimbChain(const Detector& d, int side, std::initializer_list<const char*> end_words,
                                 const Role (&roles)[3], BoneMap* map) {
  const auto& P = d.names;
  const int end = d.TopMost([&](int j) { return P[j].side == side && !IsTwist(P[j]) && In(P[j].word, end_words); });
  if (end < 0) return {-1, -1};
  (*map)[roles[0]] = end;
  const int lower = d.SegmentAbove(end);
  if (lower < 0 || P[lower].side != side) return {end, -1};
  (*map)[roles[1]] = lower;
  const int upper = d.SegmentAbove(lower);
  if (upper < 0 || P[upper].side != side) return {end, -1};
  (*map)[roles[2]] = upper;
  return {end, upper};
}

// Limbs of one side (0 left): arm with its clavicle, leg with its toes.
void MapLimbs(const Detector& d, int side, BoneMap* out) {
  const Skeleton& skeleton = d.s;
  const auto& P = d.names;
  BoneMap& map = *out;
  const bool left = side == 0;
  const Role arm[3] = {left ? Role::kLeftHand : Role::kRightHand, left ? Role::kLeftForearm : Role::kRightForearm,
                       left ? Role::kLeftUpperArm : Role::kRightUpperArm};
  int upper = -1;
  if (d.TopMost([&](int j) { return P[j].side == side && !IsTwist(P[j]) && In(P[j].word, {"hand", "wrist"}); }) >= 0) {
    upper = MapLimbChain(d, side, {"hand", "wrist"}, arm, out).second;
  } else {  // game rigs without a hand bone: the palm (Palm2.L) is the wrist
    upper = MapLimbChain(d, side, {"palm"}, arm, out).second;
  }
  if (upper >= 0) {
    int clav = -1;
    for (int p = skeleton.parents[upper]; p >= 0 && P[p].side == side; p = skeleton.parents[p]) {
      if (P[p].excluded) continue;
      if (clav < 0 || In(P[p].word, {"clavicle", "collar"})) clav = p;
      if (In(P[p].word, {"clavicle", "collar"})) break;
    }
    if (clav >= 0) map[left ? Role::kLeftClavicle : Role::kRightClavicle] = clav;
  }
  const Role leg[3] = {left ? Role::kLeftFoot : Role::kRightFoot, left ? Role::kLeftShin : Role::kRightShin,
                       left ? Role::kLeftThigh : Role::kRightThigh};
  const int foot = MapLimbChain(d, side, {"foot", "ankle"}, leg, out).first;
  if (foot >= 0 && map[leg[2]] < 0) {
    // The foot's chain does not reach a thigh: is there a leg elsewhere, beside the foot?
    const int leg_bone = d.TopMost([&](int j) {
      return P[j].side == side && !IsTwist(P[j]) && !d.IsAncestor(j, foot) &&
             In(P[j].word, {"lowerleg", "shin", "calf", "knee", "leg", "upperleg", "thigh", "upleg"});
    });
    if (leg_bone >= 0) {
      int lowest = leg_bone;  // the leg's last bone, where the foot should hang
      for (bool more = true; more;) {
        more = false;
        for (int j = lowest + 1; j < skeleton.num_joints(); ++j) {
          if (skeleton.parents[j] == lowest && P[j].side == side && !P[j].excluded && !IsTwist(P[j])) {
            lowest = j;
            more = true;
            break;
          }
        }
      }
      const int parent = skeleton.parents[foot];
      d.notes->push_back(std::string(left ? "left" : "right") + " foot '" + skeleton.names[foot] +
                         "' is not below the leg: its parent is " +
                         (parent >= 0 ? "'" + skeleton.names[parent] + "'" : std::string("none (a root)")) +
                         ", not the leg's '" + skeleton.names[lowest] +
                         "' (feet driven apart from the legs, as IK game rigs have, cannot be retargeted)");
    }
  }
  if (foot >= 0) {
    const int toes = d.TopMost([&](int j) {
      return d.IsAncestor(foot, j) && In(P[j].word, {"toe", "toes", "toebase", "ball"});
    });
    if (toes >= 0) map[left ? Role::kLeftToes : Role::kRightToes] = toes;
  }
}

// Trunk: hips, spine joints, neck, head and eyes, given the limbs. Rigify names the whole
// column spine, spine.001 .. spine.006 (hips .. head).
void MapTrunk(const Detector& d, BoneMap* out) {
  const Skeleton& skeleton = d.s;
  const int n = skeleton.num_joints();
  const auto& P = d.names;
  BoneMap& map = *out;
  int rigify_top = -1, rigify_base = -1;
  for (int j = 0; j < n; ++j) {
    if (P[j].excluded || P[j].side >= 0 || P[j].word != "spine") continue;
    if (P[j].full == "spine") rigify_base = j;
    if (P[j].full.size() == 8 && (rigify_top < 0 || P[j].full > P[rigify_top].full)) rigify_top = j;
  }
  const bool rigify = rigify_base >= 0 && rigify_top >= 0 && d.IsAncestor(rigify_base, rigify_top);
  int hips = -1, head = -1;
  if (rigify) {
    hips = rigify_base;
    head = d.TopMost([&](int j) { return P[j].side < 0 && P[j].word == "head"; });
    if (head < 0) head = rigify_top;
  } else {
    hips = d.TopMost([&](int j) { return P[j].side < 0 && In(P[j].word, {"hips", "hip", "pelvis"}); });
    head = d.TopMost([&](int j) { return P[j].side < 0 && P[j].word == "head"; });
    if (hips < 0) {
      // No hip word: the common ancestor of the thighs, else the root.
      const int lt = map[Role::kLeftThigh], rt = map[Role::kRightThigh];
      hips = 0;
      if (lt >= 0 && rt >= 0) {
        for (int a = skeleton.parents[lt]; a >= 0; a = skeleton.parents[a]) {
          if (d.IsAncestor(a, rt)) {
            hips = a;
            break;
          }
        }
      }
    }
  }
  map[Role::kHips] = hips;
  if (head >= 0 && head != hips) {
    map[Role::kHead] = head;
    for (int side = 0; side < 2; ++side) {
      const int eye =
          d.TopMost([&](int j) { return P[j].side == side && P[j].word == "eye" && d.IsAncestor(head, j); });
      if (eye >= 0) map[side == 0 ? Role::kLeftEye : Role::kRightEye] = eye;
    }
  }
  if (head >= 0 && hips >= 0 && d.IsAncestor(hips, head)) {
    std::vector<int> path;  // hips (exclusive) .. head (exclusive), root first
    for (int p = skeleton.parents[head]; p >= 0 && p != hips; p = skeleton.parents[p]) path.push_back(p);
    std::reverse(path.begin(), path.end());
    int arm = map[Role::kLeftClavicle] >= 0 ? map[Role::kLeftClavicle] : map[Role::kLeftUpperArm];
    if (arm < 0) arm = map[Role::kRightClavicle] >= 0 ? map[Role::kRightClavicle] : map[Role::kRightUpperArm];
    int branch = -1;  // index into path of the joint the arms hang from
    for (int i = 0; i < static_cast<int>(path.size()); ++i) {
      if (arm >= 0 && d.IsAncestor(path[i], arm)) branch = i;
    }
    if (branch < 0) {  // no arms: the neck starts at the first "neck" word
      branch = static_cast<int>(path.size()) - 1;
      for (int i = 0; i < static_cast<int>(path.size()); ++i) {
        if (P[path[i]].word.find("neck") != std::string::npos) {
          branch = i - 1;
          break;
        }
      }
    }
    const int ns = branch + 1;
    if (ns >= 1) map[Role::kSpine] = path[0];
    if (ns == 2) map[Role::kChest] = path[1];
    if (ns >= 3) {
      map[Role::kChest] = path[ns - 2];
      map[Role::kUpperChest] = path[ns - 1];
    }
    if (ns < static_cast<int>(path.size())) map[Role::kNeck] = path[ns];
  }
}

// Fingers: below each hand, phalanx = depth among joints of the same finger.
void MapFingers(const Detector& d, BoneMap* out) {
  const Skeleton& skeleton = d.s;
  const int n = skeleton.num_joints();
  const auto& P = d.names;
  BoneMap& map = *out;
  for (int side = 0; side < 2; ++side) {
    const int hand = map[side == 0 ? Role::kLeftHand : Role::kRightHand];
    if (hand < 0) continue;
    std::vector<int> finger_of(n, -1);
    for (int j = hand + 1; j < n; ++j) {
      if (P[j].excluded || !d.IsAncestor(hand, j) || P[j].side == 1 - side) continue;
      finger_of[j] = FingerOf(P[j], Lower(skeleton.names[j]));
    }
    for (int j = hand + 1; j < n; ++j) {
      if (finger_of[j] < 0) continue;
      int depth = 0;
      for (int p = skeleton.parents[j]; p != hand && p >= 0; p = skeleton.parents[p]) {
        if (finger_of[p] == finger_of[j]) ++depth;
      }
      const Role role = FingerRole(side == 0, finger_of[j], depth);
      if (depth < 3 && map[role] < 0) map[role] = j;
    }
  }
}

// A known rig's table, then explicit choices, win over the names; a joint moved to a new role
// leaves its old one. Returns the preset matched (or null).
Result<const RigPreset*> ApplyPresetAndOverrides(const Skeleton& skeleton, const BoneMapOverrides& overrides,
                                                 BoneMap* out) {
  const int n = skeleton.num_joints();
  BoneMap& map = *out;
  const RigPreset* preset = MatchRigPreset(skeleton.names);
  if (preset != nullptr) {
    std::map<std::string, int> by_name;
    for (int j = 0; j < n; ++j) by_name.emplace(WithoutNamespace(skeleton.names[j]), j);
    for (const auto& [role, bone] : preset->roles) {
      const auto it = by_name.find(bone);
      if (it == by_name.end()) continue;
      for (int& other : map.joints) {
        if (other == it->second) other = -1;
      }
      map[role] = it->second;
    }
  }
  for (const auto& [role_name, joint_name] : overrides) {
    Role role;
    if (!ParseRole(role_name, &role))
      return Status::NotFound("bone map override names unknown role '" + role_name + "'");
    if (joint_name.empty()) {
      map[role] = -1;
      continue;
    }
    const int j = skeleton.Find(joint_name);
    if (j < 0) {
      return Status::NotFound("bone map override for '" + role_name + "' names joint '" + joint_name +
                              "', which the skeleton does not have");
    }
    for (int& other : map.joints) {
      if (other == j) other = -1;
    }
    map[role] = j;
  }
  return preset;
}

}  // namespace

Result<BoneMapDetection> DetectBoneMap(const Skeleton& skeleton, const BoneMapOverrides& overrides) {
  if (Status st = skeleton.Validate(); !st.ok()) return st;
  const int n = skeleton.num_joints();
  bool def_only = false;
  bool org_only = n > 0;
  for (const std::string& name : skeleton.names) {
    def_only |= StartsWith(name, "DEF-");
    org_only &= StartsWith(name, "ORG-");
  }
  std::vector<std::string> notes;
  Detector d{skeleton, {}, &notes};
  d.names.reserve(n);
  for (const std::string& name : skeleton.names) d.names.push_back(Parse(name, def_only, org_only));
  BoneMap map;

  for (int side = 0; side < 2; ++side) MapLimbs(d, side, &map);
  MapTrunk(d, &map);
  MapFingers(d, &map);
  Result<const RigPreset*> matched = ApplyPresetAndOverrides(skeleton, overrides, &map);
  if (!matched.ok()) return matched.status;
  const RigPreset* preset = matched.value;

  BoneMapDetection out;
  out.map = map;
  out.notes = std::move(notes);
  out.preset = preset != nullptr ? preset->id : kGenericPresetId;
  out.preset_label = preset != nullptr ? preset->label : kGenericPresetLabel;
  for (int r = 0; r < kRoleCount; ++r) {
    if (map.joints[r] >= 0) continue;
    out.unmapped.push_back(static_cast<Role>(r));
    if (IsRequiredRole(static_cast<Role>(r))) out.missing_required.push_back(static_cast<Role>(r));
  }
  return out;
}

Result<std::vector<int>> PairJoints(const Skeleton& source, const BoneMap& source_map, const Skeleton& target,
                                    const BoneMap& target_map) {
  if (Status st = source.Validate(); !st.ok()) return st;
  if (Status st = target.Validate(); !st.ok()) return st;
  if (Status st = source_map.Validate(source); !st.ok()) return Status::Invalid("source " + st.message);
  if (Status st = target_map.Validate(target); !st.ok()) return Status::Invalid("target " + st.message);
  std::vector<int> pair(target.num_joints(), -1);
  std::vector<char> source_used(source.num_joints(), 0), source_has_role(source.num_joints(), 0);
  std::vector<char> target_has_role(target.num_joints(), 0);
  for (int r = 0; r < kRoleCount; ++r) {
    if (source_map.joints[r] >= 0) source_has_role[source_map.joints[r]] = 1;
    if (target_map.joints[r] >= 0) target_has_role[target_map.joints[r]] = 1;
    if (source_map.joints[r] >= 0 && target_map.joints[r] >= 0) {
      pair[target_map.joints[r]] = source_map.joints[r];
      source_used[source_map.joints[r]] = 1;
    }
  }
  for (int j = 0; j < target.num_joints(); ++j) {
    if (pair[j] >= 0 || target_has_role[j]) continue;
    const int s = source.Find(target.names[j]);
    if (s >= 0 && !source_used[s] && !source_has_role[s]) {
      pair[j] = s;
      source_used[s] = 1;
    }
  }
  return pair;
}

const char* ChainName(ChainKind kind) {
  static const char* const kNames[] = {"root",     "spine",     "neck_head",    "left_arm",     "right_arm",
                                       "left_leg", "right_leg", "left_fingers", "right_fingers"};
  const int k = static_cast<int>(kind);
  return k >= 0 && k < kChainCount ? kNames[k] : "";
}

Result<ChainDecomposition> DecomposeChains(const Skeleton& skeleton, const BoneMap& map) {
  if (Status st = skeleton.Validate(); !st.ok()) return st;
  if (Status st = map.Validate(skeleton); !st.ok()) return st;
  const int n = skeleton.num_joints();
  std::vector<int> role_chain(n, -1);
  for (int r = 0; r < kRoleCount; ++r) {
    const int j = map.joints[r];
    if (j < 0) continue;
    ChainKind k;
    const Role role = static_cast<Role>(r);
    if (role == Role::kHips)
      k = ChainKind::kRoot;
    else if (role <= Role::kUpperChest)
      k = ChainKind::kSpine;
    else if (role <= Role::kRightEye)
      k = ChainKind::kNeckHead;
    else if (role <= Role::kLeftHand)
      k = ChainKind::kLeftArm;
    else if (role <= Role::kRightHand)
      k = ChainKind::kRightArm;
    else if (role <= Role::kLeftToes)
      k = ChainKind::kLeftLeg;
    else if (role <= Role::kRightToes)
      k = ChainKind::kRightLeg;
    else if (role < Role::kRightThumb1)
      k = ChainKind::kLeftFingers;
    else
      k = ChainKind::kRightFingers;
    role_chain[j] = static_cast<int>(k);
  }
  ChainDecomposition out;
  out.chain_of_joint.resize(n);
  for (int j = 0; j < n; ++j) {
    const int c = role_chain[j] >= 0 ? role_chain[j] : (j == 0 ? 0 : out.chain_of_joint[skeleton.parents[j]]);
    out.chain_of_joint[j] = c;
    out.joints[c].push_back(j);
  }
  return out;
}

}  // namespace mimic
