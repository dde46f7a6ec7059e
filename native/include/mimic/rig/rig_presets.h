// Rig presets: the naming conventions of the rigs Mimic meets most (Mixamo, Rigify, Unreal
// mannequins, MakeHuman/MPFB, CMU BVH releases, DAZ Genesis, Character Creator, Unity and Godot
// humanoids, VRoid's VRM), recognised from bone names alone.
//
// A preset is a label, the bone names that identify it (its signature), and an explicit
// role -> bone table for the roles its names and hierarchy cannot settle (see bone_map.h for
// how names are read). DetectBoneMap matches a preset first and lets its table win over name
// parsing, so a known rig maps the same way whatever the parser's general rules say.
//
// Matching: namespaces ("mixamorig:", "mixamorig1:", "Character1:") are removed, then a preset
// matches when every signature name is a bone of the rig (exact, case-sensitive: UE4's "root"
// is not MPFB's "Root"). Of the matching presets the one with the longest signature wins (UE5's
// signature contains UE4's); none matching is "generic".
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "mimic/rig/bone_map.h"

namespace mimic {

struct RigPreset {
  const char* id;     // stable identifier: "mixamo", "unreal_ue5", ... (reports, bindings)
  const char* label;  // for people: "Mixamo", "Unreal Mannequin (UE5)", ...
  // Bone names (namespace removed) that must all be present for the preset to match.
  std::vector<const char*> signature;
  // Role -> bone name (namespace removed), applied over name parsing where the bone exists.
  std::vector<std::pair<Role, const char*>> roles;
};

// Every known preset, in a fixed order.
const std::vector<RigPreset>& RigPresets();

// `name` without its namespace: the text after the last ':' ("mixamorig1:Hips" -> "Hips").
std::string WithoutNamespace(const std::string& name);

// The preset the bone names match, or nullptr for "generic". Names only: no hierarchy needed.
const RigPreset* MatchRigPreset(const std::vector<std::string>& bone_names);

constexpr const char* kGenericPresetId = "generic";
constexpr const char* kGenericPresetLabel = "Generic";

}  // namespace mimic
